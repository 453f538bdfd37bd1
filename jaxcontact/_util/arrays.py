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


def as_array(x, dtype=None):
    """`x` as a JAX array of `dtype` (default: its own, as JAX would canonicalise it). Concrete
    values go through numpy, so that no XLA computation is compiled for the conversion (an eager
    `jnp.asarray(x, dtype)` compiles one in every new process); traced ones through `jnp`."""
    if isinstance(x, jax.core.Tracer):
        return jnp.asarray(x, dtype)
    if isinstance(x, jax.Array) and (dtype is None or x.dtype == dtype):
        return x
    x = np.asarray(x, dtype)
    return jax.device_put(x.astype(jax.dtypes.canonicalize_dtype(x.dtype), copy=False))


def cast(tree, dtype):
    """Every array-like leaf of `tree` as a `dtype` array."""
    return jtu.tree_map(lambda x: as_array(x, dtype) if eqx.is_array_like(x) else x, tree)
