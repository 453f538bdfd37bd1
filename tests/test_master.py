"""The master-curve fast path (`collide(..., method="master")`) and its inverse, against the ODE
path at fresh random points (not table points), the scaling law's monotonicity, and `calibrate`."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import TIGHT, V0
import jaxcontact as jc

TABLES = jc.load_tables()
FIELDS = ("restitution", "contact_time", "repulsive_time", "max_overlap", "max_force", "impulse_repulsive")


def _fresh_points(name, count, seed):
    """Random (log10 Λ, n) in the range the table serves, off its grid (uniform in its first
    coordinate, so graded towards the separation boundary as the grid is)."""
    table = TABLES[name]
    rng = np.random.default_rng(seed)
    (lo, hi), *rest = table.bounds
    x = rng.uniform(lo, hi, count)
    n = rng.uniform(*rest[0], count) if rest else None
    return np.asarray(table.log_lam(jnp.asarray(x), None if n is None else jnp.asarray(n))), n


def _models_at(name, x, n, contact, v0):
    """A model of class `name` whose group at (contact, v0) is log10 Λ = x (and n): C = Λ over
    the Λ of the model with C = 1 (`jc.scale`)."""
    cls = getattr(jc, name)
    k = jnp.full(x.shape, 3e5) if cls is jc.LinearSpringDashpot else None  # a linear spring's own K, N/m
    gamma = None if n is None else jnp.asarray(n)
    unit = cls.from_damping(jnp.ones(x.shape), gamma=gamma, stiffness=k)
    lam = jax.vmap(lambda m, v: jc.scale(m, contact, v).lam)(unit, jnp.asarray(v0))
    return cls.from_damping(10.0 ** jnp.asarray(x) / lam, gamma=gamma, stiffness=k)


def _model_at(name, log_lam, n):
    """One model of class `name` with group log10 Λ = `log_lam` (and index n) at v0 = 1 m/s."""
    model = _models_at(
        name, np.array([log_lam]), None if n is None else np.array([n]), CONTACT, np.array([1.0])
    )
    return jax.tree.map(lambda a: a[0] if jnp.ndim(a) else a, model)


CONTACT = jc.Contact(2.6e-4, 2e-3, 1.1e11)
# The tables' own solve (near the separation boundary a creeping overlap needs more steps).
REFERENCE = dict(TIGHT, max_steps=16384)


@jax.jit
def _ode(alpha, beta, gamma, damping, stiffness, v0, budget=1e3):
    """The same collisions as `PowerLaw` models with traced exponents (and time budget, in T): one
    compilation for all."""

    def one(a, b, g, c, k, v):
        return jc.collide(jc.PowerLaw(a, b, g, c, k), CONTACT, v, **REFERENCE, max_scaled_time=budget)

    return jax.vmap(one)(alpha, beta, gamma, damping, stiffness, v0)


def _reference(args, budget=1e3):
    """`_ode` at the concatenated `args` ((α, β, γ, C, K, v0) arrays), padded to the fresh
    fixture's length so that it compiles once."""
    args = [jnp.concatenate(a) for a in zip(*args, strict=True)]
    size = args[0].shape[0]
    assert size <= REFERENCE_SIZE
    padded = [jnp.concatenate([a, jnp.broadcast_to(a[-1:], (REFERENCE_SIZE - size,))]) for a in args]
    out = _ode(*padded, jnp.asarray(budget, float))
    return jax.tree.map(lambda a: a[:size], out)


def _as_power_law(model, x):
    pl = model.as_power_law(CONTACT)
    full = lambda a: jnp.broadcast_to(jnp.asarray(a, float), x.shape)  # noqa: E731
    return full(pl.alpha), full(pl.beta), full(pl.gamma), full(pl.damping), full(pl.stiffness_)


COUNT = 256
REFERENCE_SIZE = COUNT * len(TABLES)


@pytest.fixture(scope="module")
def fresh():
    """For every table: 256 fresh points, the master path's and the ODE's collisions there."""
    cases, args = {}, []
    for name in TABLES:
        x, n = _fresh_points(name, COUNT, seed=len(name))
        v0 = np.exp(np.random.default_rng(1).uniform(np.log(1e-3), np.log(50.0), x.size))
        model = _models_at(name, x, n, CONTACT, v0)
        cases[name] = (model, v0)
        args.append((*_as_power_law(model, x), jnp.asarray(v0)))
    slow = _reference(args)
    out = {}
    for k, (name, (model, v0)) in enumerate(cases.items()):
        fast = jax.vmap(lambda m, v: jc.collide(m, CONTACT, v, method="master"))(model, jnp.asarray(v0))
        out[name] = (fast, jax.tree.map(lambda a, k=k: a[COUNT * k : COUNT * (k + 1)], slow))
    return out


