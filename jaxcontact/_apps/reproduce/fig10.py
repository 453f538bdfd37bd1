"""Fig. 10: restitution against v0 for 4-mm polypropylene (n = 0.21) on the SS plate, with the
Section 5.1.2 parameters and assumed elastic constants."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .measures import files, long_columns, trend, word
from .result import Check
from .rows import Series
from .stages import Stages

FIGURE, STEM = "Fig. 10", "fig10"
TITLE = "polypropylene (n = 0.21): restitution against v0"
CLAIM = "Restitution rises with v0, falls steeply as v0 → 0 and levels off at high v0."
ASSUMES = (
    "The level of e depends on the assumed PP constants; the rising trend does not (it follows from n < 0.4)."
)
LEVELS_OFF = 0.2
"""The largest slope ratio (at 3 m/s over at 0.05 m/s) that counts as levelling off."""


class Fig10Values(eqx.Module):
    """What Fig. 10 measures: the `trend` of e against v0 (+1, -1, 0, NaN if not monotone), `e_low`
    and `e_high` at 0.05 and 3 m/s, `slope_ratio`, de/dv0 at 3 m/s over de/dv0 at 0.05 m/s, and
    the `curve`."""

    trend: float
    e_low: float
    e_high: float
    slope_ratio: float
    curve: Series


def measure(stages: Stages) -> Fig10Values:
    """The trend, end values and slope ratio of PP's curve.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig10Values` (floats and numpy arrays, SI units).
    """
    c = stages.wall("PP")
    slope = np.gradient(c.restitution, c.v0)
    return Fig10Values(
        trend=trend(c.v0, c.restitution),
        e_low=float(c.restitution[0]),
        e_high=float(c.restitution[-1]),
        slope_ratio=float(slope[-1] / slope[0]),
        curve=c,
    )


def verdict(values: Fig10Values) -> tuple[str, str]:
    """Agrees if e rises monotonically with v0 and its slope at 3 m/s is under `LEVELS_OFF` times
    its slope at 0.05 m/s.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    if values.trend != 1:
        return "differs", "The curve does not rise (see numbers)."
    if not values.slope_ratio < LEVELS_OFF:  # (NaN included)
        return "differs", "The curve rises but does not level off at high v0 (see the slope ratio)."
    return (
        "agrees",
        "The curve rises, steeply at low v0 and flattening at high v0 (n < 0.4: Λ ∝ v0^(n-0.4) falls).",
    )


def check(values: Fig10Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 10 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        ("trend; e(0.05), e(3.0)", f"{word(values.trend)}; {values.e_low:.4f}, {values.e_high:.4f}"),
        ("slope at 3 m/s / slope at 0.05 m/s", f"{values.slope_ratio:.3f}"),
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig10Values, out: pathlib.Path) -> None:
    """Write `figures/fig10.png` (+ SVG) and `data/fig10.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    c = values.curve
    spec = dict(
        title="4-mm polypropylene on the SS plate, mu = 5.39e3, n = 0.21",
        xlabel="impact velocity $v_0$ (m/s)",
        ylabel="coefficient of restitution $e$ (-)",
        lines=[dict(x=c.v0, y=c.restitution, label="ours (Section 5.1.2 parameters)")],
    )
    panels(
        out / "figures/fig10.png",
        [spec],
        title="Fig. 10: polypropylene, restitution rising with v0",
        note="PP's elastic constants and density are ASSUMED (E = 1.5 GPa, nu = 0.42, rho = 905 kg/m^3); "
        "the paper gives only 4 mm and about 48 HV. The paper's measured points are not in the paper.",
    )
    write_csv(
        out / "data/fig10.csv",
        long_columns([("PP", c)], ("restitution", "contact_time")),
        "Fig. 10: PP on the SS plate (assumed PP constants).",
    )
