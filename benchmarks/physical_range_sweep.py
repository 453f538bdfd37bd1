"""A sweep of random parameter sets over the whole physical range (issue 6): every collision gives a
right answer or a flagged non-answer, never a NaN or a hang.

Each row draws a sphere on a wall and one force model:

- v0 log-uniform in [1e-4, 50] m/s; E* in [1e6, 1e12] Pa; R in [1e-5, 0.1] m; ρ in [100, 20000]
  kg/m³ (m* = ρ·4/3·π·R³);
- the non-Newtonian dashpot (40% of rows): μ log-uniform in [1, 1e9], n uniform in [0.1, 2.5];
- Kuwabara-Kono, Tsuji, Lee-Herrmann and the linear spring-dashpot (15% each): the damping C set
  from a dimensionless damping Λ (docs/equations.md, "Scaling") log-uniform in [1e-4, 1e2], which
  reaches far into the over-damped range, where δ need not return to 0 in finite time.

All rows run as `PowerLaw` models in batched calls (`jax.lax.map` over vmapped chunks). Checked for
every row: every field finite; 0 ≤ e ≤ 1; repulsive_time ≤ contact_time; max_force ≥ 0; max_overlap
at most the elastic bound (Hertz rows); for separated rows, the momentum identity
I_rep - I_att = m*·v0·(1 + e); for rows that did not separate, e = 0. Prints the counts, and appends
them to `benchmarks/RESULTS.md`.

Then it checks that the non-separations are real (not an artefact of our solver): for a random
sample of the rows that did not separate, and of those that did, scipy's LSODA stepper (rtol
1e-10) integrates the same dimensionless problem over the same budget of 1000 time scales T, and the
two verdicts are compared. For the linear spring-dashpot the verdict has a closed form: the
dimensionless oscillator ξ'' + Λξ' + ξ = 0 returns to ξ = 0 if and only if Λ < 2, with
e = exp(-πΛ/√(4 - Λ²)). (A rebound slower than 100·atol·v0 = 1e-8·v0 counts as not separated, in
`collide` and in the scipy check alike: see `Collision.separated`.)

Last, the derivatives (issue 14): ∂e/∂(ln C, ln v0) by forward mode at the defaults, finite on every
row, and on a sample of 300 separated rows within 1e-5 of central differences of tight solves.

Run: `.venv/bin/python benchmarks/physical_range_sweep.py [N]` (default 10^5).
"""

import functools
import pathlib
import sys
import time

import diffrax
import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import LSODA  # noqa: E402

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


@functools.partial(jax.jit, static_argnames="max_steps")
def _run(rows, max_steps=512):
    def one(r):
        model = jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], r["damping"], r["stiffness"])
        contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
        return jc.collide(model, contact, r["v0"][None], max_steps=max_steps)

    out = jax.lax.map(one, rows, batch_size=128)
    return jax.tree_util.tree_map(lambda x: x[:, 0], out)


TIGHT = dict(rtol=1e-12, atol=1e-14, max_steps=4096, solver=diffrax.Tsit5())


def _restitution(r, x, **options):
    """e at x = (ln C, ln v0) for one row."""
    model = jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], jnp.exp(x[0]), r["stiffness"])
    contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
    return jc.collide(model, contact, jnp.exp(x[1])[None], **options).restitution[0]


def _log_inputs(rows):
    return jnp.stack([jnp.log(rows["damping"]), jnp.log(rows["v0"])], axis=-1)


@jax.jit
def _derivatives(rows):
    """∂e/∂(ln C, ln v0) of every row at the default options (exact sensitivities, forward mode)."""
    one = lambda a: jax.jacfwd(lambda x: _restitution(a[0], x))(a[1])  # noqa: E731
    return jax.lax.map(one, (rows, _log_inputs(rows)), batch_size=128)


@jax.jit
def _central(rows, h=1e-5):
    """Central differences of tight solves (Tsit5, rtol 1e-12) in (ln C, ln v0), step h."""

    def one(a):
        r, x = a
        steps = h * jnp.eye(2)
        return jax.vmap(
            lambda d: (_restitution(r, x + d, **TIGHT) - _restitution(r, x - d, **TIGHT)) / (2 * h)
        )(steps)

    return jax.lax.map(one, (rows, _log_inputs(rows)), batch_size=16)


def check_derivatives(rows, out, sample=300, seed=2):
    """Lines: the derivatives are finite on every row, and on a random sample of separated rows
    (0.001 < e < 0.999) within 1e-5 of central differences of tight solves."""
    t = time.perf_counter()
    jac = np.asarray(jax.block_until_ready(_derivatives({k: jnp.asarray(v) for k, v in rows.items()})))
    lines = [
        f"Derivatives ∂e/∂(ln C, ln v0), every row, forward mode at the defaults: "
        f"{time.perf_counter() - t:.1f} s",
        f"  non-finite: {int(np.sum(~np.isfinite(jac).all(axis=1)))} of {len(jac)} rows",
    ]
    e = np.asarray(out.restitution)
    candidates = np.flatnonzero(np.asarray(out.separated) & (e > 1e-3) & (e < 0.999))
    pick = np.random.default_rng(seed).choice(candidates, min(sample, len(candidates)), replace=False)
    subset = {k: jnp.asarray(v[pick]) for k, v in rows.items()}
    fd = np.asarray(_central(subset))
    err = np.abs(jac[pick] - fd).max(axis=1)
    lines.append(
        f"  against central differences of tight solves, {len(pick)} sampled separated rows: "
        f"max |error| {err.max():.2e}, median {np.median(err):.2e}, above 1e-5: {int(np.sum(err > 1e-5))}"
    )
    return lines