# The accuracy docs/master.md ("Accuracy") promises at fresh points, per table: (restitution,
# absolute; times, overlap and impulse, relative; peak force, relative), and for the non-Newtonian
# dashpot below n = 0.55, where the upper edge bends from the physical boundary to its line.
PROMISED = {
    "fixed": (3e-9, 1e-6, 5e-4),
    "NonNewtonianDashpot": (1.1e-7, 1.1e-6, 1.2e-3),
    "bend": (1.2e-6, 1.2e-5, 1.2e-3),
}


@pytest.mark.parametrize("name", list(TABLES))
def test_master_matches_the_ode_at_fresh_points(fresh, name):
    """At 256 random points of each table's range that are not table points, against a tight ODE
    solve, at the accuracy docs/master.md promises (`PROMISED`): for Kuwabara-Kono, Tsuji,
    Lee-Herrmann and the linear spring-dashpot the restitution within 3e-9, the times, overlap and
    impulse within 1e-6 relative, the peak force (it has kinks where the largest of |F| at touch,
    at the first force peak and at the deepest overlap changes) within 5e-4; for the non-Newtonian
    dashpot 1.1e-7, 1.1e-6 and 1.2e-3, and at n < 0.55 1.2e-6, 1.2e-5 and 1.2e-3."""
    fast, slow = fresh[name]
    assert np.all(np.asarray(slow.separated)) and np.all(np.asarray(fast.separated))
    _, n = _fresh_points(name, COUNT, seed=len(name))
    bend = np.zeros(COUNT, bool) if n is None else n < 0.55
    main = PROMISED.get(name, PROMISED["fixed"])
    for where, (e_tol, rel, force) in ((~bend, main), (bend, PROMISED["bend"])):
        np.testing.assert_allclose(fast.restitution[where], slow.restitution[where], atol=e_tol, rtol=0)
        for field in FIELDS[1:]:
            got, ref = np.asarray(getattr(fast, field))[where], np.asarray(getattr(slow, field))[where]
            tol = force if field == "max_force" else rel
            np.testing.assert_allclose(got, ref, rtol=tol, err_msg=field)


def test_restitution_falls_strictly_with_lambda_on_every_column():
    """e = f(Λ, n) is strictly decreasing in Λ at every tabulated n (the inverse is well posed)."""
    for name, table in TABLES.items():
        e = np.asarray(table.values.restitution)
        step = np.diff(e, axis=0)
        # Strictly where the change is above round-off (near Λ → 0, e = 1 - O(Λ) to 1e-15).
        assert np.all(step < 1e-13), name
        assert np.all(step[1.0 - e[1:] > 1e-9] < 0), name


@pytest.mark.slow  # (40 s: in make test, out of the 3-minute test-fast)
def test_gradients_match_the_ode_path(table3):
    """∂e/∂(ln μ, n) of the master path against the ODE path's exact forward derivatives (issue
    8), within 1e-6: on the SS sphere's Table 3 model, and at n = 0.7 and 2.8 on a light one;
    ∂e/∂ln C of Kuwabara-Kono, Tsuji and Lee-Herrmann within 1e-7."""
    contact, true, _ = table3["SS"]
    light = jc.Contact(6.1e-6, 0.9e-3, 3.3e9)
    v0 = jnp.geomspace(0.05, 20.0, 7)

    def e(theta, contact, method, **kw):
        model = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return jc.collide(model, contact, v0, method=method, **kw).restitution

    for c, mu, n in ((contact, true.mu, true.n), (light, 4e3, 0.7), (light, 9e4, 2.8)):
        theta = jnp.array([np.log(mu), n])
        fast = jax.jacfwd(lambda t, c=c: e(t, c, "master"))(theta)
        slow = jax.jacfwd(lambda t, c=c: e(t, c, "ode", **REFERENCE))(theta)
        np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-6, err_msg=f"{mu}, {n}")
    for cls, damping in ((jc.KuwabaraKono, 2e3), (jc.Tsuji, 30.0), (jc.LeeHerrmann, 5.0)):

        def f(log_c, method, cls=cls, **kw):
            return jc.collide(cls(jnp.exp(log_c)), contact, v0, method=method, **kw).restitution

        fast = jax.jacfwd(lambda c: f(c, "master"))(jnp.log(damping))
        slow = jax.jacfwd(lambda c: f(c, "ode", **REFERENCE))(jnp.log(damping))
        np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-7, err_msg=cls.__name__)


