"""Fig. 12: the repulsive and attractive normal impulses (eqs. 23-24) against v0 for two brass
spheres, ours against the KK and TS stand-ins."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .assumptions import ASSUMED_NOTE
from .measures import files, long_columns, MODEL_STYLE
from .result import Check
from .stages import ModelCurves, Stages

FIGURE, STEM = "Fig. 12", "fig12"
TITLE = "repulsive and attractive impulse against v0, brass particle/particle"
CLAIM = "P_rep is similar for all three models; P_att is much smaller with ours than with KK and TS."
ASSUMES = "Depends on the assumed brass spheres and on the KK/TS stand-ins."
MATERIAL = "BR"
MUCH_SMALLER = 0.5
"""The largest ratio of our attractive impulse to KK's and TS's, at any velocity, that counts as
much smaller."""
SIMILAR = 0.1
"""How far (relative) KK's and TS's repulsive impulse may differ from ours to count as similar."""


class Fig12Values(eqx.Module):
    """What Fig. 12 measures.

    **Fields:**

    - `mass`: m* of the brass contact, in kg; `curves`: the three models' collisions.
    - `identity_residual`: max over every point of |P_rep - P_att - m*·v0·(1 + e)| / (m*·v0).
    - `attractive_kk`, `attractive_ts`: P_att ours / KK's (TS's), (median, max) over the range.
    - `repulsive_kk`, `repulsive_ts`: P_rep KK's (TS's) / ours, (min, max) over the range.
    """

    mass: float
    curves: ModelCurves
    identity_residual: float
    attractive_kk: tuple[float, float]
    attractive_ts: tuple[float, float]
    repulsive_kk: tuple[float, float]
    repulsive_ts: tuple[float, float]


def measure(stages: Stages) -> Fig12Values:
    """The impulse ratios of the brass curves, and the momentum balance they satisfy.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig12Values` (floats and numpy arrays, SI units).
    """
    c = stages.curves(MATERIAL)
    mass = float(stages.setup.pp[MATERIAL].mass)
    identity = max(
        float(
            np.max(
                np.abs(x.impulse_repulsive - x.impulse_attractive - mass * x.v0 * (1 + x.restitution))
                / (mass * x.v0)
            )
        )
        for _, x in c.items()
    )
    attractive = [c.ours.impulse_attractive / t.impulse_attractive for t in (c.kk, c.ts)]
    repulsive = [t.impulse_repulsive / c.ours.impulse_repulsive for t in (c.kk, c.ts)]
    return Fig12Values(
        mass=mass,
        curves=c,
        identity_residual=identity,
        attractive_kk=(float(np.median(attractive[0])), float(np.max(attractive[0]))),
        attractive_ts=(float(np.median(attractive[1])), float(np.max(attractive[1]))),
        repulsive_kk=(float(np.min(repulsive[0])), float(np.max(repulsive[0]))),
        repulsive_ts=(float(np.min(repulsive[1])), float(np.max(repulsive[1]))),
    )


def verdict(values: Fig12Values) -> tuple[str, str]:
    """Agrees if our attractive impulse is under `MUCH_SMALLER` times KK's and TS's at every
    velocity and their repulsive impulses are within `SIMILAR` of ours.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    largest = max(values.attractive_kk[1], values.attractive_ts[1])
    rep_off = max(abs(x - 1) for x in values.repulsive_kk + values.repulsive_ts)
    if not largest < MUCH_SMALLER:  # (NaN included)
        return "differs", (
            "Ours does not have less than half the attractive impulse of KK and TS at every velocity "
            "(see numbers)."
        )
    if rep_off < SIMILAR:
        return "agrees", (
            "Ours has less than half the attractive impulse of KK and TS at every velocity, with "
            "repulsive impulses within 10%."
        )
    return "differs", (
        f"In part. P_att holds: ours is at most {largest:.2g} of KK's and TS's. P_rep differs by up to "
        f"{rep_off:.0%} (our threshold for 'similar' is 10%), at the ends of the range, where the KK/TS "
        "stand-ins, which cannot follow our model's trend, give a different restitution."
    )


def check(values: Fig12Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 12 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        ("P_att ours/KK: median, max", "{:.3g}, {:.3g}".format(*values.attractive_kk)),
        ("P_att ours/TS: median, max", "{:.3g}, {:.3g}".format(*values.attractive_ts)),
        ("P_rep KK/ours: min, max", "{:.4f}, {:.4f}".format(*values.repulsive_kk)),
        ("P_rep TS/ours: min, max", "{:.4f}, {:.4f}".format(*values.repulsive_ts)),
        ("max |P_rep - P_att - m* v0 (1 + e)| / (m* v0), every point", f"{values.identity_residual:.1e}"),
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig12Values, out: pathlib.Path) -> None:
    """Write `figures/fig12.png` (+ SVG) and `data/fig12.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    impulses = (("repulsive", "rep", "impulse_repulsive"), ("attractive", "att", "impulse_attractive"))
    specs = [
        dict(
            title=f"({'ab'[j]}) {word} impulse",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel=f"$P_n^{{{tag}}}$ (N s)",
            lines=[
                dict(x=c.v0, y=getattr(c, field), label=n, **MODEL_STYLE[n]) for n, c in values.curves.items()
            ],
            yscale="log" if field == "impulse_attractive" else "linear",
        )
        for j, (word, tag, field) in enumerate(impulses)
    ]
    panels(
        out / "figures/fig12.png",
        specs,
        title="Fig. 12: normal impulse against v0, two brass spheres",
        note=ASSUMED_NOTE,
    )
    write_csv(
        out / "data/fig12.csv",
        long_columns(values.curves.items(), ("impulse_repulsive", "impulse_attractive", "restitution")),
        "Fig. 12: impulses (N s), brass particle/particle. Assumed sphere properties; KK/TS stand-ins.",
    )
