"""Shapes, transformations (jit, vmap over models/contacts/velocities), no recompiles,
float32, and the bundled data."""

import subprocess
import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxcontact as jc

V = jnp.array([0.5, 1.0, 1.5, 2.5])


@pytest.fixture(scope="module")
def contact(materials):
    return jc.Contact.sphere_wall(materials["SS"], materials["SS"])


def test_shapes(contact):
    model = jc.NonNewtonianDashpot(1.74e5, 1.48)
    out = jc.collide(model, contact, V.reshape(2, 2))
    for leaf in jax.tree.leaves(out):
        assert leaf.shape == (2, 2)
    flat = jc.collide(model, contact, V)
    # Another shape is another compiled program: equal to rounding, not bit for bit.
    np.testing.assert_allclose(out.restitution.reshape(-1), flat.restitution, rtol=1e-12)
    scalar = jc.collide(model, contact, 1.0)
    assert scalar.restitution.shape == ()
    np.testing.assert_allclose(scalar.restitution, flat.restitution[1], rtol=1e-11)
    traj = jc.trajectory(model, contact, V[:2], n=50)
    assert traj.t.shape == traj.force.shape == (2, 50)
    np.testing.assert_allclose(traj.t[:, -1], flat.contact_time[:2], rtol=1e-12)
    np.testing.assert_allclose(traj.overlap[:, 0], 0.0, atol=1e-30)
    np.testing.assert_allclose(traj.velocity[:, -1] / V[:2], -flat.restitution[:2], rtol=1e-6)


def test_vmap_over_models_and_contacts_matches_one_at_a_time(materials, contact):
    mus = jnp.array([1e4, 1e5, 1e6])
    batched = jax.vmap(lambda mu: jc.collide(jc.NonNewtonianDashpot(mu, 1.3), contact, V).restitution)(mus)
    for i, mu in enumerate(mus):
        single = jc.collide(jc.NonNewtonianDashpot(mu, 1.3), contact, V).restitution
        np.testing.assert_allclose(batched[i], single, rtol=1e-12)
    spheres = [materials[a] for a in ("SS", "NY", "GB")]
    contacts = [jc.Contact.sphere_wall(s, materials["SS"]) for s in spheres]
    stacked = jax.tree.map(lambda *xs: jnp.stack([jnp.asarray(x) for x in xs]), *contacts)
    model = jc.NonNewtonianDashpot(1e5, 1.3)
    jitted = jax.jit(jax.vmap(lambda c: jc.collide(model, c, V).contact_time))(stacked)
    for i, c in enumerate(contacts):
        np.testing.assert_allclose(jitted[i], jc.collide(model, c, V).contact_time, rtol=1e-12)


def test_results_do_not_depend_on_the_batch(contact):
    model = jc.NonNewtonianDashpot(1.74e5, 1.48)
    together = jc.collide(model, contact, V)
    alone = [jc.collide(model, contact, V[i : i + 1]).restitution[0] for i in range(len(V))]
    # Equal to far below the solver tolerance (vectorised code may round differently).
    np.testing.assert_allclose(together.restitution, alone, rtol=1e-11)


def _compiles(fn) -> int:
    """How many XLA compilations `fn()` triggers (JAX's public monitoring events)."""
    events = []

    def listen(event, duration, **kwargs):
        if event == "/jax/core/compile/backend_compile_duration":
            events.append(event)

    jax.monitoring.register_event_duration_secs_listener(listen)
    try:
        fn()
    finally:
        jax.monitoring.unregister_event_duration_listener(listen)
    return len(events)


