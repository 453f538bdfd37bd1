"""The event root finder `SafeNewton`, against closed-form roots."""

import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest

from jaxcontact import SafeNewton


@pytest.mark.parametrize(
    "fn, lower, upper, start, root",
    [
        (lambda t, _: t**2 - 2.0, 0.0, 3.0, 3.0, np.sqrt(2.0)),
        # Decreasing, as diffrax's event conditions are at a crossing with direction=False.
        (lambda t, _: jnp.cos(t) - t, 0.0, 1.0, 1.0, 0.7390851332151607),
        # Newton from 10 would land far outside the bracket: bisection steps bring it back.
        (lambda t, _: jnp.arctan(t - 1.0), -10.0, 10.0, 10.0, 1.0),
        # A PyTree of conditions, the ones that did not fire held at 0 (as diffrax passes them).
        (lambda t, _: (jnp.zeros(()), 0.5 - t), 0.0, 2.0, 2.0, 0.5),
    ],
)
def test_roots(fn, lower, upper, start, root):
    sol = optx.root_find(
        fn,
        SafeNewton(rtol=1e-14, atol=1e-14),
        jnp.asarray(start),
        options=dict(lower=jnp.asarray(lower), upper=jnp.asarray(upper)),
        throw=False,
    )
    assert sol.result == optx.RESULTS.successful
    assert abs(float(sol.value) - root) < 1e-14 * max(1.0, root)
    assert lower <= float(sol.value) <= upper


def test_non_scalar_input_raises():
    with pytest.raises(ValueError, match="functions of a scalar"):
        optx.root_find(
            lambda t, _: t - 1.0,
            SafeNewton(rtol=1e-12, atol=1e-12),
            jnp.zeros(2),
            options=dict(lower=0.0, upper=2.0),
        )
