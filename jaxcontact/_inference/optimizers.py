"""The fits' optimisers, each taking one model evaluation per iteration.

A fit's iteration evaluates the residuals and their Jacobian at one trial point (one solve with
forward sensitivities per velocity), and the optimiser decides from it whether to accept the
trial and where the next one lies. So the compiled fit holds the augmented solve once: an
optimiser that calls the model from several places (optimistix's Levenberg-Marquardt, optax's
L-BFGS with its zoom line search, which evaluates the model at three call sites) traces and
compiles it once for each (issue 33: 2-4 times the compile of one Jacobian).

- [`LevenbergMarquardt`][]: Marquardt's scaled damping, with Nielsen's rule for changing it.
- `OptaxSteps`: a user's optax optimiser, every evaluated point taken.
- [`LBFGS`][]: optax's L-BFGS direction (`optax.scale_by_lbfgs`) along which a bisection line search
  looks for a step that satisfies the weak Wolfe conditions (Lewis & Overton 2013), each trial
  step one iteration. The curvature condition keeps every pair of the L-BFGS memory positive
  where the loss is not convex.
"""

from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float


class Point(eqx.Module):
    """One evaluation of the model at the parameters θ (p,): the residuals r (N,) and their
    Jacobian ∂r/∂θ (N, p), and the model's restitution and separation flags at the data's
    velocities. Dimensionless, as θ is (logarithms and exponents)."""

    theta: Float[Array, " p"]
    residuals: Float[Array, " N"]
    jacobian: Float[Array, "N p"]
    fitted: Float[Array, " N"]
    separated: Bool[Array, " N"]

    @property
    def loss(self):
        """Σr²."""
        return jnp.sum(self.residuals**2)

    @property
    def gradient(self):
        """∂Σr²/∂θ = 2·Jᵀr."""
        return 2.0 * self.jacobian.T @ self.residuals

    @property
    def usable(self):
        """Whether the optimiser may accept it: its loss and Jacobian finite. (The model's domain is
        not checked here: a fit that ends outside it says so, `fit_one`.)"""
        return jnp.isfinite(self.loss) & jnp.all(jnp.isfinite(self.jacobian))


def _pick(accept, new, old):
    return jax.tree.map(lambda a, b: jnp.where(accept, a, b), new, old)


def _held(theta, gradient, project):
    """The parameters held at a bound of the domain: those that a small step down the gradient
    would take out of it (`project` clips them back). A step leaves them where they are, so that
    the others still descend along the bound."""
    moved = theta - 1e-6 * (1.0 + jnp.abs(theta)) * jnp.sign(gradient)
    return project(moved) != moved


class _LMState(eqx.Module):
    damping: Float[Array, ""]
    growth: Float[Array, ""]
    predicted: Float[Array, ""]


