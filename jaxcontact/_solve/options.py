"""How a collision is integrated: tolerances, the Runge-Kutta solver, and the step and time budgets."""

import dataclasses
import warnings

import diffrax
import equinox as eqx
import jax.numpy as jnp

from .._util.arrays import as_array
from .._util.validation import check_positive


class SolverOptions(eqx.Module):
    """How [`collide`][jaxcontact.collide] integrates. All tolerances refer to the dimensionless
    overlap ξ = δ/D and rate ξ' = v/v0, which are of order 1 during a collision (and, when
    differentiating, to their sensitivities).

    **Fields:**

    - `rtol`, `atol`: the step-size controller's tolerances; `None` picks 1e-8 / 1e-10 in float64
        and 1e-5 / 1e-7 in float32.
    - `solver`: a diffrax Runge-Kutta solver with dense output (default `diffrax.Dopri5()`).
    - `adjoint`: deprecated and ignored. Derivatives are exact forward sensitivities in every mode
        (`jax.grad`, `jax.vjp`, `jax.jacfwd`, `jax.jvp`); passing an adjoint warns.
    - `max_steps`: the step budget of each of the four phases of a collision (default 65536,
        which no collision of the physical range needs: the slowest, over-damped ones that
        creep back for hundreds of T, take about 16 000). A collision that runs out of it is
        `Outcome.EXHAUSTED`, with NaN fields, never a number; steps cost only where taken.
    - `max_scaled_time`: the time budget in units of T = D/v0 (an elastic Hertz contact lasts
        about 3.2 T). A collision that cannot return to δ = 0 within it is captured.
    """

    rtol: float | None = None
    atol: float | None = None
    solver: diffrax.AbstractSolver = diffrax.Dopri5()
    adjoint: diffrax.AbstractAdjoint | None = None
    max_steps: int = 65536
    max_scaled_time: float = 1e3

    def __check_init__(self):
        check_positive("rtol", self.rtol)
        check_positive("atol", self.atol)
        check_positive("max_scaled_time", self.max_scaled_time)
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ValueError(f"`max_steps` must be a positive integer, got {self.max_steps!r}")
        if not isinstance(self.solver, diffrax.AbstractSolver):
            raise TypeError(f"`solver` must be a diffrax solver, got {self.solver!r}")
        if self.adjoint is not None:
            if not isinstance(self.adjoint, diffrax.AbstractAdjoint):
                raise TypeError(f"`adjoint` must be a diffrax adjoint, got {self.adjoint!r}")
            warnings.warn(
                "`adjoint` is deprecated and ignored: collide's derivatives are exact forward "
                "sensitivities in every mode (jax.grad, jax.vjp, jax.jacfwd, jax.jvp); drop the argument",
                DeprecationWarning,
                stacklevel=4,
            )

    def tolerances(self, dtype) -> tuple:
        """(rtol, atol, root-finder tolerance) for computations in `dtype`."""
        double = jnp.finfo(dtype).bits == 64
        rtol = self.rtol if self.rtol is not None else (1e-8 if double else 1e-5)
        atol = self.atol if self.atol is not None else (1e-10 if double else 1e-7)
        eps = 10 * float(jnp.finfo(dtype).eps)
        if isinstance(rtol, (int, float)) and isinstance(atol, (int, float)):
            return rtol, atol, max(min(rtol, atol) * 1e-2, eps)  # (no computation to compile)
        return rtol, atol, jnp.maximum(jnp.minimum(rtol, atol) * 1e-2, eps)

    def traced(self, dtype) -> "SolverOptions":
        """These options with the tolerances and the time budget as `dtype` arrays (defaults filled
        in), so that a jit-compiled solve does not recompile for new values of them."""
        rtol, atol, _ = self.tolerances(dtype)
        return dataclasses.replace(
            self,
            rtol=as_array(rtol, dtype),
            atol=as_array(atol, dtype),
            max_scaled_time=as_array(self.max_scaled_time, dtype),
            adjoint=None,
        )
