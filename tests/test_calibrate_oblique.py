"""`calibrate_oblique` on data GENERATED from the model (not measured) at Kharaz et al.'s angles
and weights: it recovers the parameters, its standard errors are those of a Jacobian by central
differences of `collide_oblique`, and bad input gets one line. (The fit to the measurements
themselves is in benchmarks/chung_ooi.py and docs/contact-benchmarks.md.)"""

import math

import jax.numpy as jnp
import numpy as np
import pytest

from helpers import generated_like
import jaxcontact as jc
import jaxcontact.lammps as jl

ALUMINA = jc.Material(
    name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0, radius=2.5e-3
)
CONTACT = jc.Contact.sphere_wall(ALUMINA, ALUMINA)
STIFFNESS = float(jc.mindlin_stiffness(ALUMINA, ALUMINA))
TIGHT = dict(rtol=1e-10, atol=1e-12)
TRUTH = dict(mu=0.092, stiffness=STIFFNESS, damping=1.5e4)  # KK's C in N s m^-3/2 (e ≈ 0.98 at 3.9 m/s)


def _values(mu, stiffness, damping, data):
    """The model's value of each point of `data` (by `collide_oblique`)."""
    friction = jc.Friction(mu=mu, stiffness=stiffness)
    angle = np.asarray(data.angle)
    v = float(data.speed)
    out = jc.collide_oblique(
        jc.KuwabaraKono(damping), friction, CONTACT, v * np.cos(angle), v * np.sin(angle), **TIGHT
    )
    table = np.stack([out.tangential_restitution, out.rebound_angle, -np.asarray(out.spin)])
    return table[np.asarray(data.quantity), np.arange(angle.size)]


def _generated(noise: float, seed: int = 0):
    """Kharaz et al.'s angles and weights with values GENERATED from TRUTH, plus Gaussian noise of
    `noise` σ."""
    data = jc.kharaz_measurements()
    clean = _values(TRUTH["mu"], TRUTH["stiffness"], TRUTH["damping"], data)
    return generated_like(data, clean, noise, seed, "generated")


FIT = ("mu", "stiffness", "damping")  # one compile for the tests


def test_recovers_the_parameters_from_noiseless_generated_data():
    data = _generated(0.0)
    start = jc.Friction(mu=0.2, stiffness=0.6 * STIFFNESS)
    cal = jc.calibrate_oblique(jc.KuwabaraKono(3e3), start, CONTACT, data, fit=FIT, **TIGHT)
    assert bool(cal.converged) and bool(cal.separated)
    np.testing.assert_allclose(float(cal.friction.mu), TRUTH["mu"], rtol=1e-6)
    np.testing.assert_allclose(float(cal.friction.stiffness), TRUTH["stiffness"], rtol=1e-5)
    np.testing.assert_allclose(float(cal.model.damping), TRUTH["damping"], rtol=1e-4)
    assert float(cal.rms) < 1e-5
    # The fitted friction and model export to LAMMPS in one call.
    words = jl.wall_commands(cal.model, ALUMINA, ALUMINA, friction=cal.friction)
    assert f"tangential mindlin {float(cal.friction.stiffness)!r} 0.0 {float(cal.friction.mu)!r}" in words


def test_recovers_mu_beside_a_fixed_rolling_resistance():
    """With SDS rolling resistance held fixed (μr = 0.02, kr = 1e5 N/m, γr = 0.01 N s/m), μ from
    noiseless data GENERATED with it; the fitted friction keeps it, and exports it."""
    rolling = dict(rolling_mu=0.02, rolling_stiffness=1e5, rolling_damping=0.01)
    data = jc.kharaz_measurements()
    angle, v = np.asarray(data.angle), float(data.speed)
    truth = jc.Friction(mu=TRUTH["mu"], stiffness=STIFFNESS, **rolling)
    model = jc.KuwabaraKono(TRUTH["damping"])
    out = jc.collide_oblique(model, truth, CONTACT, v * np.cos(angle), v * np.sin(angle), **TIGHT)
    assert np.all(np.abs(np.asarray(out.impulse_rolling)) > 0)
    table = np.stack([out.tangential_restitution, out.rebound_angle, -np.asarray(out.spin)])
    clean = table[np.asarray(data.quantity), np.arange(angle.size)]
    generated = generated_like(data, clean, 0.0, 0, "generated")
    start = jc.Friction(mu=0.2, stiffness=STIFFNESS, **rolling)
    cal = jc.calibrate_oblique(model, start, CONTACT, generated, fit=("mu",), **TIGHT)
    assert bool(cal.converged)
    np.testing.assert_allclose(float(cal.friction.mu), TRUTH["mu"], rtol=1e-6)
    assert float(cal.friction.rolling_mu) == 0.02
    words = jl.wall_commands(cal.model, ALUMINA, ALUMINA, friction=cal.friction)
    assert "rolling sds 100000.0 0.01 0.02" in words