def test_shear_thinning_gradients_against_the_ode_path(materials):
    """∂e/∂(ln μ, n) of the master path on a 4 mm polypropylene-like sphere (the reproduction's
    assumed constants) for n from 0.2 to 0.55, against the ODE path's exact derivatives of tight
    solves: ∂e/∂ln μ within 1e-6 everywhere; ∂e/∂n within 5e-6 except for n in about
    [0.34, 0.52], where the table's upper edge bends from the physical boundary to its line and the
    master path's ∂e/∂n is off by up to 7e-5 (docs/master.md, "Derivatives"). At the lower end of
    the table's n, n = 0.2, the derivative is the table's own, not halved by a clip."""
    contact = jc.Contact.sphere_wall(jc.assumed_materials("particle/wall")["PP"], materials["SS"])
    v0 = jnp.geomspace(0.1, 10.0, 5)

    def e(theta, method, **kw):
        model = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return jc.collide(model, contact, v0, method=method, **kw).restitution

    slow = jax.jit(jax.jacfwd(lambda t: e(t, "ode", **REFERENCE)))
    for n, tol in ((0.2, 5e-6), (0.21, 5e-6), (0.3, 5e-6), (0.35, 1e-4), (0.5, 1e-4), (0.55, 5e-6)):
        for mu in (3e3, 1e4):
            theta = jnp.array([np.log(mu), n])
            fast = np.asarray(jax.jacfwd(lambda t: e(t, "master"))(theta))
            error = np.abs(fast - np.asarray(slow(theta))).max(axis=0)
            assert error[0] < 1e-6 and error[1] < tol, (n, mu, error)


def test_a_refusal_is_the_same_error_under_differentiation(materials):
    """A collision the table does not serve raises the same ValueError under an eager jax.jacfwd
    or jax.grad of the model's parameters as without (once a ConcretizationTypeError), and under
    jit gives NaN values and derivatives with Outcome.OUTSIDE_TABLE."""
    contact = jc.Contact.sphere_wall(jc.assumed_materials("particle/wall")["PP"], materials["SS"])
    v0 = jnp.array([0.1, 1.0])

    def e(theta):
        model = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return jc.collide(model, contact, v0, method="master").restitution

    theta = jnp.array([np.log(1e5), 0.45])
    for f in (e, jax.jacfwd(e), jax.grad(lambda t: e(t).sum())):
        with pytest.raises(ValueError, match="outside the range the NonNewtonianDashpot table serves"):
            f(theta)
    jac = np.asarray(jax.jit(jax.jacfwd(e))(theta))

    def collide(t):
        return jc.collide(jc.NonNewtonianDashpot(jnp.exp(t[0]), t[1]), contact, v0, method="master")

    out = jax.jit(collide)(theta)
    assert np.all(np.asarray(out.outcome) == jc.Outcome.OUTSIDE_TABLE) and np.all(np.isnan(jac))


def test_outside_the_tables_raises_or_flags():
    model = jc.NonNewtonianDashpot(1.6e5, 1.3)
    with pytest.raises(ValueError, match="outside the range the NonNewtonianDashpot table serves"):
        jc.collide(model, CONTACT, jnp.array([1.0, 1e-14]), method="master")
    with pytest.raises(ValueError, match="n in"):
        jc.collide(jc.NonNewtonianDashpot(1.6e5, 4.0), CONTACT, 1.0, method="master")
    with pytest.raises(ValueError, match="Λ = -inf, outside the range the LeeHerrmann"):  # Hertz: LH, C = 0
        jc.collide(jc.Hertz(), CONTACT, 1.0, method="master")
    traced = jax.jit(lambda v: jc.collide(model, CONTACT, v, method="master"))(jnp.array([1.0, 1e-14]))
    assert bool(traced.separated[0]) and not bool(traced.separated[1])
    assert np.isfinite(float(traced.restitution[0])) and np.isnan(float(traced.restitution[1]))


# The ODE references beyond the separation boundary run with a short time budget: the fields of the
# repulsive phase end within a few T and do not depend on it (the attractive phase, which a
# captured collision creeps through for hundreds of T at the default budget, can run out of steps).
CAPTURED_BUDGET = 20.0
REPULSIVE = ("restitution_no_attraction", "repulsive_time", "max_overlap", "max_force")


def _check_captured(fast, slow, v0):
    """The master path's captured collisions against tight ODE solves: e_rep within 1e-7, the
    overlap within 1e-5 relative, the peak force within 2e-3, the impulses from them exactly;
    e = 0, no contact time, outcome CAPTURED, on both paths; no repulsive time on the master path
    (ill-conditioned when heavily damped: not tabulated)."""
    for out in (fast, slow):
        assert np.all(np.asarray(out.outcome) == jc.Outcome.CAPTURED)
        assert np.all(np.asarray(out.restitution) == 0.0) and np.all(np.isnan(np.asarray(out.contact_time)))
    e_fast, e_slow = np.asarray(fast.restitution_no_attraction), np.asarray(slow.restitution_no_attraction)
    np.testing.assert_allclose(e_fast, e_slow, atol=1e-7, rtol=0)
    assert np.all(np.isnan(np.asarray(fast.repulsive_time)))
    for field, tol in (("max_overlap", 1e-5), ("max_force", 2e-3)):
        got, ref = np.asarray(getattr(fast, field)), np.asarray(getattr(slow, field))
        np.testing.assert_allclose(got, ref, rtol=tol, err_msg=field)
    momentum = CONTACT.mass * np.asarray(v0)
    np.testing.assert_allclose(fast.impulse_repulsive, momentum * (1 + e_fast), rtol=1e-14)
    np.testing.assert_allclose(fast.impulse_attractive, momentum * e_fast, rtol=1e-14)
    np.testing.assert_allclose(slow.impulse_attractive, momentum * e_slow, rtol=1e-12)
    np.testing.assert_allclose(
        fast.impulse_attractive, slow.impulse_attractive, atol=1e-7 * momentum.max(), rtol=0
    )


