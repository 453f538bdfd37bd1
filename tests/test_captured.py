"""Captured collisions (over-damped: they never separate) and the separation boundary, every field
against references the solve did not produce: the linear spring-dashpot against its closed form
(Schwager & Pöschel 2007, the contact ending where the force vanishes) at damping ratios 0.5-10;
Kuwabara-Kono, Tsuji and the non-Newtonian dashpot (n 0.05-3) against scipy from half to a hundred
times their separation boundary; their derivatives against central differences of tight solves (and
of the closed form); and the time budget held on time, not on the solve's arc length. (The scan
within 1 % of every model's boundary is `benchmarks/physical_range_sweep.py`'s.)"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import reference_collision, TIGHT
import jaxcontact as jc

M, V0 = 2.6e-4, 1.0  # kg, m/s
CONTACT = jc.Contact(M, 2e-3, 1.1e11)  # m* (kg), R* (m), E* (Pa)
HERTZ = 4.0 / 3.0 * 1.1e11 * math.sqrt(2e-3)  # K = 4/3 E* √R*, N m^-3/2
LSD_K = 5e6  # N/m
TIGHT_LONG = dict(TIGHT, max_steps=16384)
FLOOR = 100 * 1e-10  # the rebound speed (in v0) the default solve resolves: 100·atol
FIELDS = (
    "restitution_no_attraction",
    "repulsive_time",
    "max_overlap",
    "max_force",
    "impulse_repulsive",
    "impulse_attractive",
)


def _damping(lam, alpha, beta, gamma, k):
    """The C of a power law m δ'' = -K δ^α - C δ^β sign(v)|v|^γ whose group is Λ = `lam` at
    (M, V0): Λ = C·D^(1+β)·v0^(γ-2)/m*, D = (m*·v0²/K)^(1/(1+α)) (docs/equations.md, "Scaling")."""
    d = (M * V0**2 / k) ** (1.0 / (1.0 + alpha))
    return lam * M / (d ** (1.0 + beta) * V0 ** (gamma - 2.0))


# ---------------------------------------------------------------------------------------------
# The linear spring-dashpot: closed forms.


def lsd_closed_form(z, m=M, k=LSD_K, v0=V0) -> dict:
    """Every field of the linear spring-dashpot m x'' = -k x - c x', c = 2 z √(m k), from first touch
    (x = 0, x' = v0): x = (v0/b) e^(-at) sin(bt) (sinh for z > 1), a = z ω, b = ω √|1 - z²|. The force
    k x + c x' first vanishes where x'' = 0: at b t = 2 atan2(b, a) (z < 1), 2 atanh(b/a) (z > 1), twice
    the time of maximum overlap; for z ≥ 1/2 the largest repulsive force is c·v0, at touch."""
    w = math.sqrt(k / m)
    a, b = z * w, w * math.sqrt(abs(1.0 - z * z))
    c = 2.0 * z * math.sqrt(m * k)
    if z < 1:
        t_max, t_rep = math.atan2(b, a) / b, 2.0 * math.atan2(b, a) / b
        x = lambda t: v0 / b * math.exp(-a * t) * math.sin(b * t)  # noqa: E731
        dx = lambda t: v0 / b * math.exp(-a * t) * (b * math.cos(b * t) - a * math.sin(b * t))  # noqa: E731
        e, t_c = math.exp(-a * math.pi / b), math.pi / b
    else:
        t_max, t_rep = math.atanh(b / a) / b, 2.0 * math.atanh(b / a) / b
        x = lambda t: v0 / b * math.exp(-a * t) * math.sinh(b * t)  # noqa: E731
        dx = lambda t: v0 / b * math.exp(-a * t) * (b * math.cosh(b * t) - a * math.sinh(b * t))  # noqa: E731
        e, t_c = 0.0, math.nan
    e_rep = -dx(t_rep) / v0
    assert z >= 0.5
    return dict(
        restitution=e,
        restitution_no_attraction=e_rep,
        contact_time=t_c,
        repulsive_time=t_rep,
        max_overlap=x(t_max),
        max_force=c * v0,
        impulse_repulsive=m * v0 * (1.0 + e_rep),
        impulse_attractive=m * v0 * (e_rep - e),
    )


@jax.jit
def _lsd(log_damping):
    """The linear spring-dashpot at the defaults, at each ln C (N s/m)."""
    return jax.vmap(lambda c: jc.collide(jc.LinearSpringDashpot(LSD_K, jnp.exp(c)), CONTACT, V0))(log_damping)


RATIOS = np.array([0.5, 0.95, 1.2, 1.5, 3.0, 10.0])  # damping ratios z


def _floats(out) -> dict:
    """The float fields of the repulsive phase, to differentiate."""
    return {field: getattr(out, field) for field in FIELDS}


def _lsd_log_damping(z):
    return np.log(2.0 * np.asarray(z) * math.sqrt(M * LSD_K))


def test_linear_spring_dashpot_against_the_closed_form():
    """Every field at z = 0.5-10, at the defaults: the restitutions and impulses within 1e-7 (in
    1 and m*·v0), the times, δ_max and the peak force within 1e-7 relative (the repulsive time
    may be NaN at z = 10, where the solve does not resolve the time of the force's turn to 1e-6);
    captured (no contact time) exactly where z ≥ 1, where x never returns to 0."""
    out = _lsd(jnp.asarray(_lsd_log_damping(RATIOS)))
    for i, z in enumerate(RATIOS):
        ref = lsd_closed_form(z)
        captured = z >= 1
        assert int(out.outcome[i]) == (jc.Outcome.CAPTURED if captured else jc.Outcome.SEPARATED), z
        assert float(out.restitution[i]) == pytest.approx(ref["restitution"], abs=1e-7)
        if captured:
            assert np.isnan(float(out.contact_time[i]))
        else:
            assert float(out.contact_time[i]) == pytest.approx(ref["contact_time"], rel=1e-7)
        for field in FIELDS:
            got, want = float(getattr(out, field)[i]), ref[field]
            if field == "repulsive_time" and z >= 10 and np.isnan(got):
                continue  # (not resolved at the defaults: the force's zero is crossed too slowly)
            if field.startswith("impulse"):
                assert got == pytest.approx(want, abs=1e-7 * M * V0), (z, field)
            elif field == "restitution_no_attraction":
                assert got == pytest.approx(want, abs=1e-7), (z, field)
            else:
                assert got == pytest.approx(want, rel=1e-7), (z, field)


def test_linear_spring_dashpot_derivatives_against_the_closed_form():
    """d/d(ln C) of every field of a captured (z = 1.2, 3) and a separating (z = 0.95) collision,
    forward and reverse mode, against a central difference of the closed form (step 1e-5 in ln C,
    error about 1e-10): within 1e-6 relative. The no-attraction restitution of a captured
    collision falls with the damping, its derivative nonzero."""
    z = np.array([0.95, 1.2, 3.0])
    x = jnp.asarray(_lsd_log_damping(z))
    forward = jax.jacfwd(lambda c: _floats(_lsd(c)))(x)
    h = 1e-5
    for i, zi in enumerate(z):
        up, down = lsd_closed_form(zi * math.exp(h)), lsd_closed_form(zi * math.exp(-h))
        for field in FIELDS:
            want = (up[field] - down[field]) / (2 * h)
            got = float(forward[field][i, i])
            scale = max(abs(want), 1e-3 * abs(up[field]))
            assert abs(got - want) <= 1e-6 * scale, (zi, field, got, want)
        if zi > 1:
            assert float(forward["restitution_no_attraction"][i, i]) < 0
    # Reverse mode: the gradient of the sum of the no-attraction restitutions.
    grad = jax.grad(lambda c: jnp.sum(_lsd(c).restitution_no_attraction))(x)
    np.testing.assert_allclose(
        np.asarray(grad), np.diag(np.asarray(forward["restitution_no_attraction"])), rtol=1e-10
    )


# ---------------------------------------------------------------------------------------------
# Kuwabara-Kono, Tsuji, the non-Newtonian dashpot: scipy.

# name: (exponents α, β, γ; log10 of its separation boundary Λ_b at the defaults, approximately:
# from the master tables, and for n = 0.05 from a scan of the ODE path; they only place the
# points). At n = 3 the boundary lies beyond Λ = 1e10 (the dashpot's |v|³ vanishes in the slow
# rebound, which always comes back): there the points are 0.5-100 times Λ = 100, heavily damped
# collisions that separate.
MODELS = {
    "KuwabaraKono": ((1.5, 0.5, 1.0), 1.7425),
    "Tsuji": ((1.5, 0.25, 1.0), 0.3433),
    "NN n=0.05": ((1.5, 1.0, 0.05), -0.1016),
    "NN n=0.2": ((1.5, 1.0, 0.2), 0.0177),
    "NN n=0.4": ((1.5, 1.0, 0.4), 0.2356),
    "NN n=1": ((1.5, 1.0, 1.0), 3.5116),
    "NN n=3": ((1.5, 1.0, 3.0), 2.0),
}
MULTIPLES = np.array([0.5, 2.0, 10.0, 100.0])  # Λ / Λ_b


def _model(name, damping, gamma=None):
    """The named class of `name` (the non-Newtonian dashpot with C = 4πμ)."""
    if name == "KuwabaraKono":
        return jc.KuwabaraKono(damping)
    if name == "Tsuji":
        return jc.Tsuji(damping)
    return jc.NonNewtonianDashpot(damping / (4 * math.pi), gamma)


@jax.jit
def _named(kk, ts, nn_c, nn_n):
    """Each named class at the defaults: Kuwabara-Kono and Tsuji at each C, the non-Newtonian
    dashpot at each (C, n). One compilation each."""
    one = lambda model: jc.collide(model, CONTACT, V0)  # noqa: E731
    return (
        jax.vmap(lambda c: one(jc.KuwabaraKono(c)))(kk),
        jax.vmap(lambda c: one(jc.Tsuji(c)))(ts),
        jax.vmap(lambda c, n: one(jc.NonNewtonianDashpot(c / (4 * math.pi), n)))(nn_c, nn_n),
    )


@jax.jit
def _tight(alpha, beta, gamma, damping):
    """Power laws with traced exponents at rtol 1e-12: the central differences' solves."""
    return jax.vmap(lambda a, b, g, c: jc.collide(jc.PowerLaw(a, b, g, c, HERTZ), CONTACT, V0, **TIGHT_LONG))(
        alpha, beta, gamma, damping
    )


def _cases(multiples):
    """(name, exponents, C) of every model at Λ = multiple·Λ_b, and the named-class solves."""
    cases = [
        (name, ex, _damping(10.0**log_b * m, *ex, HERTZ))
        for name, (ex, log_b) in MODELS.items()
        for m in multiples
    ]
    kk = jnp.asarray([c for name, _, c in cases if name == "KuwabaraKono"])
    ts = jnp.asarray([c for name, _, c in cases if name == "Tsuji"])
    nn = [(c, ex[2]) for name, ex, c in cases if name.startswith("NN")]
    out = _named(kk, ts, jnp.asarray([c for c, _ in nn]), jnp.asarray([n for _, n in nn]))
    rows = {"KuwabaraKono": 0, "Tsuji": 0, "NN": 0}
    results = []
    for name, ex, c in cases:
        key = name if name in rows else "NN"
        part = out[("KuwabaraKono", "Tsuji", "NN").index(key)]
        results.append((name, ex, c, jax.tree.map(lambda a, k=rows[key]: float(a[k]), part)))
        rows[key] += 1
    return results


@pytest.fixture(scope="module")
def beyond():
    """Every model from 0.5 to 100 times its boundary at the defaults, and scipy: over the whole
    time budget below the boundary, 20 T at twice it (Radau where heavily damped, which is stiff;
    LSODA for the shear-thinning dashpot), and to the force's turn beyond. (The captured verdicts
    themselves are checked against scipy over the whole budget by
    `benchmarks/physical_range_sweep.py`, on hundreds of rows.)"""
    rows = []
    for (name, ex, c, out), m in zip(_cases(MULTIPLES), np.tile(MULTIPLES, len(MODELS)), strict=True):
        # (DOP853 crawls through the turn of a shear-thinning dashpot, |v|^n with n < 1, and
        # Radau's Newton iteration fails on it: LSODA there.)
        method = "LSODA" if ex[2] < 1 else "DOP853" if m < 1 else "Radau"
        # Below the boundary the whole budget (a near-critical rebound creeps back slowly); at
        # twice it 20 T, to check the capture; beyond, only to the force's turn (scipy would
        # take minutes over each slow attractive creep).
        budget = 1e3 if m < 1 else 20.0
        ref = reference_collision(M, HERTZ, c, *ex, V0, budget=budget, method=method, repulsive_only=m > 2)
        rows.append((name, m, out, ref))
    return rows


@pytest.mark.slow
def test_captured_fields_against_scipy(beyond):
    """From 0.5 to 100 times the separation boundary, at the defaults: the no-attraction
    restitution within 1e-7 of scipy, δ_max and the peak force within 1e-6 relative, the repulsive
    impulse within 1e-7·m*·v0, the repulsive time within 1e-6 relative where it is a number (NaN
    only where the time of the force's turn is not resolved: a heavily damped rebound that creeps,
    e_rep below 1e-2, docs/solve.md); the outcome and the restitution as scipy's below the boundary
    (separated there), captured as scipy's at twice it (not back within 20 T); the contact time NaN
    exactly where captured, and a captured collision's attractive impulse m*·v0·e_rep."""
    for name, m, out, ref in beyond:
        label = f"{name} at {m}x the boundary"
        assert out.outcome in (jc.Outcome.SEPARATED, jc.Outcome.CAPTURED), label
        assert out.restitution_no_attraction == pytest.approx(ref.restitution_no_attraction, abs=1e-7), label
        if np.isnan(out.repulsive_time):
            # (Only where the rebound creeps along the force's zero: measured for e_rep from
            # 2e-6 to 3e-3 here, captured and separating; none above 0.02.)
            assert ref.restitution_no_attraction < 1e-2, label
        else:
            assert out.repulsive_time == pytest.approx(ref.repulsive_time, rel=1e-6), label
        assert out.max_overlap == pytest.approx(ref.max_overlap, rel=1e-6), label
        assert out.max_force == pytest.approx(ref.max_force, rel=1e-6), label
        assert out.impulse_repulsive == pytest.approx(ref.impulse_repulsive, abs=1e-7 * M * V0), label
        captured = out.outcome == jc.Outcome.CAPTURED
        assert np.isnan(out.contact_time) == captured, label
        if captured:
            assert out.restitution == 0.0
            assert out.impulse_attractive == pytest.approx(out.restitution_no_attraction * M * V0, rel=1e-12)
        if m < 1 and name != "NN n=3":
            assert ref.separated and out.outcome == jc.Outcome.SEPARATED, label
            assert out.restitution == pytest.approx(ref.restitution, abs=1e-7), label
            assert out.impulse_attractive == pytest.approx(ref.impulse_attractive, abs=1e-7 * M * V0), label
        if m == 2 and name != "NN n=3":
            assert not ref.separated and captured, label


@pytest.mark.slow
def test_captured_derivatives_against_central_differences():
    """d/d(ln C), and d/dn for the non-Newtonian dashpot, of every field of the repulsive phase, at
    2 times each model's boundary (captured, but at n = 3), forward mode, against central differences (step
    1e-5) of rtol-1e-12 solves: within 1e-6 relative (with a floor of 1e-3 of the field's value,
    for derivatives that nearly vanish, and of 1e-9 for e_rep's, which the solve resolves to about
    atol), the repulsive time within 1e-4 (at this damping the time
    of the force's turn is already ill-conditioned: the tight solve that differences it moves by
    about 1e-10 of it with the step). The no-attraction restitution's derivative in the damping is
    nonzero (negative)."""
    cases = _cases(np.array([2.0]))
    names = [name for name, *_ in cases]
    assert names[:2] == ["KuwabaraKono", "Tsuji"]
    log_c = jnp.log(jnp.asarray([c for _, _, c, _ in cases]))
    n = jnp.asarray([ex[2] for name, ex, _, _ in cases if name.startswith("NN")])
    k = len(names)

    def fields(x):
        parts = _named(jnp.exp(x[:1]), jnp.exp(x[1:2]), jnp.exp(x[2:k]), x[k:])
        return {f: jnp.concatenate([getattr(part, f) for part in parts]) for f in FIELDS}

    x = jnp.concatenate([log_c, n])

    def with_values(x):
        values = fields(x)  # (one solve: its values ride along as the aux output)
        return values, values

    jac, base = jax.jacfwd(with_values, has_aux=True)(x)
    alpha, beta, gamma = (jnp.asarray([ex[i] for _, ex, _, _ in cases]) for i in range(3))
    h = 1e-5
    nn = np.array([name.startswith("NN") for name in names])
    up = _tight(
        jnp.concatenate([alpha] * 2),
        jnp.concatenate([beta] * 2),
        jnp.concatenate([gamma, gamma + h * nn]),
        jnp.exp(jnp.concatenate([log_c + h, log_c])),
    )
    down = _tight(
        jnp.concatenate([alpha] * 2),
        jnp.concatenate([beta] * 2),
        jnp.concatenate([gamma, gamma - h * nn]),
        jnp.exp(jnp.concatenate([log_c - h, log_c])),
    )
    for i, name in enumerate(names):
        for field in FIELDS:
            tol = 1e-4 if field == "repulsive_time" else 1e-6
            value = float(getattr(up, field)[i])
            if np.isnan(float(base[field][i])):
                # (A repulsive time not resolved: NaN, and its derivative no answer either. It is
                # that of the `where` that chose the NaN, 0, so that a loss which masks the field
                # keeps a finite gradient.)
                assert field == "repulsive_time", (name, field)
                continue
            columns = [(i, i)] + ([(k + i, k + int(np.sum(nn[:i])))] if nn[i] else [])
            for row, column in columns:
                want = (float(getattr(up, field)[row]) - float(getattr(down, field)[row])) / (2 * h)
                got = float(jac[field][i, column])
                # (e_rep is resolved to about atol = 1e-10 in v0, the attraction condition's
                # slack: its derivative to 10 times that, absolutely. Measured: NN n = 1 at twice
                # its boundary, e_rep 2e-5, 4.8e-11 from the central difference.)
                # (The impulses, m*·v0·(1 + e_rep) and m*·v0·(e_rep - e), to 1e-8 in m*·v0: e
                # too is resolved absolutely.)
                floor = {"restitution_no_attraction": 1e-9}.get(
                    field, 1e-8 * M * V0 if "impulse" in field else 0.0
                )
                assert abs(got - want) <= max(tol * max(abs(want), 1e-3 * abs(value)), floor), (
                    name,
                    field,
                    row,
                    got,
                    want,
                )
        assert float(jac["restitution_no_attraction"][i, i]) < 0, name


# Rebounds that return to δ = 0 just within the default budget of 1000 T (m* = K = v0 = 1, so T = 1):
# (Λ, n, scipy's e). scipy (`benchmarks/physical_range_sweep.py`'s `scipy_rebound`: LSODA, rtol
# 1e-10, the rebound in (ξ, ln v)) separates each within 1010 T and not within 990 T.
WITHIN_BUDGET = [
    (29.363406301892077, 0.6043978897749651, 2.3135616992285767e-07),
    (145848.40406941023, 1.2318749814139263, 6.49949210049685e-07),
    (35367499.140431985, 1.4718974706700672, 9.024711477617235e-08),
]


def test_a_rebound_within_the_time_budget_separates():
    """The budget holds on time: non-Newtonian dashpots just past their boundary that return at
    999-999.8 T separate at the default budget of 1000 T, with scipy's e (to 1e-12) and the e and
    contact time of a solve given 1500 T; with a budget of 990 T they are captured. (Before issue
    32 the solve ended at arc length s = 1000, and s ≥ t: all three came back captured.)"""
    unit = jc.Contact(1.0, 1.0, 1.0)
    lam, n, e_scipy = (jnp.asarray(c) for c in zip(*WITHIN_BUDGET, strict=True))

    @jax.jit
    def solve(budget):
        one = lambda x, g: jc.collide(jc.PowerLaw(1.5, 1.0, g, x, 1.0), unit, 1.0, max_scaled_time=budget)  # noqa: E731
        return jax.vmap(one)(lam, n)

    default, longer, shorter = solve(1000.0), solve(1500.0), solve(990.0)
    assert np.all(np.asarray(default.outcome) == jc.Outcome.SEPARATED), np.asarray(default.outcome)
    np.testing.assert_allclose(default.restitution, e_scipy, atol=1e-12, rtol=0)
    np.testing.assert_allclose(default.restitution, longer.restitution, atol=1e-14, rtol=0)
    np.testing.assert_allclose(default.contact_time, longer.contact_time, rtol=1e-12)
    assert np.all((np.asarray(default.contact_time) > 990.0) & (np.asarray(default.contact_time) < 1000.0))
    assert np.all(np.asarray(shorter.outcome) == jc.Outcome.CAPTURED), np.asarray(shorter.outcome)


def test_a_rebound_that_turns_attractive_at_once():
    """Strongly shear-thinning dashpots far past their boundary (n 0.06-0.18, Λ 80-5.5e6; the rows
    of the physical-range sweep where scipy gives up): the force turns attractive as the rebound
    starts, so the no-attraction restitution is at most the creep speed at maximum overlap,
    (ξ_max^(α-β)/Λ)^(1/γ) (below 1e-24 v0 here), and the solve's is that to within atol: 0,
    positive zero, as is e; the collision is captured."""
    unit = jc.Contact(1.0, 1.0, 1.0)  # D = T = 1 at v0 = 1 m/s: Λ is the damping
    lam = jnp.array([5.9e3, 4.56e3, 5.5e6, 81.9])
    n = jnp.array([0.077, 0.183, 0.058, 0.079])
    out = jax.jit(jax.vmap(lambda x, g: jc.collide(jc.PowerLaw(1.5, 1.0, g, x, 1.0), unit, 1.0)))(lam, n)
    assert np.all(np.asarray(out.outcome) == jc.Outcome.CAPTURED), np.asarray(out.outcome)
    creep = (np.asarray(out.max_overlap) ** 0.5 / np.asarray(lam)) ** (1 / np.asarray(n))
    assert np.all(creep < 1e-24), creep
    e_rep, e = np.asarray(out.restitution_no_attraction), np.asarray(out.restitution)
    assert np.all((e_rep >= 0) & (e_rep <= creep + 1e-10)), e_rep
    assert not np.any(np.signbit(e_rep)) and not np.any(np.signbit(e)), (e_rep, e)
    assert np.all(e == 0)
