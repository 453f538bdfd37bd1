"""The event root finders `SafeSecant` and `SafeNewton`, against closed-form roots."""

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest

from jaxcontact import SafeNewton, SafeSecant

FINDERS = [SafeNewton, SafeSecant]


@pytest.mark.parametrize(
    "fn, lower, upper, start, root",
    [
        (lambda t, _: t**2 - 2.0, 0.0, 3.0, 3.0, np.sqrt(2.0)),
        # Decreasing, as diffrax's event conditions are at a crossing with direction=False.
        (lambda t, _: jnp.cos(t) - t, 0.0, 1.0, 1.0, 0.7390851332151607),
        # Newton from 10 would land far outside the bracket: bisection steps bring it back.
        (lambda t, _: jnp.arctan(t - 1.0), -10.0, 10.0, 10.0, 1.0),
        # Started at the lower end of the bracket (diffrax starts at the upper one).
        (lambda t, _: jnp.cos(t) - t, 0.0, 1.0, 0.0, 0.7390851332151607),
        (lambda t, _: t**2 - 2.0, 0.0, 3.0, 0.0, np.sqrt(2.0)),
        # A PyTree of conditions, the ones that did not fire held at 0 (as diffrax passes them).
        (lambda t, _: (jnp.zeros(()), 0.5 - t), 0.0, 2.0, 2.0, 0.5),
    ],
)
@pytest.mark.parametrize("finder", FINDERS)
def test_roots(finder, fn, lower, upper, start, root):
    sol = optx.root_find(
        fn,
        finder(rtol=1e-14, atol=1e-14),
        jnp.asarray(start),
        options=dict(lower=jnp.asarray(lower), upper=jnp.asarray(upper)),
        throw=False,
    )
    assert sol.result == optx.RESULTS.successful
    assert abs(float(sol.value) - root) < 1e-14 * max(1.0, root)
    assert lower <= float(sol.value) <= upper


@pytest.mark.parametrize("finder", FINDERS)
def test_non_scalar_input_raises(finder):
    with pytest.raises(ValueError, match="functions of a scalar"):
        optx.root_find(
            lambda t, _: t - 1.0,
            finder(rtol=1e-12, atol=1e-12),
            jnp.zeros(2),
            options=dict(lower=0.0, upper=2.0),
        )


def test_newton_cycling_between_the_bracket_ends_converges():
    """A condition whose slope is misjudged by a factor 2 (the value right, the slope half of it):
    each Newton step reflects the iterate about the root, from one end of the bracket exactly
    onto the other, and the bracket never shrinks (as round-off made a Kuwabara-Kono event do in
    issue 32, between two times 5.1e-15 apart, for all of optimistix's 256 iterations). The
    safeguard (Newton only where its step is at most half the step before last) bisects, and
    the root is found."""
    root = 0.375  # (every iterate exact in binary)
    # Value t - root, slope 0.5.
    fn = lambda t, _: 0.5 * (t - root) + jax.lax.stop_gradient(0.5 * (t - root))  # noqa: E731
    sol = optx.root_find(
        fn,
        SafeNewton(rtol=1e-14, atol=1e-14),
        jnp.asarray(0.5),
        options=dict(lower=jnp.asarray(0.25), upper=jnp.asarray(0.5)),
        throw=False,
    )
    assert sol.result == optx.RESULTS.successful
    assert abs(float(sol.value) - root) < 1e-14


@pytest.mark.parametrize("finder, most", [(SafeNewton, 8), (SafeSecant, 12)])
def test_converges_faster_than_bisection(finder, most):
    """On a smooth function the Newton or secant steps are taken: from a bracket of width 1 to
    1e-14 bisection alone needs 47 steps; Newton (quadratic) and the secant method (order 1.6,
    after a first bisection) need far fewer."""
    sol = optx.root_find(
        lambda t, _: jnp.cos(t) - t,
        finder(rtol=1e-14, atol=1e-14),
        jnp.asarray(1.0),
        options=dict(lower=jnp.asarray(0.0), upper=jnp.asarray(1.0)),
        throw=False,
    )
    assert abs(float(sol.value) - 0.7390851332151607) < 1e-14
    assert int(sol.stats["num_steps"]) <= most, int(sol.stats["num_steps"])
