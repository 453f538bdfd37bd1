"""`collide` and `trajectory`: a collision in SI units, scaled to the dimensionless problem of
`_solve.py` and back, batched in chunks.

With D = (m*·v0²/K)^(1/(1+α)) and T = D/v0 (docs: "Scaling") every collision of a batch takes
about the same number of steps, and absolute tolerances mean the same thing for a steel bead and a
nylon one. Batches are solved in chunks (`lax.map` over `vmap`-ped chunks), which keeps the arrays
of each solver step small enough for the CPU's caches.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
from jax.sharding import Mesh, PartitionSpec
import jax.tree_util as jtu
from jaxtyping import Array, ArrayLike, Bool, Float, Int
import numpy as np

from ._contact import Contact
from ._models import AbstractForceModel
from ._solve import Scaled as _Scaled, solve_scaled as _solve_scaled, SolverOptions
from ._validation import check_positive


class Collision(eqx.Module):
    """The outcome of one normal collision per impact velocity. Every field has the shape of `v0`.

    **Fields:**

    - `restitution`: e = -v_end/v0, dimensionless, with v_end the overlap rate when δ returns to 0.
        0 where `separated` is False. Within [0, 1] always: the models only dissipate, and values
        the integration error would take outside (by about 1e-7 at the defaults, for nearly
        elastic or barely separating collisions) are clipped to it.
    - `restitution_no_attraction`: -v/v0 at the instant the force first turns attractive, the
        convention of DEM codes that end the contact there. Equal to `restitution` when the force
        never turns attractive.
    - `contact_time`: the time from first touch until δ is back at 0, in s. Where `separated` is
        False, the time simulated before the budget ran out (a lower bound).
    - `repulsive_time`: the time until the force first turns attractive, in s; equal to
        `contact_time` when it never does.
    - `max_overlap`: the largest overlap δ_max, in m.
    - `max_force`: the largest repulsive force magnitude (the first peak of |F| during
        compression), in N.
    - `impulse_repulsive`, `impulse_attractive`: |∫F dt| over the repulsive and the attractive
        phases (the paper's eqs. 23-24), in N s, both ≥ 0. By Newton's second law they are m*
        times the velocity change over each phase; `impulse_repulsive - impulse_attractive`
        = m*·v0·(1 + e).
    - `separated`: whether δ returned to 0 within the budget (`max_steps` per phase and
        `max_scaled_time`) with a rebound speed the solve resolves: one below 100·atol·v0 counts
        as not separated. (An over-damped overlap that creeps towards 0 without reaching it
        crosses 0 numerically once it is below atol, at a speed of the order of the error.)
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


def _scale(model: AbstractForceModel, contact: Contact, v0):
    """(problem, D in m, T in s, force scale in N, valid) for one impact velocity v0 (m/s).

    `valid` is False where a (traced, so unchecked) input is out of its domain: v0, m*, K or an
    exponent not finite and positive, or the damping negative. The problem is then replaced by a
    harmless elastic one, so that the element costs no more than any other and its derivatives stay
    finite; [`collide`][] reports it as NaN."""
    alpha, beta, gamma = model.exponents()
    stiffness = model.stiffness(contact)
    damping = model.damping_coefficient(contact)
    mass = contact.mass
    positive = lambda x: jnp.isfinite(x) & (x > 0)  # noqa: E731
    valid = positive(v0) & positive(mass) & positive(stiffness) & positive(alpha) & positive(gamma)
    valid = valid & jnp.isfinite(beta) & (beta >= 0) & jnp.isfinite(damping) & (damping >= 0)
    # Out-of-domain values are swapped out before use (not after), so that no NaN reaches a
    # derivative of the valid elements. Python-number exponents stay static (`power`'s fast paths).

    def safe(x, fill):
        return x if isinstance(x, (int, float)) else jnp.where(valid, x, fill)

    alpha, beta, gamma = safe(alpha, 1.5), safe(beta, 1.0), safe(gamma, 1.0)
    v0, mass, stiffness, damping = safe(v0, 1.0), safe(mass, 1.0), safe(stiffness, 1.0), safe(damping, 0.0)
    length = (mass * v0**2 / stiffness) ** (1.0 / (1.0 + alpha))
    lam = damping * length ** (1.0 + beta) * v0 ** (gamma - 2.0) / mass
    problem = _Scaled(alpha, beta, gamma, lam)
    return problem, length, length / v0, mass * v0**2 / length, valid


def _collide_one(model, contact, v0, options):
    problem, length, time, force, valid = _scale(model, contact, v0)
    s = _solve_scaled(problem, options, v0.dtype)
    momentum = contact.mass * v0
    nan = lambda x: jnp.where(valid, x, jnp.nan)  # noqa: E731
    return Collision(
        restitution=nan(s.restitution),
        restitution_no_attraction=nan(s.restitution_no_attraction),
        contact_time=nan(time * s.contact_time),
        repulsive_time=nan(time * s.repulsive_time),
        max_overlap=nan(length * s.max_overlap),
        max_force=nan(force * s.max_force),
        impulse_repulsive=nan(momentum * s.impulse_repulsive),
        impulse_attractive=nan(momentum * s.impulse_attractive),
        separated=s.separated & valid,
        num_steps=s.num_steps,
    )


AUTO_CHUNK = 128  # velocities per vmapped chunk when `chunk_size` is not given (see benchmarks/)


def _layout(n: int, chunk_size: int | None, devices: int) -> tuple[int, int]:
    """(chunks per device, chunk width) for `n` velocities: as few chunks of at most `chunk_size`
    (default `AUTO_CHUNK`) as cover each device's share, of equal width, so padding is small."""
    share = max(-(-n // devices), 1)
    width = min(share, chunk_size or AUTO_CHUNK)
    chunks = -(-share // width)
    return chunks, -(-share // chunks)


@eqx.filter_jit
def _collide_flat(model, contact, v0, options, layout, mesh):
    """All collisions of a flat `v0`, laid out as (devices, chunks, width) (`v0` is padded to that
    size): each device runs `lax.map` over its chunks, each chunk one `vmap` (one compiled body,
    working memory that of one chunk)."""
    devices = 1 if mesh is None else mesh.size
    v0 = v0.reshape(devices, *layout)

    def local(model, contact, v0):
        # One device's block, (1, chunks, width). (Each transformation of the solve adds to the
        # time it takes to trace, so a single chunk is not wrapped in a `lax.map`.)
        one = jax.vmap(lambda v: _collide_one(model, contact, v, options))
        chunks = v0[0]
        if chunks.shape[0] == 1:
            return jtu.tree_map(lambda x: x[None, None], one(chunks[0]))
        return jtu.tree_map(lambda x: x[None], jax.lax.map(one, chunks))

    out = local(model, contact, v0) if mesh is None else _split(local, model, contact, v0, mesh)
    return jtu.tree_map(lambda x: x.reshape(-1), out)


def _split(local, model, contact, v0, mesh):
    """`local` with `v0`'s leading axis split across `mesh`'s devices by `jax.shard_map`: each
    device runs its own chunks with its own loops, with no communication until the end.

    Forward solves only: derivatives through the event root find do not trace inside `shard_map`
    (optimistix's and lineax's structure checks fail there, jax 0.10 / lineax 0.1), so a derivative
    raises a clear error instead. (GSPMD partitioning differentiates, but its devices combine their
    loop conditions at every step, which made it slower than one device on a CPU.)
    """
    spec = PartitionSpec(mesh.axis_names[0])
    replicated = PartitionSpec()
    dynamic, static = eqx.partition((model, contact), eqx.is_array)

    def run(dynamic, v0):
        model, contact = eqx.combine(dynamic, static)
        return local(model, contact, v0)

    sharded = jax.shard_map(run, mesh=mesh, in_specs=(replicated, spec), out_specs=spec, check_vma=False)

    @jax.custom_jvp
    def split(dynamic, v0):
        return sharded(dynamic, v0)

    @split.defjvp
    def _(primals, tangents):
        raise ValueError(
            "collide(..., mesh=...) solves forward only: differentiate without `mesh` (derivatives "
            "through the event root find do not run inside jax.shard_map with jax 0.10 / lineax 0.1)"
        )

    return split(dynamic, v0)


def batch_mesh(devices=None) -> Mesh:
    """A one-axis device mesh (axis `"batch"`) over `devices` (default: every device JAX sees), for
    the `mesh` argument of [`collide`][] and [`calibrate_batch`][].

    **Arguments:**

    - `devices`: a sequence of JAX devices, or `None` for `jax.devices()`.

    **Returns:**

    A `jax.sharding.Mesh`.
    """
    devices = jax.devices() if devices is None else list(devices)
    return Mesh(np.array(devices), ("batch",))


def _check_batching(chunk_size, mesh):
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
    ):
        raise ValueError(f"`chunk_size` must be a positive integer or None, got {chunk_size!r}")
    if mesh is not None and (not isinstance(mesh, Mesh) or len(mesh.axis_names) != 1):
        raise ValueError(
            f"`mesh` must be a one-axis jax.sharding.Mesh (see jaxcontact.batch_mesh), got {mesh!r}"
        )


def _pad(flat, size):
    """`flat` padded with copies of its last element to length `size`; and the pad size."""
    pad = size - flat.shape[0]
    fill = flat[-1:] if flat.shape[0] else jnp.ones(1, flat.dtype)
    return (jnp.concatenate([flat, jnp.repeat(fill, pad)]) if pad else flat), pad


def _prepare(model, contact, v0, solver_options):
    """Check inputs and cast every floating leaf to the computation's dtype (that of `v0`); the
    solver options with their tolerances traced in that dtype."""
    options = SolverOptions(**solver_options)
    if not isinstance(model, AbstractForceModel):
        raise TypeError(f"`model` must be a jaxcontact force model, got {type(model).__name__}")
    if not isinstance(contact, Contact):
        raise TypeError(f"`contact` must be a jaxcontact.Contact, got {type(contact).__name__}")
    check_positive("v0", v0)
    v0 = jnp.asarray(v0)
    dtype = v0.dtype if jnp.issubdtype(v0.dtype, jnp.floating) else jnp.result_type(float)
    model, contact = _cast((model, contact), dtype)
    return model, contact, v0.astype(dtype), options.traced(dtype)


def _cast(tree, dtype):
    """Every array-like leaf of `tree` as a `dtype` array."""
    return jtu.tree_map(lambda x: jnp.asarray(x, dtype) if eqx.is_array_like(x) else x, tree)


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
    new values of the same shapes reuse the compilation. `collide` composes with the user's own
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
        fields, to 1e-6 in restitution, a thousand times faster and smooth to differentiate, for
        the non-Newtonian dashpot, Kuwabara-Kono, Tsuji, Lee-Herrmann and the linear
        spring-dashpot, inside the tables' range of Λ (and n). Outside it nothing is
        extrapolated: concrete inputs raise `ValueError`, traced ones give NaN with
        `separated=False`. `num_steps` is 0; `chunk_size`, `mesh` and solver options do not apply.
    - `**solver_options`: fields of [`SolverOptions`][] (`rtol`, `atol`, `solver`,
        `max_steps`, `max_scaled_time`).

    **Returns:**

    A [`Collision`][] whose every field has the shape of `v0` (SI units: s, m, N, N s).

    Computations run in `v0`'s floating dtype (JAX's default float dtype for Python numbers or
    integers). A collision that does not separate within the budget (`max_steps`, or
    `max_scaled_time` contact-time scales: an over-damped one, say) is flagged by
    `separated = False`, has restitution 0, and its times and impulses are those at the end of the
    budget.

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
    _check_batching(chunk_size, mesh)
    if method == "master":
        if solver_options or mesh is not None or chunk_size is not None:
            raise ValueError("method='master' takes no solver options, `mesh` or `chunk_size`")
        from ._master import collide_master

        model, contact, v0, _ = _prepare(model, contact, v0, {})
        out = collide_master(model, contact, v0.reshape(-1))
        return jtu.tree_map(lambda x: x.reshape(v0.shape), out)
    model, contact, v0, options = _prepare(model, contact, v0, solver_options)
    devices = 1 if mesh is None else mesh.size
    layout = _layout(v0.size, chunk_size, devices)
    flat, pad = _pad(v0.reshape(-1), devices * layout[0] * layout[1])
    out = _collide_flat(model, contact, flat, options, layout, mesh)
    return jtu.tree_map(lambda x: x[: x.shape[0] - pad].reshape(v0.shape), out)


def _trajectory_one(model, contact, v0, options, n):
    problem, length, time, force, _ = _scale(model, contact, v0)
    t_end = jax.lax.stop_gradient(_solve_scaled(problem, options, v0.dtype).contact_time)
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
    return Trajectory(
        t=time * ts,
        overlap=length * ys[:, 0],
        velocity=v0 * ys[:, 1],
        force=-force * jax.vmap(problem.force_at_overlap)(ys[:, 0], ys[:, 1]),
    )


@eqx.filter_jit
def _trajectory_flat(model, contact, v0, options, n):
    return jax.vmap(_trajectory_one, in_axes=(None, None, 0, None, None))(model, contact, v0, options, n)


def trajectory(
    model: AbstractForceModel, contact: Contact, v0: ArrayLike, n: int = 200, **solver_options
) -> Trajectory:
    """The time series δ(t), v(t), F(t) of the collisions at `v0`, for plots.

    **Arguments:**

    - `model`, `contact`, `v0`, `**solver_options`: as for [`collide`][] (SI units; v0 in m/s).
    - `n`: the number of evenly spaced samples from first touch to separation.

    **Returns:**

    A [`Trajectory`][] with fields of shape `v0.shape + (n,)`: t in s, δ in m, v in m/s, F in N.
    """
    if not isinstance(n, int) or n < 2:
        raise ValueError(f"`n` must be an integer ≥ 2, got {n!r}")
    model, contact, v0, options = _prepare(model, contact, v0, solver_options)
    out = _trajectory_flat(model, contact, v0.reshape(-1), options, n)
    return jtu.tree_map(lambda x: x.reshape(v0.shape + (n,)), out)


def elastic_max_overlap(contact: Contact, v0, stiffness=None):
    """Hertz's maximum overlap (5·m*·v0²/(4K))^(2/5), in m, for v0 in m/s (K in N m^-3/2; default
    Hertz's 4/3·E*·√R*). An upper bound on the maximum overlap of every dissipative Hertz-based model."""
    stiffness = contact.hertz_stiffness if stiffness is None else stiffness
    return (5.0 * contact.mass * jnp.asarray(v0) ** 2 / (4.0 * stiffness)) ** 0.4
