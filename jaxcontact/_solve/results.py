"""A collision's outcome in SI units (`Collision`), its time series (`Trajectory`), and the one
assembly of a `Collision` from dimensionless results, for the ODE path and the master path alike."""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from .._scaling import Scale
from .outcome import Outcome
from .problem import ScaledCollision


class Collision(eqx.Module):
    """The outcome of one normal collision per impact velocity. Every field has the shape of `v0`.

    **Fields:**

    - `restitution`: e = -v_end/v0, dimensionless, with v_end the overlap rate when δ returns to 0.
        0 where `separated` is False. Within [0, 1] always: the models only dissipate, and values
        the integration error would take outside (by about 1e-7 at the defaults, for nearly
        elastic or barely separating collisions) are clipped to it.
    - `restitution_no_attraction`: -v/v0 at the instant the force first turns attractive, the
        convention of DEM codes that end the contact there (LAMMPS's `limit_damping`). Equal to
        `restitution` when the force never turns attractive. A captured collision has one too
        (> 0 at any finite damping: the force turns attractive before δ returns to 0).
    - `contact_time`: the time from first touch until δ is back at 0, in s. NaN where the
        collision is captured (it has no end: δ does not return to 0 within the time budget at a
        resolved speed).
    - `repulsive_time`: the time until the force first turns attractive, in s; equal to
        `contact_time` when it never does.
    - `max_overlap`: the largest overlap δ_max, in m.
    - `max_force`: the largest repulsive force magnitude (the first peak of |F| during
        compression), in N.
    - `impulse_repulsive`, `impulse_attractive`: |∫F dt| over the repulsive and the attractive
        phases (the paper's eqs. 23-24), in N s, both ≥ 0. By Newton's second law they are m*
        times the velocity change over each phase; `impulse_repulsive - impulse_attractive`
        = m*·v0·(1 + e). A captured collision's attractive phase brings its rebound to rest:
        m*·v0·e_rep.
    - `separated`: whether δ returned to 0 within the time budget (`max_scaled_time`) with a
        rebound speed the solve resolves: one below 100·atol·v0 counts as not separated. (An
        over-damped overlap that creeps towards 0 without reaching it crosses 0 numerically once
        it is below atol, at a speed of the order of the error.) The same as
        `outcome == Outcome.SEPARATED`.
    - `outcome`: what became of the collision, an [`Outcome`][jaxcontact.Outcome] code (int32):
        separated, captured (over-damped: e = 0 is the answer; its docstring tabulates which
        fields hold a number for each outcome), the step budget exhausted (every
        float field NaN, and its derivatives), invalid input or outside the master table (NaN).
    - `num_steps`: the number of accepted solver steps, all phases together.
    """

    restitution: Float[Array, "*batch"]
    restitution_no_attraction: Float[Array, "*batch"]
    contact_time: Float[Array, "*batch"]
    repulsive_time: Float[Array, "*batch"]
    max_overlap: Float[Array, "*batch"]
    max_force: Float[Array, "*batch"]
    impulse_repulsive: Float[Array, "*batch"]
    impulse_attractive: Float[Array, "*batch"]
    separated: Bool[Array, "*batch"]
    outcome: Int[Array, "*batch"]
    num_steps: Int[Array, "*batch"]


class Trajectory(eqx.Module):
    """Time series of one collision per impact velocity, on `n` evenly spaced times from first touch
    to separation (or to the end of the budget). Every field has shape `v0.shape + (n,)`.

    **Fields:**

    - `t`: time, in s.
    - `overlap`: δ, in m.
    - `velocity`: the overlap rate v = dδ/dt, in m/s.
    - `force`: the normal force F on the overlap coordinate, in N (negative = repulsive).
    """

    t: Float[Array, "*batch n"]
    overlap: Float[Array, "*batch n"]
    velocity: Float[Array, "*batch n"]
    force: Float[Array, "*batch n"]


