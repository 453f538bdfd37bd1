"""A sweep of random parameter sets over the whole physical range (issues 6 and 22): every collision
gives a right answer or a flagged non-answer, never a wrong number, a NaN without a reason, or a
hang.

Each row draws a sphere on a wall and one force model:

- v0 log-uniform in [1e-4, 50] m/s; E* in [1e6, 1e12] Pa; R in [1e-5, 0.1] m; ρ in [100, 20000]
  kg/m³ (m* = ρ·4/3·π·R³);
- the non-Newtonian dashpot (40% of rows): μ log-uniform in [1, 1e9], n uniform in [0.05, 3];
- Kuwabara-Kono, Tsuji, Lee-Herrmann and the linear spring-dashpot (15% each): the damping C set
  from a dimensionless damping Λ (docs/equations.md, "Scaling") log-uniform in [1e-4, 1e2], which
  reaches far into the over-damped range, where δ need not return to 0 in finite time.

All rows run as `PowerLaw` models in batched calls (`jax.lax.map` over vmapped chunks), at the
default options. Checked for every row: every field finite except where the outcome says why
(`Outcome.EXHAUSTED`, NaN); 0 ≤ e ≤ 1; repulsive_time ≤ contact_time; max_force ≥ 0; max_overlap
at most the elastic bound (Hertz rows); for separated rows, the momentum identity
I_rep - I_att = m*·v0·(1 + e); for rows that did not separate, e = 0. Prints the counts per
outcome, and appends them to `benchmarks/RESULTS.md`.

Then it checks the outcomes against scipy: for a random sample of each outcome (at least 400
separated and 400 captured rows), scipy's LSODA stepper (rtol 1e-10, stiff-capable) integrates the
same dimensionless problem over the same time budget of 1000 T, in two pieces (the compression in
(ξ, u), the rebound in (ξ, ln v), where an over-damped creep is smooth), and the verdicts (and the
restitution of separated rows) are compared. A rebound slower than 100·atol·v0 = 1e-8·v0 counts as
captured in both; rows whose scipy restitution lies within a factor 2 of that floor are listed as
borderline. For the linear spring-dashpot the verdict has a closed form: the dimensionless
oscillator ξ'' + Λξ' + ξ = 0 returns to ξ = 0 if and only if Λ < 2, with e = exp(-πΛ/√(4 - Λ²)).

Then (issue 32) the captured rows' no-attraction restitution against scipy (the rebound speed
where the force first vanishes, which every captured collision has), and a band within 1 % of
every model's separation boundary (Λ_b by bisection of the ODE path; the non-Newtonian dashpot at
24 values of n from 0.05 to 3), at the default and the tight tolerances: the outcome counts (no
EXHAUSTED row), the verdicts against scipy, the restitutions against scipy.

Last (the longest part: about 25 min at 10^5 rows on 2 cores), the derivatives (issues 14 and
22): ∂e/∂(ln C, ln v0, γ) by forward mode at the defaults on every row, finite wherever the
collision is, and on a sample of at least 2000 separated rows (0.001 < e < 0.999) against central
differences of tight solves: none off by more than 1e-5.

Run: `.venv/bin/python benchmarks/physical_range_sweep.py [N]` (default 10^5).
"""

import pathlib
import sys
import time

import diffrax
import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import jaxcontact as jc  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).parent.parent / "tests"))
from _common import Log  # noqa: E402

from helpers import collision_invariants, KINDS, physical_rows  # noqa: E402


def draw(n, seed=0):
    """Random rows over the physical range (see `tests/helpers.py: physical_rows`), and the model
    kind of each row."""
    rng = np.random.default_rng(seed)
    kind = rng.choice(len(KINDS), n, p=[v[3] for v in KINDS.values()])
    return physical_rows(rng.uniform(size=(n, 6)), kind), np.array(list(KINDS))[kind]


@jax.jit
def _run(rows):
    def one(r):
        model = jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], r["damping"], r["stiffness"])
        contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
        return jc.collide(model, contact, r["v0"][None])

    out = jax.lax.map(one, rows, batch_size=128)
    return jax.tree_util.tree_map(lambda x: x[:, 0], out)


