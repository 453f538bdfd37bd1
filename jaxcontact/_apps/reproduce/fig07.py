"""Fig. 7: restitution against v0 (0.8-2.6 m/s) for the eleven Table 1 spheres on the SS 304 plate,
generated from Table 3."""

import pathlib

import equinox as eqx

from ..._util.files import write_csv
from ..figures import METALS, panels
from .measures import files, long_columns, trend, word
from .result import Check
from .rows import Series
from .stages import Stages

FIGURE, STEM = "Fig. 7", "fig07"
TITLE = "restitution against v0 (0.8-2.6 m/s) for the eleven Table 1 spheres on the SS plate"
CLAIM = "Restitution decreases with impact velocity for every sphere, metallic and non-metallic."
ASSUMES = ""


class Fig07Material(eqx.Module):
    """One Table 1 sphere on the plate: `abbr`, its Table 3 `mu` (N m⁻¹ (m/s)^-n) and `n`, the
    `trend` of its restitution against v0 (+1, -1, 0, NaN if not monotone), `e_low` and `e_high`
    at the ends of the range, and its `curve`."""

    abbr: str
    mu: float
    n: float
    trend: float
    e_low: float
    e_high: float
    curve: Series


class Fig07Values(eqx.Module):
    """What Fig. 7 measures: one `Fig07Material` per Table 1 sphere, in Table 1's order."""

    materials: tuple[Fig07Material, ...]


def measure(stages: Stages) -> Fig07Values:
    """Each Table 1 sphere's trend and end values.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig07Values` (floats and numpy arrays, SI units).
    """
    entries = []
    for k in stages.setup.table1:
        c, row = stages.wall(k), stages.setup.table3[k]
        e = c.restitution
        entries.append(
            Fig07Material(
                abbr=k,
                mu=row.mu,
                n=row.n,
                trend=trend(c.v0, e),
                e_low=float(e[0]),
                e_high=float(e[-1]),
                curve=c,
            )
        )
    return Fig07Values(tuple(entries))


def verdict(values: Fig07Values) -> tuple[str, str]:
    """Agrees if every sphere's restitution falls monotonically with v0.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    if all(x.trend == -1 for x in values.materials):
        return "agrees", "Every curve falls monotonically (all Table 3 n exceed 0.4)."
    return "differs", "Some curves do not fall monotonically (see numbers)."


def check(values: Fig07Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 7 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        (x.abbr, f"e(0.8) = {x.e_low:.4f}, e(2.6) = {x.e_high:.4f}, {word(x.trend)}")
        for x in values.materials
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig07Values, out: pathlib.Path) -> None:
    """Write `figures/fig07.png` (+ SVG) and `data/fig07.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    by_abbr = {x.abbr: x for x in values.materials}
    groups = (
        ("metallic spheres", [by_abbr[k] for k in METALS]),
        ("non-metallic spheres", [x for x in values.materials if x.abbr not in METALS]),
    )
    specs = [
        dict(
            title=f"({'ab'[i]}) {label}",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel="coefficient of restitution $e$ (-)",
            lines=[
                dict(x=x.curve.v0, y=x.curve.restitution, label=f"{x.abbr} (mu={x.mu:.3g}, n={x.n})")
                for x in group
            ],
            legend="lower left",
        )
        for i, (label, group) in enumerate(groups)
    ]
    panels(
        out / "figures/fig07.png",
        specs,
        title="Fig. 7: restitution against v0 on the SS 304 plate, generated from Table 3",
        note="Table 1 spheres and plate (the paper's values); curves computed from Table 3's fitted (mu, n). "
        "The paper's drop-test points are not in the paper and are not shown.",
    )
    write_csv(
        out / "data/fig07.csv",
        long_columns(
            [(x.abbr, x.curve) for x in values.materials], ("restitution", "contact_time", "repulsive_time")
        ),
        "Fig. 7: restitution on the SS 304 plate, generated from Table 3 (not measurements).",
    )