def test_three_parameters_and_their_standard_errors():
    """μ, the stiffness and Kuwabara-Kono's C from noisy generated data: the truth within 4
    standard errors, and the covariance equal (to 1e-3) to s²·(JᵀJ)⁻¹ with J by central
    differences of `collide_oblique` at the fitted point."""
    data = _generated(1.0, seed=3)
    start = jc.Friction(mu=0.15, stiffness=0.7 * STIFFNESS)
    cal = jc.calibrate_oblique(jc.KuwabaraKono(1e4), start, CONTACT, data, fit=FIT, **TIGHT)
    assert bool(cal.converged)
    assert cal.names == ("log_mu", "log_stiffness", "normal_log_damping")
    theta = np.asarray(cal.params)
    truth = np.log([TRUTH["mu"], TRUTH["stiffness"], TRUTH["damping"]])
    errors = np.asarray(cal.standard_errors)
    assert np.all(np.abs(theta - truth) < 4 * errors), (theta, truth, errors)
    sigma = np.asarray(data.sigma)

    def residuals(th):
        return (_values(*np.exp(th), data) - np.asarray(data.value)) / sigma

    h = 1e-5
    jacobian = np.stack(
        [(residuals(theta + h * e) - residuals(theta - h * e)) / (2 * h) for e in np.eye(3)], axis=1
    )
    r = residuals(theta)
    np.testing.assert_allclose(np.asarray(cal.residuals), r, rtol=1e-6, atol=1e-6)
    variance = np.sum(r**2) / (r.size - 3)
    np.testing.assert_allclose(
        np.asarray(cal.covariance), variance * np.linalg.inv(jacobian.T @ jacobian), rtol=1e-3
    )


def test_a_fit_that_fails_says_why():
    """A fit out of its budget is not converged and says so; one whose solves run out of
    `max_steps`, or whose impacts are all captured, has NaN values (never numbers), the start as
    its parameters, and says why."""
    data = _generated(0.0)
    start = jc.Friction(mu=0.2, stiffness=0.6 * STIFFNESS)
    model = jc.KuwabaraKono(3e3)
    short = jc.calibrate_oblique(model, start, CONTACT, data, fit=FIT, steps=1, **TIGHT)
    assert not bool(short.converged) and int(short.status) == 1 and "budget" in short.reason
    assert int(short.num_steps) == 1 and np.all(np.isfinite(np.asarray(short.fitted)))
    starved = jc.calibrate_oblique(model, start, CONTACT, data, fit=FIT, steps=3, max_steps=4, **TIGHT)
    assert not bool(starved.converged) and int(starved.status) == 6 and "max_steps" in starved.reason
    assert np.all(np.isnan(np.asarray(starved.fitted))) and np.all(np.isnan(np.asarray(starved.residuals)))
    np.testing.assert_array_equal(np.asarray(starved.params), np.log([0.2, 0.6 * STIFFNESS, 3e3]))
    # Kuwabara-Kono's C = 1e7 N s m^-3/2 captures every impact at 3.9 m/s (e = 0: no rebound, NaN
    # values): the fit says so (not "raise max_steps", which would not help), with the start.
    assert np.all(
        np.asarray(jc.collide(jc.KuwabaraKono(1e7), CONTACT, 3.9 * np.cos(data.angle)).outcome) == 1
    )
    captured = jc.calibrate_oblique(jc.KuwabaraKono(1e7), start, CONTACT, data, fit=FIT, steps=3, **TIGHT)
    assert int(captured.status) == 3 and "did not separate" in captured.reason
    assert not bool(captured.separated) and np.all(np.isnan(np.asarray(captured.fitted)))
    np.testing.assert_array_equal(np.asarray(captured.params), np.log([0.2, 0.6 * STIFFNESS, 1e7]))


def test_the_bundled_measurements():
    """Kharaz et al.'s 24 points (digitised by others): three quantities, angles in rad."""
    data = jc.kharaz_measurements()
    assert np.asarray(data.angle).size == 24
    counts = [int(np.sum(np.asarray(data.quantity) == i)) for i in range(3)]
    assert counts == [8, 9, 7]
    angles, spin = data.of("rebound_spin")
    assert np.all((angles > 0) & (angles < math.pi / 2)) and np.all(spin > 100)
    assert "digitised" in data.source and float(data.speed) == 3.9


def test_bad_input():
    data = jc.kharaz_measurements()
    friction = jc.Friction(mu=0.1, stiffness=STIFFNESS)
    model = jc.KuwabaraKono(1e4)
    with pytest.raises(ValueError, match="`fit`"):
        jc.calibrate_oblique(model, friction, CONTACT, data, fit=("spin",))
    with pytest.raises(ValueError, match="stiffness"):
        jc.calibrate_oblique(model, jc.Friction(mu=0.1), CONTACT, data)
    with pytest.raises(TypeError, match="ObliqueMeasurements"):
        jc.calibrate_oblique(model, friction, CONTACT, {"angle": [0.1]})
    with pytest.raises(ValueError, match="one length"):
        jc.ObliqueMeasurements(
            speed=3.9, angle=jnp.ones(3), quantity=jnp.zeros(2, int), value=jnp.ones(3), sigma=jnp.ones(3)
        )