def check(rows, kinds, out):
    """A dict of counts: rows, separated, each invariant's violations, non-separations by model."""
    separated = np.asarray(out.separated)
    invariants = collision_invariants(out, rows["mass"], rows["v0"], rows["stiffness"], rows["alpha"])
    return {
        "rows": len(separated),
        "separated": int(separated.sum()),
        **invariants,
        "not separated, by model": {k: int(np.sum(~separated & (kinds == k))) for k in KINDS},
    }


def scaled_group(rows):
    """Λ = C·D^(1+β)·v0^(γ-2)/m* of each row, D = (m*·v0²/K)^(1/(1+α)) (docs/equations.md, "Scaling")."""
    length = (rows["mass"] * rows["v0"] ** 2 / rows["stiffness"]) ** (1.0 / (1.0 + rows["alpha"]))
    return (
        rows["damping"] * length ** (1.0 + rows["beta"]) * rows["v0"] ** (rows["gamma"] - 2.0) / rows["mass"]
    )


def scipy_separates(alpha, beta, gamma, lam, budget=1e3, max_steps=20000):
    """Whether ξ'' = -ξ^α - Λ·ξ^β·sign(ξ')|ξ'|^γ (ξ clamped at 0), from ξ = 0, ξ' = 1, returns to
    ξ = 0 within `budget` time scales (scipy's LSODA stepper, rtol 1e-10): True, False, or None if
    it took more than `max_steps` steps (a stuck sphere with γ < 1 chatters about ξ' = 0)."""

    def rhs(t, y):
        xi = max(y[0], 0.0)
        return [y[1], -(xi**alpha) - lam * xi**beta * np.sign(y[1]) * abs(y[1]) ** gamma]

    solver = LSODA(rhs, 0.0, [0.0, 1.0], budget, rtol=1e-10, atol=1e-14)
    for _ in range(max_steps):
        if solver.status != "running":
            return False
        solver.step()
        if solver.y[0] < 0.0:
            # As in `collide`: a crossing slower than 100·atol is numerical creep, not a rebound.
            return bool(-solver.y[1] > 1e-8)
    return None


def verify_non_separations(rows, kinds, out, sample=200, seed=1):
    """Compare our separated flags with scipy's on a random sample of each verdict, and with the
    closed form for the linear spring-dashpot rows. Returns lines to print."""
    rng = np.random.default_rng(seed)
    separated = np.asarray(out.separated)
    lam = scaled_group(rows)
    lines = []
    for verdict in (False, True):
        pool = np.flatnonzero(separated == verdict)
        picked = rng.choice(pool, min(sample, pool.size), replace=False)
        verdicts = [
            scipy_separates(rows["alpha"][i], rows["beta"][i], rows["gamma"][i], lam[i]) for i in picked
        ]
        agree = sum(v is verdict for v in verdicts)
        undecided = sum(v is None for v in verdicts)
        disagree = np.array([i for i, v in zip(picked, verdicts, strict=True) if v is (not verdict)], int)
        lines.append(
            f"  scipy agrees on {agree}/{picked.size} sampled rows that "
            f"{'separated' if verdict else 'did not separate'}, undecided (over 20000 steps) on {undecided}; "
            f"disagrees on {disagree.size}: {sorted(set(kinds[disagree].tolist()))}"
        )
        if disagree.size and not verdict:
            # Rows that ran out of steps while creeping out: do they separate with 8 times the budget?
            again = _run({k: jnp.asarray(v[disagree]) for k, v in rows.items()}, max_steps=4096)
            lines.append(
                f"    with max_steps=4096 instead of 512, {int(np.sum(again.separated))} of them separate, "
                f"with e at most {float(np.max(again.restitution)):.2e}"
            )
    # The linear spring-dashpot: e = exp(-πΛ/√(4 - Λ²)) for Λ < 2, and no return for Λ ≥ 2. Our
    # flag must say e > 100·atol = 1e-8, but for a closed-form e within 1% of that floor.
    linear = kinds == "linear"
    exact = np.exp(-np.pi * lam / np.sqrt(np.maximum(4.0 - lam**2, 1e-300)))[linear]
    clear = np.abs(np.log(np.maximum(exact, 1e-300) / 1e-8)) > 0.01
    wrong = int(np.sum(clear & ((exact > 1e-8) != separated[linear])))
    e = np.asarray(out.restitution)[linear]
    lines.append(
        f"  linear spring-dashpot rows whose flag differs from the closed form: {wrong}/{linear.sum()}; "
        f"max |e - exp(-πΛ/√(4 - Λ²))| where separated: {np.max(np.abs(e - exact)[separated[linear]]):.2e}"
    )
    steps = np.asarray(out.num_steps)[~separated]
    if steps.size:
        lines.append(
            f"  solver steps of the rows that did not separate: median {np.median(steps):.0f}, "
            f"max {steps.max()}"
        )
    return lines


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10**5
    rows, kinds = draw(n)
    t = time.perf_counter()
    out = jax.block_until_ready(_run({k: jnp.asarray(v) for k, v in rows.items()}))
    seconds = time.perf_counter() - t
    counts = check(rows, kinds, out)
    log = Log(__file__)
    log.say(f"{n} random rows (seed 0), one batched call: {seconds:.1f} s including the compile")
    for k, v in counts.items():
        log.say(f"  {k}: {v}")
    steps = np.asarray(out.num_steps)
    log.say(f"  solver steps per collision: median {np.median(steps):.0f}, max {steps.max()}")
    t = time.perf_counter()
    lines = verify_non_separations(rows, kinds, out)
    log.say(f"Are the non-separations real? (scipy reference, {time.perf_counter() - t:.0f} s)")
    for line in lines:
        log.say(line)
    for line in check_derivatives(rows, out):
        log.say(line)
    log.append()


if __name__ == "__main__":
    main()