TIGHT = dict(rtol=1e-12, atol=1e-14, solver=diffrax.Tsit5())
H = 1e-5  # the central differences' step in (ln C, ln v0, γ)


def _restitution(r, x, **options):
    """e at x = (ln C, ln v0, γ) for one row."""
    model = jc.PowerLaw(r["alpha"], r["beta"], x[2], jnp.exp(x[0]), r["stiffness"])
    contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
    return jc.collide(model, contact, jnp.exp(x[1])[None], **options).restitution[0]


def _inputs(rows):
    return jnp.stack([jnp.log(rows["damping"]), jnp.log(rows["v0"]), rows["gamma"]], axis=-1)


@jax.jit
def _derivatives(rows):
    """∂e/∂(ln C, ln v0, γ) of every row at the default options (exact sensitivities, forward mode)."""
    one = lambda a: jax.jacfwd(lambda x: _restitution(a[0], x))(a[1])  # noqa: E731
    return jax.lax.map(one, (rows, _inputs(rows)), batch_size=128)


@jax.jit
def _central(rows):
    """Central differences of tight solves (Tsit5, rtol 1e-12) in (ln C, ln v0, γ), step H."""

    def one(a):
        r, x = a
        steps = H * jnp.eye(3)
        return jax.vmap(
            lambda d: (_restitution(r, x + d, **TIGHT) - _restitution(r, x - d, **TIGHT)) / (2 * H)
        )(steps)

    return jax.lax.map(one, (rows, _inputs(rows)), batch_size=16)