def _beyond_points(seed=32):
    """{(name, n): log10 Λ} from just past the separation boundary (where the master path calls a
    collision captured) to the repulsive table's upper edge, random between: 128 per
    fixed-exponent table, 96 at each of eight n from the table's lower end, 0.2, to 0.88 (above
    about 0.9 the boundary lies beyond the repulsive table's top, log10 Λ = 3)."""
    from jaxcontact._master.evaluate import BOUNDARY_TOLERANCE

    rng = np.random.default_rng(seed)
    points = {}
    for name, table in TABLES.items():
        rep = table.repulsive
        many = name != "NonNewtonianDashpot"
        for n in [None] if many else [0.2, 0.25, 0.3, 0.4, 0.5, 0.6, 0.75, 0.88]:
            nn = None if n is None else jnp.asarray(n)
            lo = float(table.separation_boundary(nn)) + BOUNDARY_TOLERANCE + 1e-3
            hi = float(rep.log_lam_bounds(nn)[1]) - 1e-9
            count = 128 if many else 96
            points[name, n] = np.concatenate([[lo, hi], rng.uniform(lo, hi, count - 2)])
    return points


@pytest.fixture(scope="module")
def beyond():
    """At every point of `_beyond_points`, at random v0 from 1e-3 to 50 m/s: the master path's
    and the ODE path's collisions (one call of the shared, compiled reference)."""
    cases, args = {}, []
    for (name, n), x in _beyond_points().items():
        v0 = np.exp(np.random.default_rng(7).uniform(np.log(1e-3), np.log(50.0), x.size))
        model = _models_at(name, x, None if n is None else np.full(x.shape, n), CONTACT, v0)
        cases[name, n] = (model, v0)
        args.append((*_as_power_law(model, x), jnp.asarray(v0)))
    slow = _reference(args, CAPTURED_BUDGET)
    out, start = {}, 0
    for key, (model, v0) in cases.items():
        fast = jax.vmap(lambda m, v: jc.collide(m, CONTACT, v, method="master"))(model, jnp.asarray(v0))
        size = v0.size
        out[key] = (fast, jax.tree.map(lambda a, s=start, z=size: a[s : s + z], slow), v0)
        start += size
    return out


@pytest.mark.slow  # (its fixture: 2 minutes alone, for the shared reference's compilation)
@pytest.mark.parametrize("key", list(_beyond_points()), ids=lambda k: f"{k[0]}-{k[1]}")
def test_master_matches_the_ode_beyond_the_separation_boundary(beyond, key):
    """Beyond the separation boundary, from just past it to the repulsive table's edge (log10 Λ =
    3, lower at n < 0.5), at random points: every field of the master path's captured collisions
    against tight ODE solves, as `_check_captured` says."""
    fast, slow, v0 = beyond[key]
    _check_captured(fast, slow, v0)


def _lsd(log_lam, v0=1.0, k=3e5):
    """A linear spring-dashpot (K = `k` N/m) on CONTACT with group log10 Λ = `log_lam` (Λ = 2ζ,
    ζ the damping ratio): Λ = C/√(K m*) for this model."""
    m = CONTACT.mass
    return jc.LinearSpringDashpot.from_damping(10.0**log_lam * np.sqrt(k * m), stiffness=k)


