"""Batching: many impact velocities in chunks (`lax.map` over `vmap`-ped chunks of equal width,
which keeps each solver step's arrays in the CPU's caches), optionally split over devices."""

import equinox as eqx
import jax
from jax.sharding import Mesh, PartitionSpec
import jax.tree_util as jtu
import numpy as np

from .._util.arrays import bucket

AUTO_CHUNK = 128  # velocities per vmapped chunk when `chunk_size` is not given (see benchmarks/)


def layout(n: int, chunk_size: int | None, devices: int, bucketed: bool = False) -> tuple[int, int]:
    """(chunks per device, chunk width) for `n` velocities: as few chunks of at most `chunk_size`
    (default `AUTO_CHUNK`) as cover each device's share, of equal width, so padding is small. With
    `bucketed`, the width is rounded up to a power of 2 (at most the chunk size), so that one
    compiled solve serves every width up to it: the eager calls', which are compiled for their
    shapes (at most twice the work of a call, where the compile it saves takes seconds)."""
    largest = chunk_size or AUTO_CHUNK
    share = max(-(-n // devices), 1)
    width = min(share, largest)
    chunks = -(-share // width)
    width = -(-share // chunks)
    return chunks, min(bucket(width, 1, 2), largest) if bucketed else width


def bucketed_size(n: int) -> int:
    """The padded length of `n` impacts solved in one vmapped call (no chunks): the power of 2 at
    or above `n` up to `AUTO_CHUNK`, beyond it the multiple of `AUTO_CHUNK` (see `layout`)."""
    return bucket(n, 1, 2) if n <= AUTO_CHUNK else AUTO_CHUNK * -(-n // AUTO_CHUNK)


def chunked(one, v0):
    """`one` (a function of a 1-D array of velocities, vmapped inside) over one device's block of
    `v0`, shape (1, chunks, width): `lax.map` over the chunks, each one `vmap` (one compiled
    body, working memory that of one chunk). A single chunk is not wrapped in a `lax.map`: each
    transformation of the solve adds to the time it takes to trace."""
    chunks = v0[0]
    if chunks.shape[0] == 1:
        return jtu.tree_map(lambda x: x[None, None], one(chunks[0]))
    return jtu.tree_map(lambda x: x[None], jax.lax.map(one, chunks))


def split(local, model, contact, v0, mesh):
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
    def forward_only(dynamic, v0):
        return sharded(dynamic, v0)

    @forward_only.defjvp
    def _(primals, tangents):
        raise ValueError(
            "collide(..., mesh=...) solves forward only: differentiate without `mesh` (derivatives "
            "through the event root find do not run inside jax.shard_map with jax 0.10 / lineax 0.1)"
        )

    return forward_only(dynamic, v0)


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


def check_batching(chunk_size, mesh) -> None:
    """`ValueError` unless `chunk_size` is a positive integer or `None` and `mesh` a one-axis mesh
    or `None`."""
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
    ):
        raise ValueError(f"`chunk_size` must be a positive integer or None, got {chunk_size!r}")
    if mesh is not None and (not isinstance(mesh, Mesh) or len(mesh.axis_names) != 1):
        raise ValueError(
            f"`mesh` must be a one-axis jax.sharding.Mesh (see jaxcontact.batch_mesh), got {mesh!r}"
        )