def check_derivatives(rows, kinds, out, sample=2100, seed=2):
    """Lines: the derivatives are finite wherever the collision is, and on a random sample of
    separated rows (0.001 < e < 0.999), stratified by model and by γ, within 1e-5 of central
    differences of tight solves."""
    t = time.perf_counter()
    jac = np.asarray(jax.block_until_ready(_derivatives({k: jnp.asarray(v) for k, v in rows.items()})))
    finite = np.isfinite(jac).all(axis=1)
    answered = np.isfinite(np.asarray(out.restitution))
    lines = [
        f"Derivatives ∂e/∂(ln C, ln v0, γ), every row, forward mode at the defaults: "
        f"{time.perf_counter() - t:.1f} s",
        f"  non-finite where the collision is finite: {int(np.sum(~finite & answered))} of {len(jac)} rows; "
        f"NaN where it is NaN (exhausted): {int(np.sum(~finite & ~answered))}",
    ]
    e = np.asarray(out.restitution)
    candidates = np.asarray(out.separated) & (e > 1e-3) & (e < 0.999)
    # Stratified: a fifth of the sample from each model, the non-Newtonian fifth in three bands of γ.
    rng = np.random.default_rng(seed)
    gamma = rows["gamma"]
    strata = [kinds == k for k in KINDS if k != "nonnewtonian"]
    nn = kinds == "nonnewtonian"
    strata += [nn & (gamma < 0.4), nn & (gamma >= 0.4) & (gamma < 1.0), nn & (gamma >= 1.0)]
    sizes = [sample // 5] * 4 + [sample // 15, sample // 15, sample // 5 - 2 * (sample // 15)]
    pick = np.concatenate(
        [
            rng.choice(np.flatnonzero(candidates & s), min(k, int(np.sum(candidates & s))), replace=False)
            for s, k in zip(strata, sizes, strict=True)
        ]
    )
    subset = {k: jnp.asarray(v[pick]) for k, v in rows.items()}
    t = time.perf_counter()
    fd = np.asarray(_central(subset))
    err = np.abs(jac[pick] - fd).max(axis=1)
    wrong = np.isfinite(jac[pick]).all(axis=1) & (err > 1e-5)
    gamma = gamma[pick]
    bands = []
    for lo, hi in ((0.0, 0.4), (0.4, 1.0), (1.0, 1.0001), (1.0001, 3.1)):
        band = (gamma >= lo) & (gamma < hi)
        bands.append(f"[{lo}, {hi}): {int(band.sum())} rows, max {np.max(err[band], initial=0):.1e}")
    seconds = time.perf_counter() - t
    lines += [
        f"  against central differences of tight solves, {len(pick)} sampled separated rows "
        f"({seconds:.0f} s): "
        f"max |error| {np.nanmax(err):.2e}, median {np.nanmedian(err):.2e}, "
        f"finite and above 1e-5: {int(wrong.sum())}",
        "  by γ: " + ", ".join(bands),
    ]
    return lines


def check(rows, kinds, out):
    """A dict of counts: rows, each outcome, each invariant's violations, outcomes by model."""
    outcome = np.asarray(out.outcome)
    answered = outcome != jc.Outcome.EXHAUSTED
    captured = outcome == jc.Outcome.CAPTURED
    invariants = collision_invariants(
        jax.tree_util.tree_map(lambda x: np.asarray(x)[answered], out),
        rows["mass"][answered],
        rows["v0"][answered],
        rows["stiffness"][answered],
        rows["alpha"][answered],
    )
    sep = np.asarray(out.separated)
    momentum = rows["mass"] * rows["v0"]
    change = np.asarray(out.impulse_repulsive) - np.asarray(out.impulse_attractive)
    identity = np.abs(change - momentum * (1 + np.asarray(out.restitution)))[sep] / momentum[sep]
    return {
        "rows": len(outcome),
        **{f"outcome {o.name}": int(np.sum(outcome == o)) for o in jc.Outcome},
        **{f"{k} (answered rows)": v for k, v in invariants.items()},
        "momentum identity off by > 1e-9 m*v0 (separated rows)": int(np.sum(identity > 1e-9)),
        "captured, by model": {k: int(np.sum(captured & (kinds == k))) for k in KINDS},
    }


def scaled_group(rows):
    """Λ = C·D^(1+β)·v0^(γ-2)/m* of each row, D = (m*·v0²/K)^(1/(1+α)) (docs/equations.md, "Scaling")."""
    length = (rows["mass"] * rows["v0"] ** 2 / rows["stiffness"]) ** (1.0 / (1.0 + rows["alpha"]))
    return (
        rows["damping"] * length ** (1.0 + rows["beta"]) * rows["v0"] ** (rows["gamma"] - 2.0) / rows["mass"]
    )


def scipy_rebound(alpha, beta, gamma, lam, budget=1e3):
    """(e, e_rep) of ξ'' = -ξ^α - Λ·ξ^β·sign(ξ')|ξ'|^γ from ξ = 0, ξ' = 1: the restitution if it
    returns to ξ = 0 within `budget` time scales (else 0), and the rebound speed where the force
    first vanishes (ξ^(α-β) = Λ·v^γ); None where scipy gives up. scipy's LSODA (stiff-capable),
    rtol 1e-10, in two pieces written independently of jaxcontact's solve: the compression in
    (ξ, u) up to u = 0, then the rebound in (ξ, ln v), v = -u > 0, from 1e-12 T after the turn
    (where v = ξ_max^α·1e-12 to first order). In ln v the creep of an over-damped rebound is
    smooth, where in u, within atol of 0 for γ < 1, it chatters."""

    def compression(t, y):
        xi = max(y[0], 0.0)
        return [y[1], -(xi**alpha) - lam * xi**beta * np.sign(y[1]) * abs(y[1]) ** gamma]

    def turn(t, y):
        return y[1]

    turn.terminal, turn.direction = True, -1
    kw = dict(method="LSODA", rtol=1e-10, atol=1e-14)
    first = solve_ivp(compression, (0.0, budget), [0.0, 1.0], events=turn, **kw)
    if not first.t_events[0].size:
        return None if first.status < 0 else (0.0, None)
    t0, xi0 = first.t_events[0][0], first.y_events[0][0][0]
    start = 1e-12

    def rebound(t, y):
        xi, v = max(y[0], 0.0), np.exp(y[1])
        return [-v, (xi**alpha - lam * xi**beta * v**gamma) / v]

    def separation(t, y):
        return y[0]

    def attraction(t, y):  # the force over ξ^β, in ln v: it changes sign once
        return (alpha - beta) * np.log(max(y[0], 1e-300)) - np.log(lam) - gamma * y[1]

    separation.terminal, separation.direction = True, -1
    attraction.direction = -1
    second = None
    # LSODA's dense output can miss the sign change its steps saw, and then scipy's event root
    # find raises: Radau (stiff-capable too) takes over there; None if it fails as well.
    for method in ("LSODA", "Radau"):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # a trial step may overflow
            try:
                second = solve_ivp(
                    rebound,
                    (t0 + start, budget),
                    [xi0, np.log(xi0**alpha * start)],
                    events=[separation, attraction],
                    **{**kw, "method": method},
                )
                break
            except ValueError:
                continue
    if second is None or second.status < 0:
        return None
    e_rep = float(np.exp(second.y_events[1][0][1])) if second.t_events[1].size else None
    if second.t_events[0].size:
        e = float(np.exp(second.y_events[0][0][1]))
        return e, e if e_rep is None else e_rep
    return 0.0, e_rep


def scipy_restitution(alpha, beta, gamma, lam, budget=1e3):
    """The restitution of `scipy_rebound` (None where scipy gives up)."""
    both = scipy_rebound(alpha, beta, gamma, lam, budget)
    return None if both is None else both[0]


FLOOR = 1e-8  # 100·atol: the slowest rebound resolved at the defaults, in v0


def verify_outcomes(rows, kinds, out, sample=450, seed=1):
    """Compare our outcomes with scipy's on a random sample of each outcome (separated, captured),
    and with the closed form for the linear spring-dashpot rows. Returns lines to print."""
    rng = np.random.default_rng(seed)
    outcome = np.asarray(out.outcome)
    e = np.asarray(out.restitution)
    lam = scaled_group(rows)
    lines = []
    for verdict in (jc.Outcome.SEPARATED, jc.Outcome.CAPTURED):
        pool = np.flatnonzero(outcome == verdict)
        picked = rng.choice(pool, min(sample, pool.size), replace=False)
        both = [scipy_rebound(rows["alpha"][i], rows["beta"][i], rows["gamma"][i], lam[i]) for i in picked]
        undecided = np.array([r is None for r in both])
        ref = np.array([np.nan if r is None else r[0] for r in both])
        ref_rep = np.array([np.nan if r is None or r[1] is None else r[1] for r in both])
        says_separated = ref > FLOOR
        borderline = (ref > FLOOR / 2) & (ref < 2 * FLOOR)
        agree = (says_separated == (verdict == jc.Outcome.SEPARATED)) & ~undecided
        disagree = ~agree & ~undecided & ~borderline
        lines.append(
            f"  {verdict.name}: scipy agrees on {int(agree.sum())}/{picked.size} sampled rows; borderline "
            f"(scipy's e within 2x of {FLOOR:g}) {int((~agree & borderline).sum())}; scipy failed on "
            f"{int(undecided.sum())}; disagrees on {int(disagree.sum())}: "
            f"{sorted(set(kinds[picked[disagree]].tolist()))}"
        )
        if verdict == jc.Outcome.SEPARATED:
            both = agree & says_separated
            lines.append(
                f"    max |e - e_scipy| where both separate: {np.max(np.abs(e[picked] - ref)[both]):.2e}"
            )
        gap = np.abs(np.asarray(out.restitution_no_attraction)[picked] - ref_rep)
        known = np.isfinite(gap)
        lines.append(
            f"    no-attraction restitution against scipy on {int(known.sum())} rows: max |e_rep - scipy| "
            f"{np.max(gap[known]):.2e}, off by > 1e-7 on {int(np.sum(gap[known] > 1e-7))}"
        )
        if verdict == jc.Outcome.CAPTURED:
            t_c = np.asarray(out.contact_time)[picked]
            lines.append(
                f"    captured rows with a contact time (should be NaN): {int(np.sum(~np.isnan(t_c)))}"
            )
        for i in picked[disagree][:5]:
            k = list(picked).index(i)
            lines.append(
                f"    {kinds[i]}: log10 Λ = {np.log10(lam[i]):.3f}, γ = {rows['gamma'][i]:.3f}: "
                f"ours e = {e[i]:.3e}, scipy e = {ref[k]:.3e}"
            )
    # The linear spring-dashpot: e = exp(-πΛ/√(4 - Λ²)) for Λ < 2, and no return for Λ ≥ 2. Our
    # verdict must be e > 1e-8, but for a closed-form e within 1% of that floor.
    linear = kinds == "linear"
    separated = np.asarray(out.separated)
    exact = np.exp(-np.pi * lam / np.sqrt(np.maximum(4.0 - lam**2, 1e-300)))[linear]
    clear = np.abs(np.log(np.maximum(exact, 1e-300) / FLOOR)) > 0.01
    wrong = int(np.sum(clear & ((exact > FLOOR) != separated[linear])))
    gap = np.max(np.abs(e[linear] - exact)[separated[linear]])
    lines.append(
        f"  linear spring-dashpot rows whose flag differs from the closed form: {wrong}/{linear.sum()}; "
        f"max |e - exp(-πΛ/√(4 - Λ²))| where separated: {gap:.2e}"
    )
    steps = np.asarray(out.num_steps)
    for o in (jc.Outcome.SEPARATED, jc.Outcome.CAPTURED):
        sel = outcome == o
        if sel.any():
            lines.append(
                f"  solver steps of the {o.name} rows: median {np.median(steps[sel]):.0f}, "
                f"99th percentile {np.percentile(steps[sel], 99):.0f}, max {steps[sel].max()}"
            )
    return lines


# The band near the separation boundary (issue 32): within 1 % of the boundary's Λ on either side.
BAND = 0.01
BAND_KINDS = {  # name: (α, β, γ)
    "kuwabara-kono": (1.5, 0.5, 1.0),
    "tsuji": (1.5, 0.25, 1.0),
    "lee-herrmann": (1.5, 0.0, 1.0),
    "linear": (1.0, 0.0, 1.0),
    **{f"nonnewtonian n={n:.3g}": (1.5, 1.0, float(n)) for n in np.geomspace(0.05, 3.0, 24)},
}
BAND_TIGHT = dict(rtol=1e-12, atol=1e-14)


@jax.jit
def _dimensionless(alpha, beta, gamma, lam):
    """Each collision as a power law with m* = K = v0 = 1 (so C = Λ, T = 1), at the defaults."""
    unit = jc.Contact(1.0, 1.0, 1.0)
    one = lambda a, b, g, c: jc.collide(jc.PowerLaw(a, b, g, c, 1.0), unit, 1.0)  # noqa: E731
    return jax.vmap(one)(alpha, beta, gamma, lam)


@jax.jit
def _dimensionless_tight(alpha, beta, gamma, lam):
    unit = jc.Contact(1.0, 1.0, 1.0)
    one = lambda a, b, g, c: jc.collide(jc.PowerLaw(a, b, g, c, 1.0), unit, 1.0, **BAND_TIGHT)  # noqa: E731
    return jax.vmap(one)(alpha, beta, gamma, lam)


def boundaries(lo=-3.0, hi=10.0, steps=44):
    """log10 Λ of each band kind's separation boundary at the defaults, by bisection of the ODE
    path (inf where it separates up to Λ = 10^hi)."""
    ex = [jnp.asarray([v[i] for v in BAND_KINDS.values()]) for i in range(3)]
    low, high = np.full(len(BAND_KINDS), lo), np.full(len(BAND_KINDS), hi)
    top = np.asarray(_dimensionless(*ex, jnp.asarray(10.0**high)).separated)
    for _ in range(steps):
        mid = 0.5 * (low + high)
        sep = np.asarray(_dimensionless(*ex, jnp.asarray(10.0**mid)).separated)
        low, high = np.where(sep, mid, low), np.where(sep, high, mid)
    return np.where(top, np.inf, 0.5 * (low + high))


def near_boundary(points=16, seed=3):
    """The band within 1 % of every kind's boundary, at the default and tight tolerances: the
    outcomes (none EXHAUSTED), and every row against scipy. Returns lines to print."""
    rng = np.random.default_rng(seed)
    log_b = boundaries()
    lines = []
    reach = np.isfinite(log_b)
    lines.append(
        "Near the separation boundary (within 1 % of its Λ, both sides): boundaries log10 Λ_b "
        + ", ".join(f"{k} {b:.4f}" for k, b in zip(BAND_KINDS, log_b, strict=True))
    )
    names = [k for k, r in zip(BAND_KINDS, reach, strict=True) if r]
    ex = np.array([BAND_KINDS[k] for k in names])
    lam = 10.0 ** np.repeat(log_b[reach], points) * (1.0 + rng.uniform(-BAND, BAND, points * len(names)))
    ex = np.repeat(ex, points, axis=0)
    refs = [scipy_rebound(*e, x) for e, x in zip(ex, lam, strict=True)]
    ref_e = np.array([np.nan if r is None else r[0] for r in refs])
    ref_rep = np.array([np.nan if r is None or r[1] is None else r[1] for r in refs])
    for label, run, atol in (
        ("defaults", _dimensionless, 1e-10),
        ("rtol 1e-12", _dimensionless_tight, 1e-14),
    ):
        out = run(*(jnp.asarray(ex[:, i]) for i in range(3)), jnp.asarray(lam))
        outcome = np.asarray(out.outcome)
        floor = 100 * atol
        says = ref_e > floor
        borderline = (ref_e > floor / 2) & (ref_e < 2 * floor)
        sep = outcome == jc.Outcome.SEPARATED
        wrong = (sep != says) & ~borderline & np.isfinite(ref_e)
        both = sep & says
        rep = np.abs(np.asarray(out.restitution_no_attraction) - ref_rep)
        lines.append(
            f"  {label}: {len(lam)} rows ({len(names)} kinds); SEPARATED {int(sep.sum())}, CAPTURED "
            f"{int(np.sum(outcome == jc.Outcome.CAPTURED))}, "
            f"EXHAUSTED {int(np.sum(outcome == jc.Outcome.EXHAUSTED))} "
            f"(max steps {int(np.max(np.asarray(out.num_steps)))}); "
            f"verdict differs from scipy's on {int(wrong.sum())} "
            f"(borderline, scipy's e within 2x of {floor:g}: {int(borderline.sum())}; scipy failed: "
            f"{int(np.sum(~np.isfinite(ref_e)))}); max |e - scipy| where both separate "
            f"{np.max(np.abs(np.asarray(out.restitution) - ref_e)[both]) if both.any() else np.nan:.2e}; "
            f"max |e_rep - scipy| {np.nanmax(rep):.2e}"
        )
    beyond = [k for k, r in zip(BAND_KINDS, reach, strict=True) if not r]
    lines.append(f"  (kinds whose boundary lies beyond Λ = 1e10: {beyond})")
    return lines


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10**5
    rows, kinds = draw(n)
    t = time.perf_counter()
    out = jax.block_until_ready(_run({k: jnp.asarray(v) for k, v in rows.items()}))
    seconds = time.perf_counter() - t
    counts = check(rows, kinds, out)
    log = Log(__file__)
    log.machine()
    log.say(
        f"{n} random rows (seed 0), one batched call at the defaults: {seconds:.1f} s including the compile"
    )
    for k, v in counts.items():
        log.say(f"  {k}: {v}")
    t = time.perf_counter()
    lines = verify_outcomes(rows, kinds, out)
    log.say(f"Are the outcomes right? (scipy reference, {time.perf_counter() - t:.0f} s)")
    for line in lines:
        log.say(line)
    for line in near_boundary():
        log.say(line)
    for line in check_derivatives(rows, kinds, out):
        log.say(line)
    log.append()


if __name__ == "__main__":
    main()
