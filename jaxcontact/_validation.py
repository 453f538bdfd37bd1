"""Eager checks of user input, skipped for traced values (under the user's `jit`, `vmap` or `grad`)."""

import jax
import numpy as np


def is_concrete(x) -> bool:
    """Whether `x` holds values we can look at now (not a tracer)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree.leaves(x))


def _first_bad(arr: np.ndarray, bad: np.ndarray) -> str:
    first = arr.reshape(-1)[np.argmax(bad.reshape(-1))].item()
    return repr(first) if arr.ndim == 0 else f"{first!r} (in an array of shape {arr.shape})"


def check_positive(name: str, value, *, allow_zero: bool = False) -> None:
    """Raise `ValueError` unless every element of `value` is finite and > 0 (≥ 0 with `allow_zero`)."""
    if value is None or not is_concrete(value):
        return
    arr = np.asarray(value, dtype=float)
    bad = ~np.isfinite(arr) | ((arr < 0) if allow_zero else (arr <= 0))
    if np.any(bad):
        kind = "non-negative" if allow_zero else "positive"
        raise ValueError(f"`{name}` must be finite and {kind}, got {_first_bad(arr, bad)}")


def check_range(name: str, value, low: float, high: float, *, closed_high: bool) -> None:
    """Raise `ValueError` unless `low < value < high` (or `<= high` when `closed_high`)."""
    if value is None or not is_concrete(value):
        return
    arr = np.asarray(value, dtype=float)
    upper_ok = (arr <= high) if closed_high else (arr < high)
    bad = ~np.isfinite(arr) | ~(arr > low) | ~upper_ok
    if np.any(bad):
        bracket = "]" if closed_high else ")"
        raise ValueError(f"`{name}` must lie in ({low}, {high}{bracket}, got {_first_bad(arr, bad)}")
