"""Eager checks of user input, skipped for traced values (under the user's `jit`, `vmap` or `grad`)."""

import jax
import numpy as np


def is_concrete(x) -> bool:
    """Whether `x` holds values we can look at now (not a tracer)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree.leaves(x))


def _first_bad(arr: np.ndarray, bad: np.ndarray) -> str:
    first = arr.reshape(-1)[np.argmax(bad.reshape(-1))].item()
    return repr(first) if arr.ndim == 0 else f"{first!r} (in an array of shape {arr.shape})"


def check_finite(name: str, value) -> None:
    """Raise `ValueError` unless every element of `value` is finite."""
    if value is None or not is_concrete(value):
        return
    arr = np.asarray(value, dtype=float)
    bad = ~np.isfinite(arr)
    if np.any(bad):
        raise ValueError(f"`{name}` must be finite, got {_first_bad(arr, bad)}")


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


# What each column of restitution data must be: the one rule that `calibrate`, the CSV reader and
# the command line share.
RESTITUTION_COLUMNS = (
    ("v0", lambda a: np.isfinite(a) & (a > 0), "finite and > 0"),
    ("restitution", lambda a: np.isfinite(a) & (a >= 0) & (a <= 1), "in [0, 1]"),
    ("sigma", lambda a: np.isfinite(a) & (a > 0), "finite and > 0"),
)


def first_invalid(v0, restitution, sigma=None) -> tuple[str, int, str] | None:
    """The first element of restitution data that breaks `RESTITUTION_COLUMNS`, as (column, index,
    what it must be), or `None` when all are valid. Inputs are 1-D arrays of equal length."""
    arrays = {"v0": v0, "restitution": restitution, "sigma": sigma}
    for name, ok, what in RESTITUTION_COLUMNS:
        if arrays[name] is None:
            continue
        good = ok(np.asarray(arrays[name], dtype=float))
        if not np.all(good):
            return name, int(np.argmin(good)), what
    return None


def check_restitution_data(v0, restitution, sigma=None, where: str = ""):
    """(v0, restitution, sigma) as float arrays, checked: 1-D, non-empty, of matching shapes, and
    valid by `first_invalid`; `ValueError` naming the column and element otherwise."""
    arrays = {}
    for name, x in (("v0", v0), ("restitution", restitution), ("sigma", sigma)):
        if x is None:
            continue
        a = np.asarray(x, dtype=float)
        if a.ndim != 1 or a.size == 0:
            raise ValueError(f"`{name}`{where} must be a non-empty 1-D array, got shape {a.shape}")
        arrays[name] = a
    shapes = {a.shape for a in arrays.values()}
    if len(shapes) != 1:
        listed = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise ValueError(f"the data{where} must have matching shapes, got {listed}")
    bad = first_invalid(arrays["v0"], arrays["restitution"], arrays.get("sigma"))
    if bad is not None:
        name, j, what = bad
        raise ValueError(f"`{name}`{where} must be {what}; element {j} is {float(arrays[name][j])!r}")
    return arrays["v0"], arrays["restitution"], arrays.get("sigma")
