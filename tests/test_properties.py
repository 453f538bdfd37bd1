"""Property-based tests (hypothesis) over the whole physical range of issue 6: any sphere on a wall
with any of the models, `tests/helpers.py: physical_rows`. Each example is a batch of 8 rows run in
one compiled call, so the examples share a compilation; the large sweep is
`benchmarks/physical_range_sweep.py`."""

import equinox as eqx
from hypothesis import given, HealthCheck, settings
import hypothesis.strategies as st
import jax
import jax.numpy as jnp
import numpy as np

from helpers import collision_invariants, KINDS, physical_rows
import jaxcontact as jc

BATCH = 8
SETTINGS = settings(
    max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
rows_strategy = st.lists(
    st.tuples(st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6), st.integers(0, len(KINDS) - 1)),
    min_size=BATCH,
    max_size=BATCH,
)


def _rows(drawn):
    unit = np.array([u for u, _ in drawn])
    kind = np.array([k for _, k in drawn])
    return physical_rows(unit, kind)


def _model(r):
    return jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], r["damping"], r["stiffness"])


def _one(r, **options):
    contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
    return jax.tree_util.tree_map(lambda x: x[0], jc.collide(_model(r), contact, r["v0"][None], **options))


_run = jax.jit(jax.vmap(_one))


@jax.jit
def _gradients(rows):
    """∂e/∂(log C, γ) for every row, by forward mode."""

    def e(theta, r):
        r = dict(r, damping=jnp.exp(theta[0]), gamma=theta[1])
        return _one(r).restitution

    def one(r):
        return jax.jacfwd(e)(jnp.stack([jnp.log(r["damping"]), r["gamma"]]), r)

    return jax.vmap(one)(rows)


def _jnp(rows):
    return {k: jnp.asarray(v) for k, v in rows.items()}


def _far_from_the_boundary(out, rows, time_factor=1.0):
    """The rows whose outcome no rounding can change: separated with e > 1e-3 (at the separation
    boundary e → 0) within half the time budget (`max_scaled_time` units of T = D/v0, D =
    (m*·v0²/K)^(1/(1+α)), docs/equations.md, "Scaling"). `time_factor` converts `out`'s times to
    those of `rows`."""
    scale = (rows["mass"] * rows["v0"] ** 2 / rows["stiffness"]) ** (1.0 / (1.0 + rows["alpha"])) / rows["v0"]
    budget = 0.5 * jc.SolverOptions().max_scaled_time * scale
    return (
        (np.asarray(out.outcome) == jc.Outcome.SEPARATED)
        & (np.asarray(out.restitution) > 1e-3)
        & (np.asarray(out.contact_time) * time_factor < budget)
    )


@SETTINGS
@given(rows_strategy)
def test_invariants_hold_and_results_do_not_depend_on_the_batch(drawn):
    """The invariants of `helpers.collision_invariants` on every row, a captured collision's contact
    time NaN (it never ends) and every other field finite, and each row's results its own: the
    same rows in the reverse order give the same values to rounding."""
    rows = _rows(drawn)
    out = _run(_jnp(rows))
    outcome = np.asarray(out.outcome)
    assert np.all(np.isin(outcome, [jc.Outcome.SEPARATED, jc.Outcome.CAPTURED])), (outcome, rows)
    captured = outcome == jc.Outcome.CAPTURED
    contact_time = np.asarray(out.contact_time)
    assert np.all(np.isnan(contact_time[captured])) and np.all(np.isfinite(contact_time[~captured]))
    # The invariants, with a captured row's (NaN) contact time read as its repulsive time.
    finite = eqx.tree_at(
        lambda o: o.contact_time, out, jnp.where(captured, out.repulsive_time, out.contact_time)
    )
    counts = collision_invariants(finite, rows["mass"], rows["v0"], rows["stiffness"], rows["alpha"])
    assert all(v == 0 for v in counts.values()), (counts, rows)
    assert np.all(np.asarray(out.restitution_no_attraction) <= 1.0)
    # The same rows in the reverse order: each row's results are its own, to rounding (and so is
    # the outcome, wherever rounding cannot tip it).
    back = jax.tree.map(lambda x: x[::-1], _run(_jnp({k: v[::-1] for k, v in rows.items()})))
    far = _far_from_the_boundary(out, rows) | _far_from_the_boundary(back, rows)
    np.testing.assert_array_equal(np.asarray(back.outcome)[far], outcome[far])
    same = np.asarray(back.outcome) == outcome
    for name in ("restitution", "restitution_no_attraction", "repulsive_time", "max_overlap", "max_force"):
        a, b = np.asarray(getattr(out, name))[same], np.asarray(getattr(back, name))[same]
        np.testing.assert_allclose(b, a, rtol=1e-12, err_msg=name)
    np.testing.assert_allclose(np.asarray(back.contact_time)[same], contact_time[same], rtol=1e-12)