def test_the_linear_spring_dashpot_beyond_critical_damping_has_its_closed_form():
    """Over-damped (ζ > 1), the linear spring-dashpot's overlap is δ = (v0/b) e^{-at} sinh bt, with
    a = ζω, b = ω√(ζ² - 1), ω = √(K/m*); its force Kδ + Cv vanishes at t* with tanh bt* =
    2ab/(a² + b²), and e_rep = -e^{-at*}(cosh bt* - (a/b) sinh bt*); the deepest overlap is at
    tanh bt = b/a; the largest force is C·v0, at touch. The master path against these from just
    past the tabulated boundary (Λ = 1.97, ζ = 0.99, is the boundary of the ODE's resolution; the
    closed form holds from ζ = 1) to Λ = 1000."""
    table = TABLES["LinearSpringDashpot"]
    lo = max(float(table.separation_boundary()) + 0.011, np.log10(2.0) + 1e-6)
    log_lam = np.concatenate([[lo], np.linspace(0.32, 3.0, 12)])
    v0 = np.geomspace(0.01, 20.0, log_lam.size)
    k, m = 3e5, CONTACT.mass
    models = [_lsd(x, v, k) for x, v in zip(log_lam, v0, strict=True)]
    fast = [jc.collide(model, CONTACT, v, method="master") for model, v in zip(models, v0, strict=True)]
    omega = np.sqrt(k / m)
    zeta = 10.0**log_lam / 2
    a, b = zeta * omega, omega * np.sqrt(zeta**2 - 1)
    t_star = np.arctanh(2 * a * b / (a**2 + b**2)) / b
    e_rep = -np.exp(-a * t_star) * (np.cosh(b * t_star) - a / b * np.sinh(b * t_star))
    t_max = np.arctanh(b / a) / b
    overlap = v0 / b * np.exp(-a * t_max) * np.sinh(b * t_max)
    force = 10.0**log_lam * np.sqrt(k * m) * v0
    got = {f: np.array([float(getattr(c, f)) for c in fast]) for f in REPULSIVE}
    np.testing.assert_allclose(got["restitution_no_attraction"], e_rep, atol=1e-7, rtol=0)
    assert np.all(np.isnan(got["repulsive_time"])) and np.all(t_star > 0)
    np.testing.assert_allclose(got["max_overlap"], overlap, rtol=1e-5)
    np.testing.assert_allclose(got["max_force"], force, rtol=2e-3)
    assert all(int(c.outcome) == jc.Outcome.CAPTURED and float(c.restitution) == 0.0 for c in fast)


@pytest.mark.parametrize(
    "name, n, above",
    [
        ("LinearSpringDashpot", None, 0.05),
        ("Tsuji", None, 0.05),
        ("LeeHerrmann", None, 0.05),
        ("KuwabaraKono", None, 0.3),
        ("NonNewtonianDashpot", 0.2, 0.05),
        ("NonNewtonianDashpot", 0.3, 0.05),
        ("NonNewtonianDashpot", 0.88, 0.05),
    ],
)
def test_beyond_the_separation_boundary_it_says_so(name, n, above):
    """Above the tabulated boundary the master path reports the collision captured, as a tight
    ODE solve does, with every field: e = 0, no contact time, the repulsive phase's fields and
    the impulses from its repulsive table (the linear spring-dashpot's boundary is Λ = 2 exactly,
    less the resolution: e = exp(-πΛ/√(4 - Λ²)) falls below 1e-8 of v0 there); between the range
    served and the boundary it refuses; beyond its repulsive table too."""
    table = TABLES[name]
    nn = None if n is None else jnp.asarray(n)
    boundary = float(table.separation_boundary(nn))
    if name == "LinearSpringDashpot":
        lam = 10**boundary
        assert 1e-9 < np.exp(-np.pi * lam / np.sqrt(4 - lam**2)) < 1.1e-8 and lam < 2
    model = _model_at(name, boundary + above, n)
    fast = jc.collide(model, CONTACT, jnp.ones(1), method="master")
    x = np.array([boundary + above])
    args = [(*_as_power_law(model, x), jnp.ones(1))]
    slow, default = _reference(args, CAPTURED_BUDGET), _reference(args)
    # (At the default budget, just past the boundary, the attractive phase may run out of steps.)
    assert not bool(default.separated[0]) or float(default.restitution[0]) <= 1e-8
    _check_captured(fast, slow, np.ones(1))
    top = float(table.log_lam_bounds(nn)[1])
    inside = _model_at(name, 0.5 * (top + boundary), n)
    with pytest.raises(ValueError, match="stops separating above"):
        jc.collide(inside, CONTACT, 1.0, method="master")
    far = _model_at(name, float(table.repulsive.log_lam_bounds(nn)[1]) + 0.01, n)
    with pytest.raises(ValueError, match="its repulsive table the captured collisions beyond up to"):
        jc.collide(far, CONTACT, 1.0, method="master")


