"""Padding and casting: the one padding helper of the package (batches, chunks, datasets)."""

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np


def pad(x, size: int, fill=None):
    """`x` (numpy or JAX) extended along its first axis to length `size`, with `fill` or, if `fill`
    is `None`, copies of its last row (of ones when `x` is empty). `x` itself when no padding is
    needed."""
    extra = size - x.shape[0]
    if extra < 0:
        raise ValueError(f"cannot pad an array of length {x.shape[0]} to {size}")
    if extra == 0:
        return x
    xp = jnp if isinstance(x, jax.Array) else np
    if fill is not None:
        tail = xp.full((extra,) + x.shape[1:], fill, dtype=x.dtype)
    elif x.shape[0]:
        tail = xp.repeat(x[-1:], extra, axis=0)
    else:
        tail = xp.ones((extra,) + x.shape[1:], dtype=x.dtype)
    return xp.concatenate([x, tail])


def bucket(n: int, smallest: int = 16, factor: int = 4) -> int:
    """The padded length for `n` items: `smallest`·`factor`^k, the least such ≥ n, so that one
    compilation (kept between processes) serves every size up to it, at most `factor` times the
    work."""
    length = smallest
    while length < n:
        length *= factor
    return length


def as_array(x, dtype=None):
    """`x` as a JAX array of `dtype` (default: its own, as JAX would canonicalise it). Concrete
    values go through numpy, so that no XLA computation is compiled for the conversion (an eager
    `jnp.asarray(x, dtype)` compiles one in every new process); traced ones through `jnp`."""
    if isinstance(x, jax.core.Tracer):
        return jnp.asarray(x, dtype)
    if isinstance(x, jax.Array) and (dtype is None or x.dtype == dtype):
        return x
    x = np.asarray(x, dtype)
    # (Evaluated now even while a function is being traced, e.g. a cached table first built inside
    # a user's `jit`: a traced `device_put` would leak a tracer into what outlives the trace.)
    with jax.ensure_compile_time_eval():
        return jax.device_put(x.astype(jax.dtypes.canonicalize_dtype(x.dtype), copy=False))


def array_namespace(*xs):
    """`jnp` if any of `xs` is traced, else `np`: for small results computed after a solve, where
    an eager `jnp` operation would compile in every new process."""
    return jnp if any(isinstance(x, jax.core.Tracer) for x in xs) else np


def stack(trees):
    """The leaves of equally structured `trees` stacked along a new first axis. Concrete leaves
    go through numpy (an eager `jnp.stack` compiles in every new process), traced ones through `jnp`."""

    def one(*xs):
        if any(isinstance(x, jax.core.Tracer) for x in xs):
            return jnp.stack(xs)
        return as_array(np.stack([np.asarray(x) for x in xs]))

    return jtu.tree_map(one, *trees)


def take(tree, index):
    """Every array leaf of `tree` indexed by `index` (an int, a slice or a tuple of them), through
    numpy where it is concrete (eager JAX indexing compiles in every new process)."""

    def one(x):
        if isinstance(x, jax.core.Tracer) or not isinstance(x, (jax.Array, np.ndarray)):
            return x[index]
        return as_array(np.asarray(x)[index])

    return jtu.tree_map(one, tree)


def unpad(tree, size: int, shape: tuple):
    """The first `size` rows of every array leaf of `tree` (the concrete results of a batch padded
    by `pad`), reshaped to `shape`, through numpy: nothing is compiled."""
    return jtu.tree_map(lambda x: as_array(np.asarray(x)[:size].reshape(shape)), tree)


def cast(tree, dtype):
    """Every array-like leaf of `tree` as a `dtype` array."""
    return jtu.tree_map(lambda x: as_array(x, dtype) if eqx.is_array_like(x) else x, tree)
