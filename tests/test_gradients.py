"""Derivatives through the solve and the event times, against central differences of tight solves."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import TIGHT
import jaxcontact as jc

V = jnp.array([0.5, 1.6, 2.6])
FIELDS = ["restitution", "contact_time", "repulsive_time", "impulse_repulsive", "impulse_attractive"]


@pytest.fixture(scope="module")
def contact(materials):
    return jc.Contact.sphere_wall(materials["BR"], materials["SS"])


def _outputs(log_mu, n, mass, radius, modulus, v0, **opts):
    contact = jc.Contact(mass, radius, modulus)
    out = jc.collide(jc.NonNewtonianDashpot(jnp.exp(log_mu), n), contact, v0, **opts)
    return jnp.stack([getattr(out, f) for f in FIELDS])


def _scale(fd):
    """Per-field scale of a derivative: its largest magnitude; the attractive impulse, a small
    difference of two velocities, is measured on the repulsive impulse's scale."""
    scale = np.max(np.abs(np.asarray(fd)), axis=1, keepdims=True)
    scale[FIELDS.index("impulse_attractive")] = scale[FIELDS.index("impulse_repulsive")]
    return scale


def _central(fn, x, i, rel=1e-5):
    x = [jnp.asarray(a, dtype=jnp.float64) for a in x]
    h = rel * jnp.maximum(jnp.abs(x[i]), 1.0) if i < 2 else rel * jnp.abs(x[i])
    plus = list(x)
    minus = list(x)
    plus[i] = x[i] + h
    minus[i] = x[i] - h
    return (fn(*plus) - fn(*minus)) / (2 * h)


def _args(contact):
    return [jnp.log(1.62e5), jnp.asarray(1.30), contact.mass, contact.radius, contact.modulus]


def test_forward_mode_matches_central_differences(contact):
    args = _args(contact)
    fwd = TIGHT
    jac = jax.jacfwd(lambda *a: _outputs(*a, V, **fwd), argnums=(0, 1, 2, 3, 4))(*args)
    for i in range(5):
        fd = _central(lambda *a: _outputs(*a, V, **TIGHT), args, i)
        err = np.abs(np.asarray(jac[i]) - np.asarray(fd)) / _scale(fd)
        assert np.max(err) < 1e-5, (i, err)


def test_velocity_derivative(contact):
    args = _args(contact)
    fwd = TIGHT
    d = jax.jacfwd(lambda v: _outputs(*args, v, **fwd))(V)
    d = jnp.einsum("fii->fi", d)  # each output depends on its own v0 only
    h = 1e-6 * V
    fd = (_outputs(*args, V + h, **TIGHT) - _outputs(*args, V - h, **TIGHT)) / (2 * h)
    err = np.abs(np.asarray(d) - np.asarray(fd)) / _scale(fd)
    assert np.max(err) < 1e-5, err


def test_reverse_mode_matches_forward_mode(contact):
    args = _args(contact)
    weights = jnp.arange(1.0, 1.0 + len(FIELDS) * len(V)).reshape(len(FIELDS), len(V))
    weights = weights / _scale(_outputs(*args, V, **TIGHT))

    def loss(*a, **opts):
        return jnp.sum(weights * _outputs(*a, V, **opts))

    opts = dict(TIGHT, max_steps=1024)
    rev = jax.grad(lambda *a: loss(*a, **opts), argnums=(0, 1))(*args)
    for i in range(2):
        fd = _central(lambda *a: loss(*a, **TIGHT), args, i)
        np.testing.assert_allclose(rev[i], fd, rtol=2e-5)


@pytest.mark.parametrize(
    "model, field, rtol",
    [
        (jc.KuwabaraKono(4.0e3), "damping", 1e-4),
        (jc.Tsuji(60.0), "damping", 2e-3),
        (jc.LeeHerrmann(3.0), "damping", 1e-4),
    ],
)
def test_other_models_damping_gradient(contact, model, field, rtol):
    # Tsuji's δ^(1/4) is singular at first touch: the derivative of the discrete solve there is
    # accurate to about 1e-3 (its values agree with scipy to 1e-8, tests/test_reference.py).
    def restitution(c):
        m = jax.tree.map(lambda _: c, model)
        return jnp.sum(jc.collide(m, contact, V, **TIGHT).restitution)

    c0 = jnp.asarray(getattr(model, field), dtype=jnp.float64)
    g = jax.grad(restitution)(c0)
    h = 1e-5 * c0
    fd = (restitution(c0 + h) - restitution(c0 - h)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=rtol)