def test_no_recompile_for_new_values(contact):
    """New values of the same shapes, even as Python floats, reuse the compilation: eagerly, and
    inside the user's own jit (traced once, `eqx.debug.assert_max_traces`)."""
    model = jc.NonNewtonianDashpot(1.74e5, 1.48)
    jc.collide(model, contact, V)

    faster = V * 1.1
    others = [
        (jc.NonNewtonianDashpot(mu, n), jc.Contact(2e-3, 3e-3, 5e10)) for mu, n in [(2e5, 1.2), (3e4, 0.5)]
    ]
    assert _compiles(lambda: [jc.collide(m, c, faster) for m, c in others]) == 0

    @eqx.filter_jit
    @eqx.debug.assert_max_traces(max_traces=1)
    def restitution(model, contact, v0):
        return jc.collide(model, contact, v0).restitution

    for mu, n in [(1.74e5, 1.48), (2e5, 1.2), (3e4, 0.5)]:
        model = jc.NonNewtonianDashpot(jnp.asarray(mu), jnp.asarray(n))
        restitution(model, jax.tree.map(jnp.asarray, contact), V)


FLOAT32 = """
import json, jax.numpy as jnp, jaxcontact as jc
m = jc.materials()
c = jc.Contact.sphere_wall(m["SS"], m["SS"])
out = jc.collide(jc.NonNewtonianDashpot(1.74e5, 1.48), c, jnp.linspace(0.05, 3.0, 16))
assert out.restitution.dtype == jnp.float32
fields = ("restitution", "contact_time", "separated")
print(json.dumps({k: [float(x) for x in getattr(out, k)] for k in fields}))
"""


@pytest.mark.subprocess
def test_float32_within_documented_accuracy(contact):
    """A user who leaves JAX in its default float32: the same call, in a fresh process."""
    import json

    run = subprocess.run([sys.executable, "-c", FLOAT32], check=True, capture_output=True, text=True)
    f32 = json.loads(run.stdout)
    f64 = jc.collide(jc.NonNewtonianDashpot(1.74e5, 1.48), contact, jnp.linspace(0.05, 3.0, 16))
    assert all(f32["separated"])
    # Documented in README: float32 restitution within 5e-4 and times within 5e-4 relative.
    np.testing.assert_allclose(f32["restitution"], f64.restitution, atol=5e-4)
    np.testing.assert_allclose(f32["contact_time"], f64.contact_time, rtol=5e-4)


def test_float32_nearly_elastic_collisions_separate():
    """Nearly elastic collisions in float32 (Λ from 1e-14 to 1e-6, where the turn to attraction
    falls within the root finder's tolerance of separation) separate, with e within float32's
    documented 5e-4 of 1 (the energy lost is O(Λ)) and the contact time within 5e-4 relative of
    the elastic closed form, 2∫₀¹(1 - x^(5/2))^(-1/2)dx·ξ_max with ξ_max = (5/4)^(2/5) (m* = K =
    v0 = 1), for the exponents of Kuwabara-Kono, Lee-Herrmann and the non-Newtonian dashpot at
    n = 0.3, 1 and 3. (Once they came back captured, e = 0: the turn was located past separation,
    and the attractive phase waited the whole budget for a crossing that had already happened.)"""
    from helpers import hertz_contact_time_factor

    lam = np.geomspace(1e-14, 1e-6, 9)
    exponents = [(1.5, 0.5, 1.0), (1.5, 0.0, 1.0), (1.5, 1.0, 0.3), (1.5, 1.0, 1.0), (1.5, 1.0, 3.0)]
    rows = np.array([(a, b, g, x) for a, b, g in exponents for x in lam], np.float32)
    unit = jc.Contact(1.0, 1.0, 1.0)
    one = lambda a, b, g, x: jc.collide(jc.PowerLaw(a, b, g, x, 1.0), unit, jnp.ones((), jnp.float32))  # noqa: E731
    out = jax.jit(jax.vmap(one))(*jnp.asarray(rows.T))
    assert out.restitution.dtype == jnp.float32
    assert np.all(np.asarray(out.outcome) == jc.Outcome.SEPARATED), np.asarray(out.outcome)
    np.testing.assert_allclose(np.asarray(out.restitution, float), 1.0, atol=5e-4, rtol=0)
    elastic = hertz_contact_time_factor() * 1.25**0.4
    np.testing.assert_allclose(np.asarray(out.contact_time, float), elastic, rtol=5e-4)


