"""The event root finders: Newton's method, or the secant method, kept in a bracket by bisection,
for a scalar time.

diffrax hands the root finder the last step's interval `[lower, upper]`, inside which the event
condition changed sign, and a function of t returning the conditions (those that did not fire held
at 0). A bracketing iteration can never leave the step, so it always returns a time inside it. It
bisects also where a Newton or secant step is not at most half the step before last (as Numerical
Recipes' `rtsafe` does), so that it converges at least linearly whatever the function: near a root
whose slope is small, the round-off of the condition makes Newton's steps wander by more than the
tolerance, and without that rule they did for all of optimistix's 256 iterations (issue 32: a
separating Kuwabara-Kono collision at rtol 1e-12 came back EXHAUSTED after 628 steps on one CPU,
whose vector code rounded differently). Neither needs a linear solver (optimistix's `Newton` solves
a least-squares problem with lineax at every iteration), which makes each event cheaper and lets the
solve run inside `jax.shard_map`.

[`SafeSecant`][jaxcontact.SafeSecant], which the solve uses, evaluates the function once per
iteration and never differentiates it: in the compiled solve the event conditions and the dense
output are traced once for the root find, where [`SafeNewton`][jaxcontact.SafeNewton] traces their
derivative as well (issue 33: 10 % of the forward solve's graph). It converges superlinearly (order
1.6) where Newton converges quadratically, a few more evaluations of a cheap function per event.
"""

import abc
from collections.abc import Callable
from typing import Any, ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, Bool, Float, PyTree, Scalar
import optimistix as optx


class _BracketState(eqx.Module):
    lower: Scalar
    upper: Scalar
    flip: Bool[Array, ""]
    step: Float[Array, ""]
    previous: Float[Array, ""]
    value: Float[Array, ""]
    last: Float[Array, ""]  # the previous iterate (where `value` was taken)


def _total(fn, y, args):
    """The sum of the conditions at `y` (diffrax holds the ones that did not fire at 0), and aux."""
    f, aux = fn(y, args)
    return sum(jtu.tree_leaves(f)), aux


class _AbstractBracketed(optx.AbstractRootFinder):
    """A root of a scalar function in a bracket: each iteration evaluates the function once, keeps
    the half of the bracket in which the sign changes, and steps to the point `_estimate` gives
    where that is inside the bracket and at most half the step before last, else to the
    bracket's midpoint. Every iterate becomes one end of the bracket, so the bracket shrinks at
    each step, and the steps halve at least every other step: from a bracket of width h it stops
    within about 2·log2(h/atol) steps. This may only be used with functions of a scalar, and
    requires the options `lower` and `upper`, between which the function changes sign (diffrax's
    events supply them), and a start `y0` at one of them (diffrax starts at the step's end,
    `upper`): which end is negative is read from the value there, so that the function is
    evaluated at no other place (each place is one more trace of the event conditions and of the
    dense output in the compiled solve).

    A function returning a PyTree of scalars is treated as the sum of its leaves: diffrax's event
    root find returns one value per condition, with those that did not fire held at 0.
    """

    rtol: eqx.AbstractVar[float]
    atol: eqx.AbstractVar[float]
    norm: ClassVar[Callable[[PyTree], Scalar]] = jnp.abs

    def init(self, fn, y, args, options, f_struct, aux_struct, tags) -> _BracketState:
        del f_struct, aux_struct, tags
        if jnp.shape(y) != ():
            raise ValueError(f"{type(self).__name__} finds roots of functions of a scalar only")
        lower = jnp.asarray(options["lower"], jnp.result_type(y))
        upper = jnp.asarray(options["upper"], jnp.result_type(y))
        inf = jnp.array(jnp.inf, lower.dtype)
        # Which end is negative is read from the first iterate's value, in `step`.
        return _BracketState(lower, upper, jnp.array(False), inf, inf, inf, inf)

    @abc.abstractmethod
    def _estimate(self, fn, y, args, state: _BracketState):
        """(value at y, aux, the slope there, or 0 for none): one evaluation of `fn`."""

    def step(self, fn, y, args, options, state, tags) -> tuple[Scalar, _BracketState, Any]:
        del options, tags
        value, aux, slope = self._estimate(fn, y, args, state)
        # The first iterate is an end of the bracket, and the other end has the opposite sign:
        # flip (the lower end's value is the larger) is known from its value.
        first = state.step == jnp.inf
        flip = jnp.where(first, jnp.where(y == state.lower, value > 0, value < 0), state.flip)
        # Keep the half of the bracket in which the sign changes.
        move_lower = flip ^ (value < 0)
        lower = jnp.where(move_lower, y, state.lower)
        upper = jnp.where(move_lower, state.upper, y)
        safe_slope = jnp.where(slope == 0, 1.0, slope)
        estimate = y - value / safe_slope
        inside = (slope != 0) & jnp.isfinite(estimate) & (estimate >= lower) & (estimate <= upper)
        # The estimate only where it shrinks fast enough: at most half the step before last.
        fast = jnp.abs(estimate - y) <= 0.5 * state.previous
        new_y = jnp.where(value == 0, y, jnp.where(inside & fast, estimate, lower + 0.5 * (upper - lower)))
        new_state = _BracketState(lower, upper, flip, jnp.abs(new_y - y), state.step, value, y)
        return new_y, new_state, aux

    def terminate(self, fn, y, args, options, state, tags) -> tuple[Bool[Array, ""], optx.RESULTS]:
        del fn, args, options, tags
        scale = self.atol + self.rtol * jnp.abs(y)
        done = (state.step < scale) | (state.value == 0) | (jnp.abs(state.upper - state.lower) < scale)
        return done, optx.RESULTS.successful

    def postprocess(self, fn, y, aux, args, options, state, tags, result):
        del fn, args, options, state, tags, result
        return y, aux, {}


class SafeNewton(_AbstractBracketed):
    """Newton's method in a bracket (see the module docstring): the step y - f/f', with f' by
    forward-mode differentiation of the function, falling back to bisection."""

    rtol: float
    atol: float

    def _estimate(self, fn, y, args, state):
        del state
        (value, aux), (slope, _) = jax.jvp(lambda t: _total(fn, t, args), (y,), (jnp.ones_like(y),))
        return value, aux, slope


class SafeSecant(_AbstractBracketed):
    """The secant method in a bracket (see the module docstring): the step through the last two
    iterates' values, falling back to bisection (the first step, from one value, bisects). The
    function is evaluated once per iteration and never differentiated."""

    rtol: float
    atol: float

    def _estimate(self, fn, y, args, state):
        value, aux = _total(fn, y, args)
        known = jnp.isfinite(state.last) & (state.last != y)
        run = jnp.where(known, y - state.last, 1.0)
        slope = jnp.where(known & jnp.isfinite(state.value), (value - state.value) / run, 0.0)
        return value, aux, slope


_ARGUMENTS = """**Arguments:**

- `rtol`, `atol`: the iteration stops once its last step, or the bracket, is shorter than
    `atol + rtol·|y|`, in the units of y (for events: the dimensionless time).
"""
SafeNewton.__init__.__doc__ = _ARGUMENTS
SafeSecant.__init__.__doc__ = _ARGUMENTS
