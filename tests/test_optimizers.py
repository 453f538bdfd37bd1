"""The fits' optimisers (`LevenbergMarquardt`, `LBFGS`: one model evaluation per iteration) on
least-squares problems with known minima: Rosenbrock's valley as residuals, a linear problem against
its normal-equation solution, and a bound on γ (the projection into the model's domain)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxcontact._inference.optimizers import LBFGS, LevenbergMarquardt, Point


def _rosenbrock(theta):
    return jnp.stack([10.0 * (theta[1] - theta[0] ** 2), 1.0 - theta[0]])


A = jnp.array([[3.0, 0.5], [0.2, 1.0], [1.0, -1.0], [0.5, 2.0]])
B = jnp.array([1.0, 2.0, 0.5, -1.0])


def _linear(theta):
    return A @ theta - B


def _minimise(rule, residuals, theta0, steps, project=lambda t: t):
    """Run `rule` from θ0 for `steps` evaluations (eagerly, as the fits' loop does compiled)."""
    step = jax.jit(lambda state, best, point: rule.step(state, best, point, project))
    evaluate = jax.jit(lambda t: Point(t, residuals(t), jax.jacfwd(residuals)(t), t, jnp.ones(2, bool)))
    theta = jnp.asarray(theta0)
    n = residuals(theta).shape[0]
    best = Point(theta, jnp.full(n, jnp.inf), jnp.zeros((n, 2)), theta, jnp.ones(2, bool))
    state = rule.init(theta)
    losses = []
    for _ in range(steps):
        state, best, theta = step(state, best, evaluate(theta))
        losses.append(float(best.loss))
    return best, np.array(losses)


@pytest.mark.parametrize("rule, steps", [(LevenbergMarquardt(), 60), (LBFGS(), 150)])
def test_rosenbrock_valley(rule, steps):
    """From (-1.2, 1), the classic start: the minimum (1, 1), with the accepted loss never rising."""
    best, losses = _minimise(rule, _rosenbrock, [-1.2, 1.0], steps)
    np.testing.assert_allclose(np.asarray(best.theta), [1.0, 1.0], atol=1e-6)
    assert np.all(np.diff(losses) <= 0)


@pytest.mark.parametrize("rule", [LevenbergMarquardt(), LBFGS()])
def test_linear_least_squares(rule):
    """The minimiser of |Aθ - b|² is the normal equations' solution (numpy's lstsq)."""
    best, _ = _minimise(rule, _linear, [5.0, -5.0], 60)
    exact = np.linalg.lstsq(np.asarray(A), np.asarray(B), rcond=None)[0]
    np.testing.assert_allclose(np.asarray(best.theta), exact, atol=1e-7)


@pytest.mark.parametrize("rule", [LevenbergMarquardt(), LBFGS()])
def test_trials_stay_in_the_domain(rule):
    """With the second parameter bounded below by 0.5 (the unconstrained minimum of the linear
    problem lies below it), every trial is projected: the result is on the bound, and minimises
    the first parameter there (a one-dimensional least-squares problem)."""
    seen = []

    def project(theta):
        return theta.at[1].set(jnp.maximum(theta[1], 0.5))

    def residuals(theta):
        jax.debug.callback(lambda t: seen.append(np.asarray(t)), theta)
        return _linear(theta)

    exact = np.linalg.lstsq(np.asarray(A), np.asarray(B), rcond=None)[0]
    assert exact[1] < 0.5
    best, _ = _minimise(rule, residuals, [0.0, 2.0], 80, project)
    assert min(t[1] for t in seen) >= 0.5
    first = np.linalg.lstsq(np.asarray(A[:, :1]), np.asarray(B - 0.5 * A[:, 1]), rcond=None)[0][0]
    np.testing.assert_allclose(np.asarray(best.theta), [first, 0.5], atol=1e-6)


@pytest.mark.parametrize("rule", [LevenbergMarquardt(), LBFGS()])
def test_unusable_trials_are_rejected(rule):
    """A trial whose evaluation is not finite (a failed solve) is never accepted: the search backs
    off and still reaches the minimum, which lies next to the region where the residuals are NaN."""

    def residuals(theta):
        r = _linear(theta)
        return jnp.where(theta[0] > 0.6, jnp.nan, r)

    best, losses = _minimise(rule, residuals, [-3.0, 3.0], 120)
    assert np.all(np.isfinite(losses))
    exact = np.linalg.lstsq(np.asarray(A), np.asarray(B), rcond=None)[0]
    assert exact[0] < 0.6
    np.testing.assert_allclose(np.asarray(best.theta), exact, atol=1e-6)