class LevenbergMarquardt(eqx.Module):
    """Levenberg-Marquardt for Σr²: from the accepted point, the step δ solves
    (JᵀJ + λ·D)·δ = -Jᵀr with D the diagonal of JᵀJ (Marquardt's scaling, so that the step does
    not depend on the units of θ), and the trial θ + δ is accepted where the loss falls. The gain
    ratio ρ (the actual fall of the loss over the fall the linear model predicts) sets λ: on
    acceptance λ·max(1/3, 1 - (2ρ - 1)³), on rejection λ·ν with ν doubling at each rejection in a
    row (Nielsen 1999; Madsen, Nielsen & Tingleff, *Methods for non-linear least squares
    problems*, 2004, §3.2), each step cut to at most `max_step` in every component of θ, and none
    for the parameters held at a bound of the domain (where the steepest descent would leave
    it; the others are solved for along the bound). A trial that is not usable (`Point.usable`: a
    solve that failed) is rejected like one that raises the loss.
    """

    initial_damping: float = 1e-3
    max_step: float = 2.0

    def init(self, theta) -> _LMState:
        as_array = lambda x: jnp.asarray(x, theta.dtype)  # noqa: E731
        return _LMState(as_array(self.initial_damping), as_array(2.0), as_array(jnp.inf))

    def step(self, state: _LMState, best: Point, trial: Point, project) -> tuple[_LMState, Point, Array]:
        """(state, the accepted point, the next trial θ) after evaluating `trial`. `best` with an
        infinite loss (before any point was accepted) takes any usable trial. `project` maps θ
        into the model's domain (the next trial is the projected step)."""
        first = ~jnp.isfinite(best.loss)
        rho = (best.loss - trial.loss) / state.predicted
        accept = trial.usable & (first | (rho > 0))
        eased = state.damping * jnp.maximum(1 / 3, 1 - (2 * rho - 1) ** 3)
        damping = jnp.where(
            first, self.initial_damping, jnp.where(accept, eased, state.damping * state.growth)
        )
        damping = jnp.minimum(damping, 1e30)
        growth = jnp.where(accept, 2.0, 2.0 * state.growth)
        best = _pick(accept, trial, best)
        J, r = best.jacobian, best.residuals
        normal, gradient = J.T @ J, J.T @ r
        scale = jnp.diagonal(normal)
        scale = jnp.maximum(scale, 1e-12 * jnp.max(scale) + jnp.finfo(r.dtype).tiny)
        # (The parameters held at a bound take no step: their rows are the identity's.)
        free = ~_held(best.theta, gradient, project)
        both = free[:, None] & free[None, :]
        system = jnp.where(both, normal + damping * jnp.diag(scale), jnp.eye(free.size, dtype=r.dtype))
        delta = -jnp.linalg.solve(system, jnp.where(free, gradient, 0.0))
        # A step of at most `max_step` in each parameter (θ is logarithms and exponents): a Jacobian
        # that is nearly singular far from the optimum gives Gauss-Newton steps that leap (to
        # μ·e^100 from a start with e = 0 data). (And none where the system is singular.)
        delta = jnp.where(jnp.all(jnp.isfinite(delta)), delta, 0.0)
        delta = delta * jnp.minimum(1.0, self.max_step / jnp.maximum(jnp.max(jnp.abs(delta)), 1e-300))
        theta = project(best.theta + delta)
        predicted = best.loss - jnp.sum((r + J @ (theta - best.theta)) ** 2)
        return _LMState(damping, growth, predicted), best, theta


class _LBFGSState(eqx.Module):
    memory: eqx.Module  # optax's ScaleByLBFGSState
    direction: Float[Array, " p"]
    slope: Float[Array, ""]  # the loss's derivative along `direction` at the accepted point
    step: Float[Array, ""]
    lower: Float[Array, ""]
    upper: Float[Array, ""]