def test_beyond_the_repulsive_table_it_refuses():
    """Beyond the repulsive table (log10 Λ above its edge, or n above 0.95, where the boundary
    lies beyond log10 Λ = 3: at the table's end n = 3 it is 10) the master path raises for
    concrete inputs, and under jit gives NaN for every field (and its derivative), with
    Outcome.OUTSIDE_TABLE; and one call across the boundary gives each collision its own."""
    n3 = _model_at("NonNewtonianDashpot", 10.5, 3.0)
    with pytest.raises(ValueError, match="repulsive table covers the captured collisions beyond only for n"):
        jc.collide(n3, CONTACT, 1.0, method="master")
    kk = jc.KuwabaraKono(float(_model_at("KuwabaraKono", 2.5, None).damping))  # log10 Λ = 2.5 at 1 m/s
    # Kuwabara-Kono's Λ grows as v0^(1/5): log10 Λ = 1.6 (separated), 2.5 (captured), 3.2 (beyond).
    v0 = jnp.array([10 ** (5 * (1.6 - 2.5)), 1.0, 10 ** (5 * (3.2 - 2.5))])
    lam = lambda v: float(jnp.log10(jc.scale(kk, CONTACT, v).lam))  # noqa: E731
    assert np.allclose([lam(float(v)) for v in v0], [1.6, 2.5, 3.2], atol=1e-9, rtol=0)
    with pytest.raises(ValueError, match="up to 3"):
        jc.collide(kk, CONTACT, v0, method="master")

    def f(log_c, v):
        return jc.collide(jc.KuwabaraKono(jnp.exp(log_c)), CONTACT, v, method="master")

    out = jax.jit(f)(jnp.log(kk.damping), v0)
    assert [int(o) for o in out.outcome] == [
        jc.Outcome.SEPARATED,
        jc.Outcome.CAPTURED,
        jc.Outcome.OUTSIDE_TABLE,
    ]
    for field in REPULSIVE + ("restitution", "impulse_repulsive", "impulse_attractive"):
        # (A captured collision has no repulsive time on the master path.)
        finite = [0] if field == "repulsive_time" else [0, 1]
        assert np.all(np.isfinite(np.asarray(getattr(out, field))[finite])), field
        assert np.isnan(float(getattr(out, field)[2])), field
    d = jax.jit(jax.jacfwd(lambda c: f(c, v0).restitution_no_attraction))(jnp.log(kk.damping))
    assert np.all(np.isfinite(np.asarray(d)[:2])) and np.isnan(float(d[2]))
    concrete = jc.collide(kk, CONTACT, v0[:2], method="master")
    np.testing.assert_allclose(
        concrete.restitution_no_attraction, out.restitution_no_attraction[:2], rtol=1e-12
    )


@pytest.mark.slow  # (30 s)
def test_the_derivatives_beyond_the_boundary_match_central_differences_of_the_ode():
    """∂(e_rep, repulsive time, δ_max)/∂ln C of the master path beyond the separation boundary
    against central differences (h = 1e-4) of tight ODE solves, for every fixed-exponent model
    and the non-Newtonian dashpot at n = 0.3 and 0.6, just past the boundary and far beyond."""
    cases = []
    for name, table in TABLES.items():
        for n in [None] if name != "NonNewtonianDashpot" else [0.3, 0.6]:
            nn = None if n is None else jnp.asarray(n)
            lo = float(table.separation_boundary(nn)) + 0.03
            hi = float(table.repulsive.log_lam_bounds(nn)[1]) - 0.03
            for x in (lo, 0.5 * (lo + hi), hi):
                cases.append((name, n, x))
    h = 1e-4
    args, fast = [], []
    for name, n, x in cases:
        xs = np.array([x])
        alpha, beta, gamma, damping, stiffness = (
            float(a[0]) for a in _as_power_law(_model_at(name, x, n), xs)
        )

        def out(log_c, alpha=alpha, beta=beta, gamma=gamma, stiffness=stiffness):
            # (A PowerLaw with a table's exponents is served by that table.)
            model = jc.PowerLaw(alpha, beta, gamma, jnp.exp(log_c), stiffness)
            c = jc.collide(model, CONTACT, 1.0, method="master")
            return jnp.stack([c.restitution_no_attraction, c.max_overlap])

        log_c = jnp.log(damping)
        fast.append((np.asarray(out(log_c)), np.asarray(jax.jacfwd(out)(log_c))))
        for sign in (1, -1):
            full = lambda a: jnp.full(1, a)  # noqa: E731
            moved = (alpha, beta, gamma, damping * np.exp(sign * h), stiffness)
            args.append((*(full(a) for a in moved), jnp.ones(1)))
    slow = _reference(args, CAPTURED_BUDGET)
    for k, (name, n, x) in enumerate(cases):
        fields = ("restitution_no_attraction", "max_overlap")
        plus, minus = (np.array([float(getattr(slow, f)[2 * k + j]) for f in fields]) for j in (0, 1))
        central = (plus - minus) / (2 * h)
        value, derivative = fast[k]
        # e_rep absolute, the others relative to their values.
        scale = np.array([1.0, value[1]])
        assert np.all(np.abs(derivative - central) / scale < np.array([1e-6, 1e-4])), (
            name,
            n,
            x,
            derivative,
            central,
        )


