"""`collide` and `trajectory`: the entry points. They check the input, pick the path (the ODE solve
or the master tables), and batch the velocities in chunks."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.sharding import Mesh
import jax.tree_util as jtu
from jaxtyping import ArrayLike
import numpy as np

from ._master.evaluate import collide_master
from ._physics.contact import Bodies, Contact
from ._physics.friction import Friction
from ._physics.models import AbstractForceModel
from ._solve.batching import bucketed_size, check_batching, chunked, layout, split
from ._solve.options import SolverOptions
from ._solve.problem import rate_power
from ._solve.results import Collision, ObliqueCollision, Trajectory
from ._solve.single import collide_oblique_one, collide_one, traced_variant, trajectory_one
from ._util.arrays import as_array, cast, pad, unpad
from ._util.compiled import compiled
from ._util.validation import check_finite, check_positive, is_concrete


def prepare(model, contact, v0, solver_options: dict | None):
    """Check the inputs and cast every floating leaf to the computation's dtype (that of `v0`);
    the solver options with their tolerances traced in that dtype (`None` for none, as on the
    master path). (The one input path of `collide`, `trajectory` and `calibrate`.)"""
    options = None if solver_options is None else SolverOptions(**solver_options)
    if not isinstance(model, AbstractForceModel):
        raise TypeError(f"`model` must be a jaxcontact force model, got {type(model).__name__}")
    if not isinstance(contact, Contact):
        raise TypeError(f"`contact` must be a jaxcontact.Contact, got {type(contact).__name__}")
    check_positive("v0", v0)
    v0 = as_array(v0)
    dtype = v0.dtype if jnp.issubdtype(v0.dtype, jnp.floating) else jnp.result_type(float)
    model, contact = cast((model, contact), dtype)
    return model, contact, as_array(v0, dtype), None if options is None else options.traced(dtype)


def _collide_all(model, contact, v0, options, shape, mesh):
    """All collisions of a flat `v0`, laid out as (devices, chunks, width) (`v0` is padded to that
    size): each device runs its chunks (`chunked`), with no communication until the end."""
    devices = 1 if mesh is None else mesh.size
    v0 = v0.reshape(devices, *shape)

    def local(model, contact, v0):
        return chunked(jax.vmap(lambda v: collide_one(model, contact, v, options)), v0)

    out = local(model, contact, v0) if mesh is None else split(local, model, contact, v0, mesh)
    return jtu.tree_map(lambda x: x.reshape(-1), out)


_collide_flat = eqx.filter_jit(_collide_all)


def collide(
    model: AbstractForceModel,
    contact: Contact,
    v0: ArrayLike,
    *,
    chunk_size: int | None = None,
    mesh: Mesh | None = None,
    method: str = "ode",
    **solver_options,
) -> Collision:
    """Simulate the normal impact at each velocity in `v0`.

    One call is one jit-compiled computation, `jax.vmap`-ped over the velocities; later calls with
    new values of the same shapes reuse the compilation (called eagerly, `v0` is padded to a power
    of 2 up to 128 velocities, and to whole chunks of 128 beyond, so that one compilation serves
    every length up to its bucket). `collide` composes with the user's own
    `jax.jit`, `jax.vmap` (over models, contacts or velocities) and derivatives in either mode (`jax.grad`,
    `jax.vjp`, `jax.jacfwd`, `jax.jvp`): they are exact forward sensitivities of a solve with
    smooth ends (see [`solve_scaled`][jaxcontact.solve_scaled]), within about 1e-8 relative at
    the defaults. Second derivatives raise `NotImplementedError`.

    **Arguments:**

    - `model`: a force model, e.g. [`NonNewtonianDashpot`][] (its parameters in SI units).
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `v0`: the impact (approach) velocities, in m/s, > 0; any shape.
    - `chunk_size`: the velocities are solved at most `chunk_size` at a time (`jax.lax.map` over
        `vmap`-ped chunks of equal width; default 128). Working memory is that of one chunk, so it
        stays bounded for millions of velocities, and small chunks run faster on a CPU (their
        arrays stay in cache). Results do not depend on it beyond rounding (about 1e-14).
    - `mesh`: a one-axis `jax.sharding.Mesh` (e.g. [`batch_mesh`][]`()`) to split the velocities
        over its devices (`jax.shard_map`: each device solves its share, chunk by chunk, with no
        communication until the end). Results agree with the unsplit call to about 1e-10 relative
        (the chunks differ in width, which XLA vectorises differently). Forward solves only: under
        `jax.jacfwd`/`jax.grad` it raises `ValueError`; differentiate without `mesh`.
    - `method`: `"ode"` (the default) solves the contact ODE. `"master"` interpolates the
        model's tabulated master curve (`data/master_tables.npz`, see [`load_tables`][]): the same
        fields, to 1e-7 in restitution (docs/master.md, "Accuracy"), faster (about 600x the ODE
        path for 10^5-10^6 velocities on a 2-core CPU, `benchmarks/master_timing.py`) and smooth
        to differentiate, for
        the non-Newtonian dashpot, Kuwabara-Kono, Tsuji, Lee-Herrmann and the linear
        spring-dashpot, and any model with their exponents (a `PowerLaw`, say: tables are found
        by exponents), inside the tables' range of Λ (and n). Above the tabulated separation
        boundary the collision is captured (`Outcome.CAPTURED`, as on the ODE path): e = 0, no
        contact time (NaN), and the repulsive phase's fields (no-attraction restitution,
        repulsive time, δ_max, peak force, both impulses) from a second table that runs from
        below the boundary to log10 Λ = 3 (for the non-Newtonian dashpot, n from 0.2 to 0.95,
        to a lower edge at n < 0.5), to the same accuracy. Elsewhere outside the tables,
        including beyond that second table, nothing is extrapolated: concrete inputs raise
        `ValueError`, traced ones give NaN in every field with `Outcome.OUTSIDE_TABLE`.
        `num_steps` is 0; `chunk_size`, `mesh` and solver options do not apply.
    - `**solver_options`: fields of [`SolverOptions`][] (`rtol`, `atol`, `solver`,
        `max_steps`, `max_scaled_time`).

    **Returns:**

    A [`Collision`][] whose every field has the shape of `v0` (SI units: s, m, N, N s).

    Computations run in `v0`'s floating dtype (JAX's default float dtype for Python numbers or
    integers). `outcome` says how each collision ended ([`Outcome`][]): an over-damped one that
    cannot return to δ = 0 within `max_scaled_time` contact-time scales is CAPTURED, with
    restitution 0 and no contact time (NaN), its other fields answers as for a separated one; a
    solve that runs out of `max_steps` is EXHAUSTED, with every float field NaN.

    Called eagerly (concrete inputs, no `mesh`), the compiled solve is kept between processes in
    jaxcontact's cache (docs/startup.md); under your own `jit`, `vmap` or `grad` nothing of that
    applies.

    **Invalid input.** Concrete values are checked eagerly: a non-positive or non-finite `v0`, or
    an invalid model or contact field, raises `ValueError` (naming the argument and the value)
    before anything is compiled. Values traced under the user's own `jit`, `vmap` or `grad` cannot
    be checked without a host round trip, so they follow *NaN + flag* semantics instead: where v0,
    m*, the stiffness or an exponent is not finite and positive, or the damping is negative, every
    float field of that collision is NaN and `separated` is False. Nothing is thrown from inside
    `jit`, and the other collisions of the batch are unaffected (their values and derivatives).
    Test `jnp.isnan(out.restitution)` to find them.
    """
    if method not in ("ode", "master"):
        raise ValueError(f"`method` must be 'ode' or 'master', got {method!r}")
    check_batching(chunk_size, mesh)
    if method == "master":
        if solver_options or mesh is not None or chunk_size is not None:
            raise ValueError("method='master' takes no solver options, `mesh` or `chunk_size`")
        model, contact, v0, _ = prepare(model, contact, v0, None)
        out = collide_master(model, contact, v0.reshape(-1))
        return out if v0.ndim == 1 else jtu.tree_map(lambda x: x.reshape(v0.shape), out)
    model, contact, v0, options = prepare(model, contact, v0, solver_options)
    devices = 1 if mesh is None else mesh.size
    if mesh is None and is_concrete((model, contact, v0, options)):
        # Padded to a bucketed width and cut in numpy, so that nothing but the solve is compiled
        # (and kept between processes, see `compiled`), and one compile serves many lengths.
        shape = layout(v0.size, chunk_size, devices, bucketed=True)
        flat = as_array(pad(np.asarray(v0).reshape(-1), shape[0] * shape[1]))
        out = compiled("collide", _collide_all, (model, contact, flat, options, shape, mesh))
        return out if flat.size == v0.size and v0.ndim == 1 else unpad(out, v0.size, v0.shape)
    shape = layout(v0.size, chunk_size, devices)
    size = devices * shape[0] * shape[1]
    out = _collide_flat(model, contact, pad(v0.reshape(-1), size), options, shape, mesh)
    return jtu.tree_map(lambda x: x[: v0.size].reshape(v0.shape), out)  # kept sharded on a mesh


def trajectory(
    model: AbstractForceModel, contact: Contact, v0: ArrayLike, n: int = 200, **solver_options
) -> Trajectory:
    """The time series δ(t), v(t), F(t) of the collisions at `v0`, for plots.

    **Arguments:**

    - `model`, `contact`, `v0`, `**solver_options`: as for [`collide`][] (SI units; v0 in m/s).
    - `n`: the number of evenly spaced samples from first touch to separation (for a captured
        collision, to four times its repulsive time, or 10 T where that is NaN).

    **Returns:**

    A [`Trajectory`][] with fields of shape `v0.shape + (n,)`: t in s, δ in m, v in m/s, F in N.
    Invalid traced inputs give NaN, as for [`collide`][].
    """
    if not isinstance(n, int) or n < 2:
        raise ValueError(f"`n` must be an integer ≥ 2, got {n!r}")
    model, contact, v0, options = prepare(model, contact, v0, solver_options)
    out = _trajectory_flat(model, contact, v0.reshape(-1), options, n)
    return jtu.tree_map(lambda x: x.reshape(v0.shape + (n,)), out)


@eqx.filter_jit
def _trajectory_flat(model, contact, v0, options, n):
    return jax.vmap(trajectory_one, in_axes=(None, None, 0, None, None))(model, contact, v0, options, n)


def _check_friction(model, friction) -> None:
    if not isinstance(friction, Friction):
        raise TypeError(f"`friction` must be a jaxcontact.Friction, got {type(friction).__name__}")
    if friction.stiffness is None:
        raise ValueError(
            "`friction.stiffness` is needed here (Pa for the Mindlin variants: 8·G*, "
            "`jaxcontact.mindlin_stiffness(sphere, wall)` gives it from the two materials; N/m for "
            "'linear_history')"
        )
    gamma = model.exponents()[2]
    damped = not is_concrete(friction.damping) or np.any(np.asarray(friction.damping) != 0)
    if damped and (not isinstance(gamma, (int, float)) or rate_power(gamma) != 1.0):
        raise ValueError(
            "a tangential dashpot (`friction.damping` > 0) needs a dashpot exponent γ that is an odd "
            f"whole number or ≥ 2 (the named models' γ = 1), got γ = {gamma}: sign(vs)|vs|^γ is not "
            "smooth where the slip velocity changes sign in stick"
        )


def _collide_oblique_all(model, friction, contact, bodies, v0, vt0, spin, spin_b, options, variant):
    def one(v, t, a, b):
        return collide_oblique_one(model, friction, contact, bodies, v, t, (a, b), options, variant)

    return jax.vmap(one)(v0, vt0, spin, spin_b)


_collide_oblique_flat = eqx.filter_jit(_collide_oblique_all)


def collide_oblique(
    model: AbstractForceModel,
    friction: Friction,
    contact: Contact,
    v0: ArrayLike,
    vt0: ArrayLike,
    spin: ArrayLike = 0.0,
    spin_b: ArrayLike = 0.0,
    *,
    bodies: Bodies | None = None,
    **solver_options,
) -> ObliqueCollision:
    """Simulate the planar oblique impact of a solid sphere on a wall, or of two solid spheres,
    with friction.

    The normal force is `model`'s, solved as by [`collide`][] (the tangential force does not act
    on it); the tangential force is `friction`'s spring, dashpot and Coulomb limit on the contact
    point's slip, and its rolling resistance (if any) the same on the rolling velocity, in the
    same solve, with each change between stick and slip an event that ends a segment
    (docs/oblique.md). Differentiable in every parameter and input, in either mode
    (`jax.grad`, `jax.jacfwd`), by exact forward sensitivities, and batched with `jax.vmap` over
    the broadcast inputs. The spins are about the axis normal to the impact plane; a spin out of
    the plane is outside this model.

    **Arguments:**

    - `model`: the normal force model (its parameters in SI units).
    - `friction`: the [`Friction`][] (μ; the tangential stiffness in Pa for the Mindlin variants,
        N/m for `"linear_history"`, required here; the damping ratio; optionally the rolling
        resistance: μr, kr in N/m, γr in N s/m).
    - `contact`: the [`Contact`][] ([`Contact.sphere_wall`][] or [`Contact.sphere_sphere`][]):
        m* (kg), R* (m), E* (Pa).
    - `v0`: the normal approach speed, m/s, > 0.
    - `vt0`: the tangential velocity of body a's centre relative to body b's at first touch, m/s
        (the incidence angle from the normal is atan(vt0/v0)).
    - `spin`, `spin_b`: the two bodies' angular velocities at first touch, rad/s (default 0),
        signed so that the contact point slips at vs0 = vt0 + R_a·spin + R_b·spin_b
        ([`Bodies`][]). A wall's `spin_b` is 0.
    - `bodies`: the two bodies' radii and masses ([`Bodies.spheres`][] for two spheres); the
        default None is a sphere on a wall, whose radius and mass are `contact`'s R* and m*.
        They must agree with `contact`'s m* and R* (`ValueError` otherwise).
    - `**solver_options`: fields of [`SolverOptions`][] (`rtol`, `atol`, `max_steps`, ...).

    **Returns:**

    An [`ObliqueCollision`][] with the inputs' broadcast shape (SI units: m/s, rad/s, rad, N s, s).
    A solve that cannot keep its tolerance, or takes more than 28 changes between stick and slip,
    is `Outcome.EXHAUSTED`, with NaN in every float field.
    """
    _check_friction(model, friction)
    model, contact, v0, options = prepare(model, contact, v0, solver_options)
    bodies = _bodies(bodies, contact, spin_b)
    check_finite("vt0", vt0)
    check_finite("spin", spin)
    check_finite("spin_b", spin_b)
    friction, bodies = cast((friction, bodies), v0.dtype)
    friction, variant = traced_variant(friction)  # one compile for the four Mindlin variants
    if is_concrete((model, friction, contact, bodies, v0, vt0, spin, spin_b, options)):
        # Padded to a bucketed length (copies of the last impact, cut off again) in numpy, so that
        # one compile serves many lengths (and is kept between processes, see `compiled`).
        inputs = np.broadcast_arrays(*(np.asarray(x, v0.dtype) for x in (v0, vt0, spin, spin_b)))
        size = inputs[0].size
        flat = [as_array(pad(x.reshape(-1), bucketed_size(size))) for x in inputs]
        args = (model, friction, contact, bodies, *flat, options, variant)
        return unpad(compiled("collide_oblique", _collide_oblique_all, args), size, inputs[0].shape)
    inputs = jnp.broadcast_arrays(v0, *(jnp.asarray(x, v0.dtype) for x in (vt0, spin, spin_b)))
    shape = inputs[0].shape
    flat = [x.reshape(-1) for x in inputs]
    out = _collide_oblique_flat(model, friction, contact, bodies, *flat, options, variant)
    return jtu.tree_map(lambda x: x.reshape(shape), out)


def _bodies(bodies: Bodies | None, contact: Contact, spin_b) -> Bodies:
    """`bodies`, or a sphere on a wall with `contact`'s R* and m*; checked against `contact`."""
    if bodies is None:
        if is_concrete(spin_b) and np.any(np.asarray(spin_b) != 0):
            raise ValueError(
                "a wall does not spin: `spin_b` needs two spheres (`bodies=Bodies.spheres(a, b)`)"
            )
        return Bodies(radius_a=contact.radius, mass_a=contact.mass)
    if not isinstance(bodies, Bodies):
        raise TypeError(f"`bodies` must be a jaxcontact.Bodies, got {type(bodies).__name__}")
    if bodies.radius_b is None:
        if is_concrete(spin_b) and np.any(np.asarray(spin_b) != 0):
            raise ValueError("a wall does not spin: `spin_b` must be 0 for `Bodies.wall`")
        mass, radius = bodies.mass_a, bodies.radius_a
    else:
        mass = bodies.mass_a * bodies.mass_b / (bodies.mass_a + bodies.mass_b)
        radius = bodies.radius_a * bodies.radius_b / (bodies.radius_a + bodies.radius_b)
    for name, mine, theirs in (("mass", mass, contact.mass), ("radius", radius, contact.radius)):
        if is_concrete(mine) and is_concrete(theirs):
            if not np.allclose(np.asarray(mine, float), np.asarray(theirs, float), rtol=1e-9, atol=0.0):
                raise ValueError(
                    f"`bodies` and `contact` disagree on the effective {name}: {np.asarray(mine)} from "
                    f"`bodies`, {np.asarray(theirs)} in `contact` (build both from the same materials)"
                )
    return bodies