def test_default_tolerance_accuracy(contact):
    """The defaults (rtol 1e-8, atol 1e-10) against the closed forms, at the accuracy the docs state
    (docs/solve.md, "Accuracy": restitution within about 1e-8 of a tight solve). Measured: the
    linear spring-dashpot's e off by 9.3e-9, Hertz's by 1.4e-9 (x86_64); the bounds are 3 times
    those."""
    e = 0.7
    lsd = jc.collide(jc.LinearSpringDashpot.from_restitution(e, 2e6, contact), contact, V)
    np.testing.assert_allclose(lsd.restitution, e, rtol=0, atol=3e-8)
    hertz = jc.collide(jc.Hertz(), contact, V)
    np.testing.assert_allclose(hertz.restitution, 1.0, rtol=0, atol=5e-9)


def test_bundled_tables(materials):
    assert list(materials) == ["SS", "LCS", "BR", "CS", "Ti", "Al", "GB", "NY", "AC", "DE", "CE"]
    assert materials["BR"].youngs_modulus == 1.01e11 and materials["Al"].radius == pytest.approx(1.59e-3)
    wall = jc.particle_wall_parameters()
    assert set(wall) == set(materials) | {"PP"}
    assert (wall["LCS"].mu, wall["LCS"].n) == (1.35e5, 1.72)
    assert (wall["PP"].mu, wall["PP"].n) == (5.39e3, 0.21)
    pair = jc.particle_particle_parameters()
    assert (pair["BR"].mu, pair["BR"].n, pair["LE"].v_min) == (2.75e6, 0.96, None)


def test_friendly_lookups(materials):
    assert materials["ss"] is materials["SS"] and "lcs" in materials
    assert jc.particle_wall_parameters()["pp"].abbr == "PP"
    assert jc.particle_particle_parameters()["le"].abbr == "LE"
    with pytest.raises(KeyError, match="unknown material 'steel'; known: SS, LCS, BR"):
        materials["steel"]
    with pytest.raises(KeyError, match="known: .*PP"):
        jc.particle_wall_parameters()["XX"]


@pytest.mark.subprocess
def test_import_changes_no_global_setting():
    code = (
        "import sys, jax, matplotlib; before = jax.config.jax_enable_x64; "
        "backend = dict.__getitem__(matplotlib.rcParams, 'backend'); "
        "import jaxcontact, jaxcontact._apps.figures; "
        "assert jax.config.jax_enable_x64 == before; "
        "assert dict.__getitem__(matplotlib.rcParams, 'backend') == backend; "
        "assert 'matplotlib.pyplot' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_solve_out_of_steps_is_nan_with_its_reason(contact):
    """A step budget too small for the collision (8 steps a phase): `Outcome.EXHAUSTED`, every
    float field NaN, and NaN derivatives in both modes, never a number. The same collision with
    the default budget separates."""
    v0 = jnp.array([0.5, 2.0])

    def fields(log_mu, **options):
        out = jc.collide(jc.NonNewtonianDashpot(jnp.exp(log_mu), 0.21), contact, v0, **options)
        return out, jnp.stack([getattr(out, f) for f in ("restitution", "contact_time", "max_overlap")])

    log_mu = jnp.log(5.39e3)
    assert np.all(np.asarray(fields(log_mu)[0].outcome) == jc.Outcome.SEPARATED)
    out, values = fields(log_mu, max_steps=8)
    assert np.all(np.asarray(out.outcome) == jc.Outcome.EXHAUSTED) and not np.any(np.asarray(out.separated))
    floats = [
        getattr(out, f) for f in out.__dataclass_fields__ if f not in ("outcome", "separated", "num_steps")
    ]
    assert all(np.all(np.isnan(np.asarray(x))) for x in floats), out
    forward = jax.jacfwd(lambda m: fields(m, max_steps=8)[1])(log_mu)
    reverse = jax.jacrev(lambda m: fields(m, max_steps=8)[1])(log_mu)
    assert np.all(np.isnan(np.asarray(forward))) and np.all(np.isnan(np.asarray(reverse)))