@pytest.mark.slow
def test_the_ode_path_stops_separating_where_the_tables_say():
    """At the default options the ODE path's verdict flips where the master tables' separation
    boundary lies (built at a larger step budget): separated at 0.02 below it in log10 Λ,
    captured at 0.02 above, for every model and n from 0.2 to 1.6, and never out of steps. A
    `PowerLaw` with K = 1, m* = 1 and v0 = 1 has Λ = C (docs/equations.md, "Scaling")."""
    rows = []
    for name, table in TABLES.items():
        for n in [None] if name != "NonNewtonianDashpot" else [0.2, 0.3, 0.4, 0.5, 0.7, 0.9, 1.2, 1.6]:
            boundary = float(table.separation_boundary(None if n is None else jnp.asarray(n)))
            alpha, beta, gamma = table.exponents
            rows += [
                (alpha, beta, n if gamma is None else gamma, 10 ** (boundary + d)) for d in (-0.02, 0.02)
            ]
    a, b, g, lam = (jnp.asarray(c) for c in np.array(rows).T)
    one = lambda a, b, g, c: jc.collide(jc.PowerLaw(a, b, g, c, 1.0), jc.Contact(1.0, 1.0, 1.0), 1.0)  # noqa: E731
    outcome = np.asarray(jax.jit(jax.vmap(one))(a, b, g, lam).outcome)
    expected = np.tile([jc.Outcome.SEPARATED, jc.Outcome.CAPTURED], len(rows) // 2)
    assert np.array_equal(outcome, expected), [(r, o) for r, o in zip(rows, outcome, strict=True)]


def test_inverse_recovers_table3_from_one_point(table3):
    """μ from a single (v0, e) generated from Table 3 by a tight ODE solve, to 1e-6, for every
    material; and the KK and Tsuji damping from one point of their own curves."""
    for abbr, (contact, true, e) in table3.items():
        k = 5
        model = jc.NonNewtonianDashpot.from_restitution(e[k], V0[k], true.n, contact)
        assert abs(float(model.mu) / true.mu - 1) < 1e-6, (abbr, float(model.mu), true.mu)
    contact = table3["SS"][0]
    for cls, damping in ((jc.KuwabaraKono, 2e3), (jc.Tsuji, 30.0)):
        e = float(jc.collide(cls(damping), contact, 1.3, **TIGHT).restitution)
        got = jc.damping_for_restitution(cls, e, 1.3, contact)
        assert abs(float(got.damping) / damping - 1) < 1e-6, (cls.__name__, float(got.damping))


def test_a_power_law_uses_the_table_of_its_exponents(table3):
    """Tables are found by exponents, not by class: a PowerLaw with Kuwabara-Kono's exponents (or
    the non-Newtonian dashpot's, with any γ) gets that model's table."""
    contact = table3["SS"][0]
    v0 = jnp.array([0.3, 1.0, 2.5])
    for model in (jc.KuwabaraKono(2e3), jc.NonNewtonianDashpot(1.6e5, 1.3)):
        pl = model.as_power_law(contact)
        a = jc.collide(model, contact, v0, method="master")
        b = jc.collide(pl, contact, v0, method="master")
        np.testing.assert_allclose(b.restitution, a.restitution, rtol=1e-13)
    with pytest.raises(ValueError, match="no table for PowerLaw"):
        jc.collide(jc.PowerLaw(1.5, 0.7, 1.0, 1e3), contact, v0, method="master")


def test_tables_carry_their_provenance():
    meta = jc.table_metadata()
    assert meta["command"].startswith("jaxcontact tables") and "rtol 1e-12" in meta["solver"]
    assert set(meta["tables"]) == set(TABLES)
    for name, table in TABLES.items():
        assert [list(b) for b in table.bounds] == meta["tables"][name]["range_served"], name


@pytest.mark.slow
def test_build_load_and_evaluate_a_tiny_table_bit_for_bit(tmp_path):
    """`build_tables` end to end on a small grid, twice: the two files are identical bytes, and
    the table loads, reaches the separation boundary and agrees with independent tight ODE
    solves at points off its grid."""
    spec = jc.TableSpec((1.5, 0.5, 1.0), 0.1, low=-3.0)
    lines = []
    meta = jc.build_tables(tmp_path / "a.npz", log=lines.append, specs={"KuwabaraKono": spec})
    jc.build_tables(tmp_path / "b.npz", log=lambda _: None, specs={"KuwabaraKono": spec})
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()
    assert lines[-1].startswith("wrote") and meta["tables"]["KuwabaraKono"]["cap"] == 7.0
    table = jc.load_tables(str(tmp_path / "a.npz"))["KuwabaraKono"]
    assert table.exponents == (1.5, 0.5, 1.0)
    lo, hi = (float(b) for b in table.log_lam_bounds())
    assert lo <= -3.0 and abs(hi - (float(TABLES["KuwabaraKono"].separation_boundary()) - 1e-3)) < 1e-6
    x = np.array([-2.93, -2.41, -1.57, -1.06, 0.3, 1.2])
    got = np.asarray(table(jnp.asarray(x)).restitution)
    v0 = np.full(x.shape, 1.0)
    model = _models_at("KuwabaraKono", x, None, CONTACT, v0)
    ref = jax.vmap(lambda m, v: jc.collide(m, CONTACT, v, **TIGHT).restitution)(model, jnp.asarray(v0))
    np.testing.assert_allclose(got, ref, atol=2e-5)


def test_dict_access_to_master_values_still_works_for_one_release():
    table = TABLES["KuwabaraKono"]
    values = table(jnp.asarray(-2.0))
    with pytest.warns(DeprecationWarning, match="values.restitution"):
        assert values["restitution"] is values.restitution


def _paper_cases():
    """(label, model, contact) for every Table 3 sphere on the SS plate, every Table 2 pair (with
    the assumed sphere properties) and the four heavily damped or low-n cases of issue 17."""
    ss = jc.material("SS")
    cases = [
        (f"Table 3 {abbr}", p.model(), jc.Contact.sphere_wall(jc.material(abbr), ss))
        for abbr, p in jc.particle_wall_parameters().items()
        if abbr in jc.materials()
    ]
    assumed = jc.assumed_materials()
    for abbr, p in jc.particle_particle_parameters().items():
        m = assumed[abbr] if abbr in assumed else jc.material(abbr)
        cases.append((f"Table 2 {abbr}", p.model(), jc.Contact.sphere_sphere(m, m)))
    light = jc.Contact(6.1e-6, 0.9e-3, 3.3e9)
    for mu, n in ((310.0, 0.25), (2e3, 0.45), (9e4, 2.8), (4e3, 0.7)):
        cases.append((f"issue 17 ({mu:g}, {n})", jc.NonNewtonianDashpot(mu, n), light))
    return cases


def test_the_paper_is_served_from_1e_3_to_50_m_s():
    """Every pair of the paper's Tables 2 and 3, and the four cases of issue 17, is served by the
    master path at every impact velocity from 1e-3 to 50 m/s (no refusal), and separates there,
    as the ODE path says at a few of them."""
    v0 = jnp.geomspace(1e-3, 50.0, 400)
    labels, models, contacts = zip(*_paper_cases(), strict=True)
    arrays = lambda tree: jax.tree.map(jnp.asarray, tree)  # noqa: E731 (one compilation for all)
    few = v0[::57]
    for label, model, contact in zip(labels, models, contacts, strict=True):
        fast = jc.collide(arrays(model), arrays(contact), v0, method="master")
        assert bool(jnp.all(fast.separated)), label
        slow = jc.collide(arrays(model), arrays(contact), few)
        np.testing.assert_allclose(fast.restitution[::57], slow.restitution, atol=2e-7, err_msg=label)


@pytest.mark.subprocess
def test_the_tables_first_loaded_inside_a_users_jit_leak_no_tracer():
    """A fresh process whose first master-path call is under `jax.jit`: the tables (cached for the
    process) are built while tracing, and must hold arrays, not the trace's tracers."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent(
        """
        import jax
        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp, numpy as np, jaxcontact as jc
        c = jc.Contact.sphere_wall(jc.material("LCS"), jc.material("SS"))
        v = np.array([1.0, 2.0])
        model = lambda lm: jc.NonNewtonianDashpot(jnp.exp(lm), 1.7)
        f = jax.jit(lambda lm: jc.collide(model(lm), c, v, method="master").restitution)
        a, b = f(11.8), f(12.0)
        direct = jc.collide(jc.NonNewtonianDashpot(np.exp(12.0), 1.7), c, v, method="master").restitution
        print(float(abs(b - direct).max()), float(a[0]))
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    gap, first = map(float, done.stdout.split()[-2:])
    assert gap < 1e-12 and 0 < first < 1


def test_the_tables_splines_interpolate_reproduce_cubics_and_agree_with_a_dense_solve():
    """The banded, pivot-free solve of the collocation system against numpy's dense LAPACK solve;
    the not-a-knot spline through a cubic is that cubic; and the power-form cells evaluate to the
    B-spline (graded, non-uniform sites as in the tables)."""
    from jaxcontact._master import splines

    rng = np.random.default_rng(3)
    x = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 60)])) ** 2
    values = rng.normal(size=(x.size, 3, 2))
    coefficients = splines.interpolate(x, values)
    dense = np.linalg.solve(splines.collocation(x), values.reshape(x.size, -1)).reshape(values.shape)
    np.testing.assert_allclose(coefficients, dense, rtol=1e-9, atol=1e-9 * np.max(np.abs(dense)))

    cubic = lambda s: 2.0 - s + 3.0 * s**2 - 4.0 * s**3  # noqa: E731
    knots = splines.not_a_knot(x)
    fine = np.linspace(0.0, 1.0, 301)
    spline = splines.evaluate(knots, splines.interpolate(x, cubic(x)), fine, xp=np)
    np.testing.assert_allclose(spline, cubic(fine), rtol=0, atol=1e-12)

    cells = splines.cell_polynomials(x, coefficients)  # (cells, 3, 2, 4)
    c = np.clip(np.searchsorted(x, fine, side="right") - 1, 0, x.size - 2)
    t = (fine - x[c]) / (x[c + 1] - x[c])
    power = np.einsum("p...d,pd->p...", cells[c], t[:, None] ** np.arange(4))
    one = lambda i, j: splines.evaluate(knots, coefficients[:, i, j], fine, xp=np)  # noqa: E731
    direct = [[one(i, j) for j in range(2)] for i in range(3)]
    np.testing.assert_allclose(power, np.moveaxis(np.array(direct), -1, 0), rtol=0, atol=1e-9)
