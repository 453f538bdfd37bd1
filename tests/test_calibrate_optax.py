"""Calibration, the costly compilations kept apart (so the test workers share the load): the optax
path's recovery of Table 3, and the loss gradient against central differences of tight solves in
forward and reverse mode."""

import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import check_recovery, TIGHT, V0
import jaxcontact as jc


def test_recovers_table3_from_noise_free_generated_data_optax(table3):
    check_recovery(table3, "optax")


def _tight_loss(contact, v0, e, theta):
    model = jc.NonNewtonianDashpot(np.exp(theta[0]), theta[1])
    e_model = np.asarray(jc.collide(model, contact, v0, **TIGHT).restitution)
    return float(np.sum((v0 * (e - e_model)) ** 2))


@pytest.mark.parametrize("gradients", ["forward", "reverse"])
def test_loss_gradient_matches_central_differences(table3, gradients):
    """The gradient of the paper's loss through the solve and its event times (the custom JVP, in
    forward or reverse mode), at tight tolerances, against central differences of rtol-1e-12 solves.
    (At the default rtol 1e-8 the two differ by about 3e-5 relative: discretise-then-differentiate.)"""
    contact, _, e = table3["SS"]
    theta = jnp.array([np.log(1.1e5), 1.3])
    v0 = jnp.asarray(V0)

    def loss(t):
        model = jc.NonNewtonianDashpot(jnp.exp(t[0]), t[1])
        e_model = jc.collide(model, contact, v0, **TIGHT).restitution
        return jnp.sum((v0 * (e - e_model)) ** 2)

    derivative = jax.jacfwd if gradients == "forward" else jax.grad
    grad = np.asarray(jax.jit(derivative(loss))(theta))
    h = 1e-5
    fd = np.array(
        [
            (_tight_loss(contact, V0, e, theta + h * d) - _tight_loss(contact, V0, e, theta - h * d))
            / (2 * h)
            for d in np.eye(2)
        ]
    )
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())


def test_a_users_optax_optimiser(materials):
    """`optimizer=` a user's optax transformation (Adam, which calls no loss itself): every
    evaluated point is taken, the loss falls to the optimum's, and the fit stops, converged,
    at the optimum Levenberg-Marquardt finds, to 1% of the standard errors."""
    import optax

    root = pathlib.Path(__file__).resolve().parent.parent
    data = jc.load_restitution(root / "data" / "example_LCS_on_SS_generated_from_table3.csv")
    contact = jc.Contact.sphere_wall(materials["LCS"], materials["SS"])
    start = jc.NonNewtonianDashpot(1.2e5, 1.6)
    lm = jc.calibrate(start, contact, data.v0, data.restitution, method="lm")
    cal = jc.calibrate(
        start, contact, data.v0, data.restitution, method="optax", optimizer=optax.adam(0.02), steps=300
    )
    assert bool(cal.converged) and bool(lm.converged), (cal.reason, lm.reason)
    history = np.asarray(cal.loss_history)[: int(cal.num_steps)]
    assert np.all(np.isfinite(history)) and history[-1] < history[0]
    assert float(cal.loss) == pytest.approx(float(lm.loss), rel=1e-5)
    errors = np.asarray(lm.standard_errors)
    assert np.all(np.abs(np.asarray(cal.params) - np.asarray(lm.params)) <= 1e-2 * errors)
