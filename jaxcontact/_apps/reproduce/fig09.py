"""Fig. 9: the power-law index n against Vickers hardness, from the paper's own Tables 1 and 3 (PP
from Section 5.1.2)."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .measures import files
from .result import Check
from .stages import Stages

FIGURE, STEM = "Fig. 9", "fig09"
TITLE = "n against Vickers hardness"
CLAIM = (
    "n grows with hardness: shear-thickening (n > 1) above about 90 HV, Newtonian near 90 HV, and "
    "n < 0.4 for very soft materials (below about 50 HV)."
)
ASSUMES = ""
THRESHOLD_HV = 90.0
"""The paper's hardness (HV) above which n > 1."""


class Fig09Values(eqx.Module):
    """What Fig. 9 measures.

    **Fields:**

    - `materials`, `hardness` (HV), `n`: every Table 1 sphere and PP, with Table 3's n.
    - `slope`, `intercept`: the least-squares line n = intercept + slope·log10(HV).
    - `hv_at_n1`, `hv_at_n04`: the hardness (HV) where that line gives n = 1 and n = 0.4.
    - `exceptions`: the spheres for which "n > 1 exactly when HV > 90" fails.
    """

    materials: tuple[str, ...]
    hardness: tuple[float, ...]
    n: tuple[float, ...]
    slope: float
    intercept: float
    hv_at_n1: float
    hv_at_n04: float
    exceptions: tuple[str, ...]


def measure(stages: Stages) -> Fig09Values:
    """The line through n against log10(HV), and the exceptions to the 90 HV threshold.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig09Values` (floats and numpy arrays, SI units).
    """
    s = stages.setup
    hard = {k: m.hardness_vickers for k, m in s.table1.items()} | {"PP": s.polypropylene.hardness_vickers}
    ns = {k: s.table3[k].n for k in hard}
    slope, intercept = np.polyfit(np.log10(list(hard.values())), np.array(list(ns.values())), 1)
    hv_at = lambda n: float(10 ** ((n - intercept) / slope))  # noqa: E731
    return Fig09Values(
        materials=tuple(hard),
        hardness=tuple(hard.values()),
        n=tuple(ns.values()),
        slope=float(slope),
        intercept=float(intercept),
        hv_at_n1=hv_at(1.0),
        hv_at_n04=hv_at(0.4),
        exceptions=tuple(k for k in hard if (hard[k] > THRESHOLD_HV) != (ns[k] > 1)),
    )


def verdict(values: Fig09Values) -> tuple[str, str]:
    """Agrees if n grows with hardness (positive slope) and n > 1 exactly when HV > 90.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    if values.slope > 0 and not values.exceptions:
        return "agrees", "The trend and thresholds hold."
    if not values.slope > 0:
        return "differs", "n does not grow with hardness: the fitted slope is not positive (see numbers)."
    return "differs", (
        "The trend holds, but the paper's own Table 3 has exceptions to its 90 HV threshold (listed), and "
        "a straight line in log HV puts n = 1 elsewhere."
    )


def check(values: Fig09Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 9 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    by_abbr = dict(zip(values.materials, zip(values.hardness, values.n, strict=True), strict=True))
    exceptions = ", ".join(f"{k} ({by_abbr[k][0]:g} HV, n = {by_abbr[k][1]})" for k in values.exceptions)
    measured = [
        (
            "hardness where the fitted line gives n = 1 / n = 0.4 (HV)",
            f"{values.hv_at_n1:.0f} / {values.hv_at_n04:.0f}",
        ),
        ("slope dn/dlog10(HV)", f"{values.slope:.2f}"),
        ("exceptions to 'n > 1 exactly when HV > 90'", exceptions or "none"),
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig09Values, out: pathlib.Path) -> None:
    """Write `figures/fig09.png` (+ SVG) and `data/fig09.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    hv_line = np.geomspace(40, 1300, 50)
    points = [
        dict(x=hv, y=n, text=k, color="C3" if k in values.exceptions else "k")
        for k, hv, n in zip(values.materials, values.hardness, values.n, strict=True)
    ]
    line = dict(
        x=hv_line,
        y=values.intercept + values.slope * np.log10(hv_line),
        label="least squares in log HV",
        color="0.5",
    )
    spec = dict(
        title="Tables 1 and 3; PP from Section 5.1.2",
        xlabel="Vickers hardness (HV)",
        ylabel="power-law index $n_l$ (-)",
        xscale="log",
        points=points,
        lines=[line],
        hlines=[(0.4, "n = 0.4 (velocity-independent e)"), (1.0, "n = 1 (Newtonian)")],
        vlines=[(THRESHOLD_HV, "90 HV (paper)")],
        legend="lower right",
    )
    panels(
        out / "figures/fig09.png",
        [spec],
        title="Fig. 9: power-law index against hardness",
        note="The paper's own numbers (Table 1 hardness, Table 3 n); red: exceptions to 'n > 1 exactly "
        "when HV > 90'.",
    )
    write_csv(
        out / "data/fig09.csv",
        {"abbr": list(values.materials), "hardness_vickers": list(values.hardness), "n_l": list(values.n)},
        "Fig. 9: Vickers hardness (Table 1; PP from Section 5.1.2) and n (Table 3).",
    )
