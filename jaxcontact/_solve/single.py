"""One collision in SI units: scaled to its dimensionless problem, solved, and assembled back.
These are the functions that `collide`, `trajectory` and `calibrate` batch."""

import diffrax
import jax
import jax.numpy as jnp

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._scaling import scale
from .options import SolverOptions
from .phases import solve_scaled
from .problem import Scaled
from .results import assemble, Collision, Trajectory


def problem_of(model: AbstractForceModel, contact: Contact, v0):
    """(the dimensionless [`Scaled`][jaxcontact.Scaled] problem, its `Scale`) at one v0 (m/s)."""
    s = scale(model, contact, v0)
    return Scaled(s.alpha, s.beta, s.gamma, s.lam), s


def collide_one(model: AbstractForceModel, contact: Contact, v0, options: SolverOptions) -> Collision:
    """The [`Collision`][jaxcontact.Collision] at one impact velocity `v0` (m/s, a scalar), with
    `options` traced (`SolverOptions.traced`)."""
    problem, s = problem_of(model, contact, v0)
    return assemble(s, solve_scaled(problem, options, v0.dtype))


def trajectory_one(
    model: AbstractForceModel, contact: Contact, v0, options: SolverOptions, n: int
) -> Trajectory:
    """The [`Trajectory`][jaxcontact.Trajectory] at one impact velocity `v0` (m/s): `n` samples from
    first touch to separation (to four times the repulsive time if it is captured), NaN where the
    inputs are invalid (as for a `Collision`)."""
    problem, s = problem_of(model, contact, v0)
    # A captured collision has no contact time: its samples run to four times its repulsive
    # time, through the creep that follows (to 10 T where that time is not resolved).
    end = jax.lax.stop_gradient(solve_scaled(problem, options, v0.dtype))
    creep = jnp.where(jnp.isfinite(end.repulsive_time), 4.0 * end.repulsive_time, 10.0)
    t_end = jnp.where(end.separated, end.contact_time, creep)
    rtol, atol, _ = options.tolerances(v0.dtype)
    ts = t_end * jnp.linspace(0.0, 1.0, n, dtype=v0.dtype)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, y, args: jnp.stack([y[1], -problem.force_at_overlap(y[0], y[1])])),
        options.solver,
        0.0,
        t_end,
        None,
        jnp.array([0.0, 1.0], v0.dtype),
        saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
        max_steps=8 * options.max_steps,
        throw=False,
    )
    ys = sol.ys
    nan = lambda x: jnp.where(s.valid, x, jnp.nan)  # noqa: E731
    return Trajectory(
        t=nan(s.time * ts),
        overlap=nan(s.length * ys[:, 0]),
        velocity=nan(v0 * ys[:, 1]),
        force=nan(-s.force * jax.vmap(problem.force_at_overlap)(ys[:, 0], ys[:, 1])),
    )
