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
    """Random (log10 Λ, n) inside the table, off its grid."""
    table = TABLES[name]
    rng = np.random.default_rng(seed)
    (lo, hi), *rest = table.bounds
    u = rng.uniform(lo, hi, count)
    if not rest:
        return u, None
    n = rng.uniform(*rest[0], count)
    return u + (table.log_lam_bounds(n)[0] - lo), n


def _models_at(name, x, n, contact, v0):
    """A model of class `name` whose group at (contact, v0) is log10 Λ = x (and n): C = Λ over
    the Λ of the model with C = 1 (`jc.scale`)."""
    cls = getattr(jc, name)
    k = jnp.full(x.shape, 3e5) if cls is jc.LinearSpringDashpot else None  # a linear spring's own K, N/m
    gamma = None if n is None else jnp.asarray(n)
    unit = cls.from_damping(jnp.ones(x.shape), gamma=gamma, stiffness=k)
    lam = jax.vmap(lambda m, v: jc.scale(m, contact, v).lam)(unit, jnp.asarray(v0))
    return cls.from_damping(10.0 ** jnp.asarray(x) / lam, gamma=gamma, stiffness=k)


CONTACT = jc.Contact(2.6e-4, 2e-3, 1.1e11)


@jax.jit
def _ode(alpha, beta, gamma, damping, stiffness, v0):
    """The same collisions as `PowerLaw` models with traced exponents: one compilation for all."""

    def one(a, b, g, c, k, v):
        return jc.collide(jc.PowerLaw(a, b, g, c, k), CONTACT, v, **TIGHT)

    return jax.vmap(one)(alpha, beta, gamma, damping, stiffness, v0)


def _as_power_law(model, x):
    pl = model.as_power_law(CONTACT)
    full = lambda a: jnp.broadcast_to(jnp.asarray(a, float), x.shape)  # noqa: E731
    return full(pl.alpha), full(pl.beta), full(pl.gamma), full(pl.damping), full(pl.stiffness_)


@pytest.fixture(scope="module")
def fresh():
    """For every table: 64 fresh points, the master path's and the ODE's collisions there."""
    cases, args = {}, []
    for name in TABLES:
        x, n = _fresh_points(name, 64, seed=len(name))
        v0 = np.exp(np.random.default_rng(1).uniform(np.log(1e-3), np.log(50.0), x.size))
        model = _models_at(name, x, n, CONTACT, v0)
        cases[name] = (model, v0)
        args.append((*_as_power_law(model, x), jnp.asarray(v0)))
    slow = _ode(*(jnp.concatenate(a) for a in zip(*args, strict=True)))
    out = {}
    for k, (name, (model, v0)) in enumerate(cases.items()):
        fast = jax.vmap(lambda m, v: jc.collide(m, CONTACT, v, method="master"))(model, jnp.asarray(v0))
        out[name] = (fast, jax.tree.map(lambda a, k=k: a[64 * k : 64 * (k + 1)], slow))
    return out


@pytest.mark.parametrize("name", list(TABLES))
def test_master_matches_the_ode_at_fresh_points(fresh, name):
    """Restitution within 1e-6 of a tight ODE solve (the other fields within 5e-4 relative) at
    64 random points of the table's range that are not table points."""
    fast, slow = fresh[name]
    assert np.all(np.asarray(slow.separated)) and np.all(np.asarray(fast.separated))
    np.testing.assert_allclose(fast.restitution, slow.restitution, atol=1e-6, rtol=0)
    for field in FIELDS[1:]:
        np.testing.assert_allclose(getattr(fast, field), getattr(slow, field), rtol=5e-4, err_msg=field)


def test_restitution_falls_strictly_with_lambda_on_every_column():
    """e = f(Λ, n) is strictly decreasing in Λ at every tabulated n (the inverse is well posed)."""
    for name, table in TABLES.items():
        e = np.asarray(table.values.restitution)
        step = np.diff(e, axis=0)
        # Strictly where the change is above round-off (near Λ → 0, e = 1 - O(Λ) to 1e-15).
        assert np.all(step < 1e-13), name
        assert np.all(step[1.0 - e[1:] > 1e-9] < 0), name


def test_gradients_match_the_ode_path(table3):
    """∂e/∂(ln μ, n) of the master path against the ODE path's forward-mode derivatives (the
    spline's derivative is accurate to about 2e-5, its h³ term)."""
    contact, true, _ = table3["SS"]
    v0 = jnp.asarray(V0[::3])

    def e(theta, method, **kw):
        model = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return jc.collide(model, contact, v0, method=method, **kw).restitution

    theta = jnp.array([np.log(true.mu), true.n])
    fast = jax.jacfwd(lambda t: e(t, "master"))(theta)
    slow = jax.jacfwd(lambda t: e(t, "ode", **TIGHT))(theta)
    np.testing.assert_allclose(fast, slow, rtol=1e-3, atol=5e-5)


def test_outside_the_tables_raises_or_flags():
    model = jc.NonNewtonianDashpot(1.6e5, 1.3)
    with pytest.raises(ValueError, match="outside the NonNewtonianDashpot table"):
        jc.collide(model, CONTACT, jnp.array([1.0, 1e-9]), method="master")
    with pytest.raises(ValueError, match="n in"):
        jc.collide(jc.NonNewtonianDashpot(1.6e5, 4.0), CONTACT, 1.0, method="master")
    with pytest.raises(ValueError, match="Λ = -inf, outside the LeeHerrmann table"):  # Hertz: LH, C = 0
        jc.collide(jc.Hertz(), CONTACT, 1.0, method="master")
    traced = jax.jit(lambda v: jc.collide(model, CONTACT, v, method="master"))(jnp.array([1.0, 1e-9]))
    assert bool(traced.separated[0]) and not bool(traced.separated[1])
    assert np.isfinite(float(traced.restitution[0])) and np.isnan(float(traced.restitution[1]))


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
def test_build_load_and_evaluate_a_tiny_table(tmp_path):
    """`build_tables` end to end on a small grid: the file it writes loads, and its spline agrees
    with independent tight ODE solves at points off its grid."""
    spec = jc.TableSpec((1.5, 0.5, 1.0), (-3.0, -1.0, 0.1))
    lines = []
    meta = jc.build_tables(tmp_path / "tiny.npz", log=lines.append, specs={"KuwabaraKono": spec})
    assert meta["tables"]["KuwabaraKono"]["shape"] == [21] and lines[-1].startswith("wrote")
    table = jc.load_tables(str(tmp_path / "tiny.npz"))["KuwabaraKono"]
    assert table.bounds == ((-3.0, -1.0),) and table.exponents == (1.5, 0.5, 1.0)
    x = np.array([-2.93, -2.41, -1.57, -1.06])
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