@SETTINGS
@given(rows_strategy, st.floats(-2.0, 2.0), st.floats(-3.0, 3.0))
def test_scaling_law(drawn, log_q, log_s):
    """v0 → q·v0, K → s·q²·K, m* → s·m*, C → s·q^(2-γ)·C keep D and Λ (docs/equations.md, "Scaling"):
    the same dimensionless problem, solved by two different sets of numbers. Every physical field
    agrees at the solver's accuracy (1e-7, the physical-range sweep's worst |Δe| against scipy is
    4.8e-8): restitution (with and without attraction) and peak overlap unchanged, times divided by
    q, impulses multiplied by s·q, the peak force by s·q². The outcome is the same wherever the
    collision is far from the separation boundary (separated with e > 1e-3 and within half the time
    budget); near it, where e → 0, rounding may tip the verdict either way."""
    rows = _rows(drawn)
    q, s = 10.0**log_q, 10.0**log_s
    scaled = dict(rows, v0=q * rows["v0"], stiffness=s * q**2 * rows["stiffness"], mass=s * rows["mass"])
    scaled["damping"] = s * q ** (2.0 - rows["gamma"]) * rows["damping"]
    a, b = _run(_jnp(rows)), _run(_jnp(scaled))
    oa, ob = np.asarray(a.outcome), np.asarray(b.outcome)
    far = _far_from_the_boundary(a, rows) | _far_from_the_boundary(b, rows, time_factor=q)
    np.testing.assert_array_equal(ob[far], oa[far])
    # The values of the rows both solves answered alike (the outcomes themselves are the invariant
    # test's business).
    same = (oa == ob) & np.isin(oa, [jc.Outcome.SEPARATED, jc.Outcome.CAPTURED])
    for name, factor in (
        ("restitution", 1.0),
        ("restitution_no_attraction", 1.0),
        ("max_overlap", 1.0),
        ("repulsive_time", 1.0 / q),
        ("max_force", s * q**2),
    ):
        x, y = np.asarray(getattr(a, name))[same], np.asarray(getattr(b, name))[same]
        atol = 1e-7 if name.startswith("restitution") else 0.0
        np.testing.assert_allclose(y, factor * x, rtol=1e-7, atol=atol, err_msg=name)
    momentum = (rows["mass"] * rows["v0"])[same]
    for name in ("impulse_repulsive", "impulse_attractive"):
        x, y = np.asarray(getattr(a, name))[same], np.asarray(getattr(b, name))[same]
        np.testing.assert_allclose(y / (s * q) / momentum, x / momentum, rtol=1e-7, atol=1e-7, err_msg=name)
    sep = same & (oa == jc.Outcome.SEPARATED)
    np.testing.assert_allclose(
        q * np.asarray(b.contact_time)[sep], np.asarray(a.contact_time)[sep], rtol=1e-7
    )


@settings(max_examples=4, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(rows_strategy)
def test_gradients_are_finite(drawn):
    jacobian = np.asarray(_gradients(_jnp(_rows(drawn))))
    assert jacobian.shape == (BATCH, 2)
    assert np.all(np.isfinite(jacobian)), jacobian


@settings(max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(rows_strategy)
def test_float32_within_its_documented_accuracy_of_float64(drawn):
    """The same rows in float32 (computed in v0's dtype): restitution within 5e-4 and contact times
    within 5e-4 relative of float64 (README, "Accuracy"), where both separate; a row whose verdict
    differs sits at the float32 resolution floor (e64 below 1e-3)."""
    rows = _rows(drawn)
    a = _run(_jnp(rows))
    b = _run({k: jnp.asarray(v, jnp.float32) for k, v in rows.items()})
    assert b.restitution.dtype == jnp.float32
    both = np.asarray(a.separated) & np.asarray(b.separated)
    e64, e32 = np.asarray(a.restitution), np.asarray(b.restitution, float)
    np.testing.assert_allclose(e32[both], e64[both], atol=5e-4)
    t64, t32 = np.asarray(a.contact_time), np.asarray(b.contact_time, float)
    np.testing.assert_allclose(t32[both], t64[both], rtol=5e-4)
    assert np.all(e64[np.asarray(a.separated) != np.asarray(b.separated)] < 1e-3)
    assert np.all(np.isfinite(e32)) and np.all((e32 >= 0) & (e32 <= 1))
