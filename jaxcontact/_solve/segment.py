"""One segment of a solve: a `diffeqsolve` from where it starts to its first event, the one call
that the normal phases (`phases.py`) and the oblique segments (`oblique.py`) share."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int, PyTree
import optimistix as optx

from .root import SafeSecant


class SegmentEnd(eqx.Module):
    """Where a segment's solve stopped: the independent variable, the state (with the
    sensitivities, where they ride along), the mask of its event conditions, its accepted steps,
    and whether it failed (ran out of steps, or ended non-finite)."""

    s: Float[Array, ""]
    state: PyTree
    mask: Bool[Array, " conditions"]
    steps: Int[Array, ""]
    failed: Bool[Array, ""]

    @property
    def y(self):
        """The state where the solve stopped (without the sensitivities)."""
        return self.state[0] if isinstance(self.state, tuple) else self.state

    def sensitivities(self, start):
        """The sensitivities where the solve stopped (`start`, those it started from, where none
        rode along)."""
        return self.state[1] if isinstance(self.state, tuple) else start


def error_norm(weight, sensitivities: bool):
    """The step-size controller's norm of the scaled error: the state's only, weighted by
    `weight` (the rate variable z by p, so that the tolerance applies to u = sign(z)|z|^p). The
    sensitivities (the second part of the state, where there are any) are carried, not
    controlled: the augmented solve takes the plain solve's steps, and returns its values."""

    def norm(error):
        return optx.rms_norm((error[0] if sensitivities else error) * weight)

    return norm


def integrate_segment(field, y0, conditions, s, s_end, go, options, dtype, norm) -> SegmentEnd:
    """Solve d(state)/ds = `field(s, state, args)` from (s, `y0`) towards `s_end`, ending at the
    first of `conditions` (functions of (s, state); float ones falling to 0, boolean ones
    turning true), located by `SafeSecant`; nothing when `go` is False. `y0` is the state, or
    (state, sensitivities)."""
    rtol, atol, root_tol = options.tolerances(dtype)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(field),
        options.solver,
        s,
        jnp.where(go, s_end, s),
        None,
        y0,
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, norm=norm),
        event=diffrax.Event(tuple(conditions), SafeSecant(root_tol, root_tol), direction=False),
        max_steps=options.max_steps,
        throw=False,
        # (Never differentiated by diffrax, the custom JVPs of the solves do: its plain loops, not
        # the checkpointed ones that reverse mode would need.)
        adjoint=diffrax.ForwardMode(),
    )
    s_at = sol.ts[-1]
    state = jax.tree.map(lambda a: a[-1], sol.ys)
    y_at = state[0] if isinstance(state, tuple) else state
    # A segment that runs out of steps, or ends non-finite (a stiff solve whose last, rejected
    # step overflowed), has not kept its tolerance. (The sensitivities are not checked here: they
    # do not steer the steps; non-finite ones give NaN derivatives.)
    okay = (sol.result == diffrax.RESULTS.successful) | (sol.result == diffrax.RESULTS.event_occurred)
    failed = go & ~(okay & jnp.isfinite(s_at) & jnp.all(jnp.isfinite(y_at)))
    return SegmentEnd(
        s=s_at,
        state=state,
        mask=jnp.stack(sol.event_mask) & go & ~failed,
        steps=jnp.where(go, sol.stats["num_steps"], 0),
        failed=failed,
    )