def assemble(scale: Scale, s: ScaledCollision, inside=True) -> Collision:
    """The [`Collision`][jaxcontact.Collision] in SI units from its dimensionless outcome `s`: times
    in T, the overlap in D, the force in m*·v0²/D and impulses in m*·v0 (`scale`). Every float
    field is NaN, and `separated` False, where the inputs were invalid (`scale.valid`,
    `Outcome.INVALID`) or a master table does not cover them (`inside` False,
    `Outcome.OUTSIDE_TABLE`); where the solve was exhausted they are NaN already."""
    # Invalid input: NaN values with zero derivatives (so that masking those rows out leaves the
    # derivatives of the rest of a batch finite). Outside a table: no answer, NaN derivatives too.
    outside = jnp.where(scale.valid & ~inside, jnp.nan, 1.0)
    nan = lambda x: jnp.where(scale.valid, x, jnp.nan) * outside  # noqa: E731
    outcome = jnp.where(
        scale.valid, jnp.where(inside, s.outcome, Outcome.OUTSIDE_TABLE), Outcome.INVALID
    ).astype(jnp.int32)
    return Collision(
        restitution=nan(s.restitution),
        restitution_no_attraction=nan(s.restitution_no_attraction),
        contact_time=nan(scale.time * s.contact_time),
        repulsive_time=nan(scale.time * s.repulsive_time),
        max_overlap=nan(scale.length * s.max_overlap),
        max_force=nan(scale.force * s.max_force),
        impulse_repulsive=nan(scale.momentum * s.impulse_repulsive),
        impulse_attractive=nan(scale.momentum * s.impulse_attractive),
        separated=outcome == Outcome.SEPARATED,
        outcome=outcome,
        num_steps=s.num_steps,
    )


class ObliqueCollision(eqx.Module):
    """The outcome of one planar oblique impact per input (a sphere on a wall, or two spheres),
    from [`collide_oblique`][jaxcontact.collide_oblique]. Every field has the inputs' broadcast
    shape.

    Angles are from the normal, in rad; velocities are body a's centre's relative to body b's
    (the wall's, or sphere b's), along the tangential direction in which `vt0` is positive; the
    spins are about the axis normal to the impact plane, signed so that the contact point's slip
    velocity is vs = vt + R_a·ω_a + R_b·ω_b ([`Bodies`][jaxcontact.Bodies]).

    **Fields:**

    - `normal`: the normal [`Collision`][jaxcontact.Collision] (the tangential force does not act
        on it).
    - `tangential_restitution`: vt_end/vt0 at the centre (1 without friction; NaN where vt0 = 0).
    - `tangential_restitution_contact`: vs_end/vs0 at the contact point (NaN where vs0 = 0).
    - `tangential_velocity`: the centre's tangential velocity after the impact, m/s.
    - `slip_velocity`: the contact point's slip velocity vs after the impact, m/s.
    - `spin`: body a's spin ω_a after the impact, rad/s.
    - `spin_b`: body b's spin ω_b after the impact, rad/s (a wall's stays 0).
    - `rebound_angle`: atan2(vt_end, e·v0) at the centre, rad.
    - `rebound_angle_contact`: atan2(vs_end, e·v0) at the contact point, rad.
    - `impulse_tangential`: the tangential impulse J on body a, N s (b takes -J; negative
        against a slip in the direction of vt0). Each sphere's own centre velocity changes by J/m.
    - `impulse_rolling`: the impulse of the rolling resistance's force Fr, N s (0 without
        [`Friction`][jaxcontact.Friction]'s `rolling_mu`). Its torque R*·n×Fr turns body a's
        spin by -R*·Jr/I_a and body b's by +R*·Jr/I_b, and moves neither centre.
    - `stick_time`, `slip_time`: how long the contact stuck and slipped, s (together the contact
        time; the sliding friction's stick and slip, not the rolling resistance's).
    - `transitions`: the number of changes between stick and slip, the sliding friction's and
        the rolling resistance's together. (A change within rounding of the instant where μ|Fn|
        falls to 0, at separation or the turn to attraction, may count once more or less as the
        last bits fall; it lasts ~0 and moves no other field.)
    - `outcome`: the normal collision's [`Outcome`][jaxcontact.Outcome] (int32). Where it did not
        separate every tangential float field is NaN: a captured sphere stays on the wall, with no
        rebound to measure.
    """

    normal: Collision
    tangential_restitution: Float[Array, "*batch"]
    tangential_restitution_contact: Float[Array, "*batch"]
    tangential_velocity: Float[Array, "*batch"]
    slip_velocity: Float[Array, "*batch"]
    spin: Float[Array, "*batch"]
    spin_b: Float[Array, "*batch"]
    rebound_angle: Float[Array, "*batch"]
    rebound_angle_contact: Float[Array, "*batch"]
    impulse_tangential: Float[Array, "*batch"]
    impulse_rolling: Float[Array, "*batch"]
    stick_time: Float[Array, "*batch"]
    slip_time: Float[Array, "*batch"]
    transitions: Int[Array, "*batch"]
    outcome: Int[Array, "*batch"]
