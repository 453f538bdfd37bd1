"""Calibration, the costly compilations kept apart (so the test workers share the load): the optax
path's recovery of Table 3, and the loss gradient against central differences of tight solves in
forward and reverse mode."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import check_recovery, TIGHT, V0
import jaxcontact as jc
from jaxcontact import _calibrate
from jaxcontact._collide import SolverOptions


def test_recovers_table3_from_noise_free_generated_data_optax(table3):
    check_recovery(table3, "optax")


def _tight_loss(contact, v0, e, theta):
    model = jc.NonNewtonianDashpot(np.exp(theta[0]), theta[1])
    e_model = np.asarray(jc.collide(model, contact, v0, **TIGHT).restitution)
    return float(np.sum((v0 * (e - e_model)) ** 2))


@pytest.mark.parametrize("gradients", ["forward", "reverse"])
def test_loss_gradient_matches_central_differences(table3, gradients):
    """The gradient the optimisers see (through the solve and its event times, by the custom JVP
    and per-point Jacobians), at tight tolerances, against central differences of rtol-1e-12 solves.
    (At the default rtol 1e-8 the two differ by about 3e-5 relative: discretise-then-differentiate.)"""
    contact, _, e = table3["SS"]
    theta = jnp.array([np.log(1.1e5), 1.3])
    start = jc.NonNewtonianDashpot(np.exp(theta[0]), theta[1])
    _, family = _calibrate._encode(start, contact, jnp.float64)
    data = _calibrate._Data(jnp.asarray(V0), jnp.asarray(e), jnp.ones(12), jnp.ones(12, bool))
    config = _calibrate._Config(
        method="optax",
        gradients=gradients,
        optimizer=None,
        buffer=1,
        weighted=False,
        progress=None,
        options=SolverOptions(**TIGHT),
        steps=jnp.asarray(1),
        tol=jnp.asarray(1e-8),
    )
    fn = _calibrate._residual_fn(family, jax.tree.map(jnp.asarray, contact), data, config)
    grad = np.asarray(jax.jit(jax.grad(lambda t: jnp.sum(fn(t)[0] ** 2)))(theta))
    h = 1e-5
    fd = np.array(
        [
            (_tight_loss(contact, V0, e, theta + h * d) - _tight_loss(contact, V0, e, theta - h * d))
            / (2 * h)
            for d in np.eye(2)
        ]
    )
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-7 * np.abs(fd).max())
