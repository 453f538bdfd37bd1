"""Arrays as strict JSON values (NaN as null, ±inf as strings) and back."""

import math

import numpy as np

from .arrays import as_array


def encode_json(x):
    """`x` (a number, an array or `None`) as JSON values: nested lists of numbers, NaN as `None`,
    ±inf as the strings `"inf"`/`"-inf"`; booleans and integers as they are."""
    if x is None:
        return None
    value = np.asarray(x).tolist()

    def one(v):
        if isinstance(v, list):
            return [one(u) for u in v]
        if isinstance(v, float) and not math.isfinite(v):
            return None if math.isnan(v) else ("inf" if v > 0 else "-inf")
        return v

    return one(value)


def decode_json(value, dtype):
    """The inverse of `encode_json`: a JAX array of `dtype` (`None` as NaN, "inf"/"-inf"/"nan" as such)."""

    def one(v):
        if isinstance(v, list):
            return [one(u) for u in v]
        if v is None:
            return math.nan
        return float(v) if isinstance(v, str) else v

    return as_array(np.asarray(one(value), dtype=dtype))