class LBFGS(eqx.Module):
    """L-BFGS for Σr², one trial step per iteration. At each accepted point the direction d is
    optax's L-BFGS direction (`optax.scale_by_lbfgs`, memory `memory_size`); along it a bisection
    line search (Lewis & Overton, *Nonsmooth optimization via quasi-Newton methods*, Math.
    Program. 141, 2013) tries the step α = 1 first, and accepts the trial θ + α·d where the weak
    Wolfe conditions hold: the loss fell by at least `c1`·α·(its slope along d), and its slope
    rose to at least `c2` times the old one. A trial that raises the loss too much (or is not
    usable, `Point.usable`) halves the bracket from above; one whose slope is still too steep
    from below (doubling α while there is no upper end). Since the slope condition holds at each
    accepted step, every pair in the memory has positive curvature. Parameters held at a bound of
    the domain (where the steepest descent would leave it) take no step. A bracket that collapses
    without an acceptable step, or a direction that does not descend, restarts from the steepest
    descent with an empty memory.
    """

    memory_size: int = 10
    c1: float = 1e-4
    c2: float = 0.9

    def _optax(self):
        # optax is imported on first use: `import jaxcontact` does not load it.
        import optax

        return optax.scale_by_lbfgs(memory_size=self.memory_size)

    def init(self, theta) -> _LBFGSState:
        one = jnp.ones((), theta.dtype)
        memory = self._optax().init(theta)
        return _LBFGSState(memory, jnp.zeros_like(theta), -one, one, 0 * one, jnp.inf * one)

    def step(
        self, state: _LBFGSState, best: Point, trial: Point, project
    ) -> tuple[_LBFGSState, Point, Array]:
        """(state, the accepted point, the next trial θ) after evaluating `trial`. `best` with an
        infinite loss (before any point was accepted) takes any usable trial. `project` maps θ
        into the model's domain (the next trial is the projected step)."""
        first = ~jnp.isfinite(best.loss)
        sufficient = trial.loss <= best.loss + self.c1 * state.step * state.slope
        flatter = trial.gradient @ state.direction >= self.c2 * state.slope
        accept = trial.usable & (first | (sufficient & flatter))
        too_far = ~trial.usable | ~sufficient
        lower = jnp.where(too_far, state.lower, state.step)
        upper = jnp.where(too_far, state.step, state.upper)
        step = jnp.where(jnp.isinf(upper), 2.0 * state.step, 0.5 * (lower + upper))
        # (The direction is scaled so that α = 1 is a natural step: a bracket of width 1e-10·α, or
        # one below α = 1e-14 with nothing found, has collapsed.)
        collapsed = ~accept & jnp.isfinite(upper) & ((upper - lower <= 1e-10 * upper) | (upper <= 1e-14))
        best = _pick(accept, trial, best)
        # The next direction, from the accepted point (committed where a point was accepted, or
        # from an empty memory where the search restarts).
        restart = collapsed | first
        memory = _pick(restart, self._optax().init(best.theta), state.memory)
        scaled, memory_next = self._optax().update(best.gradient, memory, best.theta)
        # (The parameters held at a bound take no step.)
        free = ~_held(best.theta, best.gradient, project)
        direction = jnp.where(free, -scaled, 0.0)
        slope = best.gradient @ direction
        # (A direction that does not descend, as round-off may give near the optimum: the steepest
        # descent, scaled as optax scales the first step, from an empty memory.)
        descends = slope < 0
        norm = jnp.sqrt(best.gradient @ best.gradient)
        capped = jnp.minimum(1.0, 1.0 / jnp.where(norm > 0, norm, 1.0))
        steepest = jnp.where(free, -best.gradient, 0.0) * capped
        direction = jnp.where(descends, direction, steepest)
        memory_next = _pick(descends, memory_next, self._optax().init(best.theta))
        slope = best.gradient @ direction
        new = accept | collapsed
        one = jnp.ones_like(step)
        state = _LBFGSState(
            memory=_pick(new, memory_next, state.memory),
            direction=jnp.where(new, direction, state.direction),
            slope=jnp.where(new, slope, state.slope),
            step=jnp.where(new, one, step),
            lower=jnp.where(new, 0 * one, lower),
            upper=jnp.where(new, jnp.inf * one, upper),
        )
        return state, best, project(best.theta + state.step * state.direction)


class OptaxSteps(eqx.Module):
    """A user's optax `GradientTransformation` on Σr²: every evaluated point is taken, and the next
    is θ plus the optimiser's update from the loss and its gradient 2·Jᵀr there. An optimiser that
    calls the loss itself (a line search: optax's `lbfgs`) gets `objective`, and each place it calls
    it is one more solve in the compiled fit. Trial points are not projected (the optimiser's
    own)."""

    optimizer: Any
    objective: Callable

    def init(self, theta):
        return self.optimizer.init(theta)

    def step(self, state, best: Point, trial: Point, project) -> tuple[Any, Point, Array]:
        """(state, the evaluated point, the next θ) after evaluating `trial`."""
        del best, project
        value, grad = trial.loss, trial.gradient
        updates, state = self.optimizer.update(
            grad, state, trial.theta, value=value, grad=grad, value_fn=self.objective
        )
        return state, trial, trial.theta + updates
