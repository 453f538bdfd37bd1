"""Small measurements the figures share (trends, crossings, linearity) and their output helpers."""

import math

import numpy as np

MODEL_STYLE = {"ours": dict(color="C0"), "KK": dict(color="C1", ls="--"), "TS": dict(color="C2", ls="-.")}
"""The line style of each model in every figure."""


def trend(v, e) -> float:
    """The sign of de/dv0 over the curve `e(v)`: +1 rising, -1 falling, 0 flat (|Δe| < 1e-6), NaN
    if neither (not monotone).

    **Arguments:**

    - `v`: the impact velocities (m/s), increasing; `e`: the restitution there (dimensionless).

    **Returns:**

    +1.0, -1.0, 0.0 or NaN.
    """
    d = np.diff(e)
    if np.max(np.abs(e - e[0])) < 1e-6:
        return 0.0
    if np.all(d < 1e-9):
        return -1.0
    if np.all(d > -1e-9):
        return 1.0
    return math.nan


def word(sign: float) -> str:
    """A `trend` sign in words."""
    return {1.0: "rising", -1.0: "falling", 0.0: "flat"}.get(sign, "not monotone")


def crossing(v, e1, e2) -> float:
    """The velocity (m/s) where two curves `e1(v)`, `e2(v)` first cross (linear interpolation), or
    NaN if they do not."""
    d = e1 - e2
    i = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    if i.size == 0:
        return math.nan
    i = i[0]
    return float(v[i] - d[i] * (v[i + 1] - v[i]) / (d[i + 1] - d[i]))


def r_squared(v, e) -> float:
    """R² of the least-squares straight line through the points (`v`, `e`) (dimensionless)."""
    fit = np.polyval(np.polyfit(v, e, 1), v)
    return float(1.0 - np.sum((e - fit) ** 2) / np.sum((e - np.mean(e)) ** 2))


def long_columns(curves, fields: tuple[str, ...]) -> dict:
    """Curves in long format, for one CSV.

    **Arguments:**

    - `curves`: (series name, `Series`) pairs.
    - `fields`: the `Series` fields to write (SI units).

    **Returns:**

    Columns `series`, `v0_m_s` and `fields`, one row per velocity of every curve.
    """
    columns = {"series": [], "v0_m_s": []} | {f: [] for f in fields}
    for name, series in curves:
        columns["series"] += [name] * series.v0.size
        columns["v0_m_s"] += series.v0.tolist()
        for f in fields:
            columns[f] += np.asarray(getattr(series, f)).tolist()
    return columns


def files(stem: str) -> list[str]:
    """A figure's PNG and data CSV, relative to the output folder."""
    return [f"figures/{stem}.png", f"data/{stem}.csv"]
