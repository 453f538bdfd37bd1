"""One collision in SI units: scaled to its dimensionless problem, solved, and assembled back.
These are the functions that `collide`, `trajectory` and `calibrate` batch."""

import dataclasses

import diffrax
import jax
import jax.numpy as jnp

from .._physics.contact import Bodies, Contact
from .._physics.friction import Friction
from .._physics.models import AbstractForceModel
from .._scaling import scale
from .oblique import solve_oblique
from .options import SolverOptions
from .phases import solve_scaled
from .problem import Scaled
from .results import assemble, Collision, ObliqueCollision, Trajectory
from .tangential import ScaledOblique, TANGENTIAL, TRACED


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


def traced_variant(friction: Friction):
    """(friction, variant): a Mindlin variant as `"mindlin"` and its index into `TANGENTIAL` as an
    int32 array, so that one compiled solve serves all four (its cost per step measured within
    the noise, 95-97 µs against 93-98 µs); `"linear_history"` as it is, with None."""
    if not friction.mindlin:
        return friction, None
    index = jnp.asarray(TANGENTIAL.index(friction.tangential), jnp.int32)
    return dataclasses.replace(friction, tangential="mindlin"), index


def oblique_problem_of(
    model: AbstractForceModel,
    friction: Friction,
    contact: Contact,
    bodies: Bodies,
    v0,
    vt0,
    spins,
    variant=None,
):
    """(the dimensionless [`ScaledOblique`][jaxcontact.ScaledOblique] problem, its `Scale`) of the
    impact at the normal approach speed `v0`, relative tangential speed `vt0` (m/s) and the two
    bodies' `spins` (rad/s, signed as in [`Bodies`][jaxcontact.Bodies]); with `variant` (from
    `traced_variant`), the Mindlin variant of that index."""
    s = scale(model, contact, v0)
    normal = Scaled(s.alpha, s.beta, s.gamma, s.lam, radius=friction.mindlin)
    v = jnp.where(s.valid, v0, 1.0)
    # κ: the spring's force in m*·v0²/D per unit of the scaled history (docs/oblique.md).
    energy = contact.mass * v**2
    if friction.mindlin:
        kappa = friction.stiffness * jnp.sqrt(contact.radius) * s.length**2.5 / energy
    else:
        kappa = friction.stiffness * s.length**2 / energy
    slip = (vt0 + bodies.rolling_slip(*spins)) / v
    chi = bodies.slip_factor(contact.mass)
    tangential = friction.tangential if variant is None else TRACED
    problem = ScaledOblique(normal, friction.mu, kappa, friction.damping, slip, chi, tangential, variant)
    if friction.rolling_mu is None:
        return problem, s
    # The rolling spring in m*·v0²/D per D, its dashpot per v0, and vr0 in v0 (docs/oblique.md).
    coupling, rolling_chi = bodies.rolling_factors(contact.mass, contact.radius)
    problem = dataclasses.replace(
        problem,
        rolling_mu=friction.rolling_mu,
        rolling_kappa=friction.rolling_stiffness * s.length**2 / energy,
        rolling_damping=friction.rolling_damping * s.length / (contact.mass * v),
        rolling_slip=bodies.rolling_velocity(*spins, contact.radius) / v,
        coupling=coupling,
        rolling_chi=rolling_chi,
    )
    return problem, s


def collide_oblique_one(
    model: AbstractForceModel,
    friction: Friction,
    contact: Contact,
    bodies: Bodies,
    v0,
    vt0,
    spins,
    options: SolverOptions,
    variant=None,
) -> ObliqueCollision:
    """The [`ObliqueCollision`][jaxcontact.ObliqueCollision] of one impact (scalars in m/s, and
    `spins` a pair in rad/s), with `options` traced (and `variant` as for `oblique_problem_of`)."""
    problem, s = oblique_problem_of(model, friction, contact, bodies, v0, vt0, spins, variant)
    out = solve_oblique(problem, options, v0.dtype)
    normal = assemble(s, out.normal)
    nan = lambda x: jnp.where(s.valid, x, jnp.nan)  # noqa: E731
    vt_end = vt0 + v0 * out.impulse
    vs0 = vt0 + bodies.rolling_slip(*spins)
    vs_end = v0 * out.slip_end
    vn_end = normal.restitution * v0
    impulse = s.momentum * out.impulse
    gain_a, gain_b = bodies.spin_gain()
    rolling = s.momentum * out.rolling_impulse
    rolling_a, rolling_b = bodies.rolling_spin_gain(contact.radius)
    ratio = lambda a, b: jnp.where(b != 0, a / jnp.where(b != 0, b, 1.0), jnp.nan)  # noqa: E731
    return ObliqueCollision(
        normal=normal,
        tangential_restitution=nan(ratio(vt_end, vt0)),
        tangential_restitution_contact=nan(ratio(vs_end, vs0)),
        tangential_velocity=nan(vt_end),
        slip_velocity=nan(vs_end),
        spin=nan(spins[0] + gain_a * impulse + rolling_a * rolling),
        spin_b=nan(spins[1] + gain_b * impulse + rolling_b * rolling),
        rebound_angle=nan(jnp.arctan2(vt_end, vn_end)),
        rebound_angle_contact=nan(jnp.arctan2(vs_end, vn_end)),
        impulse_tangential=nan(impulse),
        impulse_rolling=nan(rolling),
        stick_time=nan(s.time * out.stick_time),
        slip_time=nan(s.time * out.slip_time),
        transitions=out.transitions,
        outcome=normal.outcome,
    )
