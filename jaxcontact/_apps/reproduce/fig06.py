"""Fig. 6: collision time against v0, particle/particle, SS, BR and Al: the repulsive time and the
time until δ = 0, ours against the KK and TS stand-ins."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .assumptions import ASSUMED_NOTE
from .measures import files, long_columns, MODEL_STYLE, trend, word
from .result import Check
from .stages import ModelCurves, Stages

FIGURE, STEM = "Fig. 6", "fig06"
TITLE = "collision time against v0, particle/particle, SS, BR and Al"
CLAIM = (
    "Collision time falls with v0; counted while the force is repulsive, KK and TS give shorter "
    "times than ours (their attractive phase is longer); counted until δ = 0, all three agree."
)
ASSUMES = (
    "Absolute times scale with the assumed sphere size and constants; the ratios depend on them only "
    "through the dimensionless damping."
)
MATERIALS = ("SS", "BR", "Al")
CONTACT_TIME_TOLERANCE = 0.1
"""How far (relative) the mean times until δ = 0 may differ from ours to count as agreeing."""


class Fig06Material(eqx.Module):
    """One sphere of Fig. 6: the mean over the range of each model's time / ours (dimensionless),
    `kk_repulsive_time`, `ts_repulsive_time` (while the force is repulsive) and `kk_contact_time`,
    `ts_contact_time` (until δ = 0); `trend_repulsive_time`, the sign of the slope of our repulsive
    time against v0; and the `curves`, with the sphere's `abbr` and Table 2 `name`."""

    abbr: str
    name: str
    kk_repulsive_time: float
    ts_repulsive_time: float
    kk_contact_time: float
    ts_contact_time: float
    trend_repulsive_time: float
    curves: ModelCurves


class Fig06Values(eqx.Module):
    """What Fig. 6 measures: one `Fig06Material` per entry of `MATERIALS`."""

    materials: tuple[Fig06Material, ...]


def measure(stages: Stages) -> Fig06Values:
    """The mean time ratios and our repulsive time's trend, per sphere.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig06Values` (floats and numpy arrays, SI units).
    """
    entries = []
    for k in MATERIALS:
        c = stages.curves(k)
        ratio = lambda theirs, field, c=c: float(np.mean(getattr(theirs, field) / getattr(c.ours, field)))
        entries.append(
            Fig06Material(
                abbr=k,
                name=stages.setup.table2[k].name,
                kk_repulsive_time=ratio(c.kk, "repulsive_time"),
                ts_repulsive_time=ratio(c.ts, "repulsive_time"),
                kk_contact_time=ratio(c.kk, "contact_time"),
                ts_contact_time=ratio(c.ts, "contact_time"),
                trend_repulsive_time=trend(c.ours.v0, c.ours.repulsive_time),
                curves=c,
            )
        )
    return Fig06Values(tuple(entries))


def verdict(values: Fig06Values) -> tuple[str, str]:
    """Agrees if, at every sphere, our repulsive time falls with v0, KK's and TS's are shorter on
    average, and the mean times until δ = 0 are within `CONTACT_TIME_TOLERANCE` of ours.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    ok = True
    for x in values.materials:
        ok &= x.kk_repulsive_time < 1 and x.ts_repulsive_time < 1 and x.trend_repulsive_time < 0
        ok &= all(abs(r - 1) < CONTACT_TIME_TOLERANCE for r in (x.kk_contact_time, x.ts_contact_time))
    if ok:
        return "agrees", (
            "KK and TS end the repulsive phase earlier than ours at every material, and the times until "
            "δ = 0 agree within 10%."
        )
    return "differs", (
        "At least one ratio is on the wrong side of 1, or contact times differ by more than 10% "
        "(see numbers)."
    )


def check(values: Fig06Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 6 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        (
            f"{x.abbr}: mean repulsive-time ratio KK/ours, TS/ours; contact-time ratio KK/ours, TS/ours",
            f"{x.kk_repulsive_time:.3f}, {x.ts_repulsive_time:.3f}; "
            f"{x.kk_contact_time:.3f}, {x.ts_contact_time:.3f}",
        )
        for x in values.materials
    ]
    measured.append(
        (
            "trend of our repulsive time",
            ", ".join(f"{x.abbr}: {word(x.trend_repulsive_time)}" for x in values.materials),
        )
    )
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig06Values, out: pathlib.Path) -> None:
    """Write `figures/fig06.png` (+ SVG) and `data/fig06.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    specs = []
    for i, x in enumerate(values.materials):
        lines = []
        for name, c in x.curves.items():
            style = MODEL_STYLE[name]
            lines.append(dict(x=c.v0, y=c.repulsive_time * 1e6, label=f"{name}: repulsive", **style))
            lines.append(
                dict(
                    x=c.v0,
                    y=c.contact_time * 1e6,
                    label=f"{name}: until δ = 0",
                    lw=0.8,
                    alpha=0.7,
                    marker=".",
                    ms=2,
                    **{k: v for k, v in style.items() if k != "ls"},
                )
            )
        specs.append(
            dict(
                title=f"({'abc'[i]}) {x.name}",
                xlabel="impact velocity $v_0$ (m/s)",
                ylabel="collision time (µs)",
                lines=lines,
            )
        )
    panels(
        out / "figures/fig06.png",
        specs,
        title="Fig. 6: collision time against v0, particle/particle: repulsive time (lines) and time "
        "until δ = 0 (dots)",
        note=ASSUMED_NOTE,
    )
    write_csv(
        out / "data/fig06.csv",
        long_columns(
            [(f"{x.abbr} {n}", c) for x in values.materials for n, c in x.curves.items()],
            ("repulsive_time", "contact_time"),
        ),
        "Fig. 6: collision times (s), particle/particle. Assumed sphere properties; KK/TS stand-ins.",
    )
