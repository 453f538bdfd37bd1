"""Calibration, the costly compilations kept apart (so the test workers share the load): the optax
path's recovery of Table 3, and the loss gradient against central differences of tight solves in
forward and reverse mode."""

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
