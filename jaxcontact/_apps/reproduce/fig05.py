"""Fig. 5: restitution against v0, particle/particle, SS, BR and LE: ours (Table 2) against the
KK and TS stand-ins."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .assumptions import ASSUMED_NOTE
from .measures import files, long_columns, MODEL_STYLE, trend, word
from .result import Check
from .stages import ModelCurves, Stages

FIGURE, STEM = "Fig. 5", "fig05"
TITLE = "restitution against v0, particle/particle, SS, BR and LE"
CLAIM = (
    "Our model (Table 2) follows the measured restitution; TS fails to predict its trend and KK fits "
    "less well."
)
ASSUMES = (
    "Absolute restitution levels depend on the assumed sphere properties; TS's flatness and the "
    "trend signs do not."
)
MATERIALS = ("SS", "BR", "LE")


class Fig05Material(eqx.Module):
    """One sphere of Fig. 5.

    **Fields:**

    - `abbr`, `name`, `mu` (N m⁻¹ (m/s)^-n), `n`: the sphere and its Table 2 row.
    - `trend_ours`: the sign of de/dv0 of our curve (+1, -1, 0, NaN if not monotone).
    - `ts_spread`: max - min of TS's restitution over the range.
    - `kk_rms`, `ts_rms`: RMS of (KK - ours) and (TS - ours) restitution.
    - `kk_damping` (N s m^-3/2), `ts_damping` (N s m^-5/4): the stand-ins.
    - `curves`: the three curves.
    """

    abbr: str
    name: str
    mu: float
    n: float
    trend_ours: float
    ts_spread: float
    kk_rms: float
    ts_rms: float
    kk_damping: float
    ts_damping: float
    curves: ModelCurves


class Fig05Values(eqx.Module):
    """What Fig. 5 measures: one `Fig05Material` per entry of `MATERIALS`."""

    materials: tuple[Fig05Material, ...]


def measure(stages: Stages) -> Fig05Values:
    """Our curve's trend and the stand-ins' spread and misfit, per sphere.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig05Values` (floats and numpy arrays, SI units).
    """
    entries = []
    for k in MATERIALS:
        c, row = stages.curves(k), stages.setup.table2[k]
        ours = c.ours.restitution
        entries.append(
            Fig05Material(
                abbr=k,
                name=row.name,
                mu=row.mu,
                n=row.n,
                trend_ours=trend(c.ours.v0, ours),
                ts_spread=float(np.ptp(c.ts.restitution)),
                kk_rms=float(np.sqrt(np.mean((c.kk.restitution - ours) ** 2))),
                ts_rms=float(np.sqrt(np.mean((c.ts.restitution - ours) ** 2))),
                kk_damping=float(stages.stand_ins.fit("KK", k).model.damping),
                ts_damping=float(stages.stand_ins.fit("TS", k).model.damping),
                curves=c,
            )
        )
    return Fig05Values(tuple(entries))


def verdict(values: Fig05Values) -> tuple[str, str]:
    """Cannot be checked, whatever the values: the paper prints neither its measured points nor its
    KK/TS parameters.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    return "cannot be checked", (
        "The experimental points are not in the paper, nor are its KK/TS parameters. What can be checked "
        "holds: TS's restitution is independent of v0 (spread at solver accuracy), so it cannot follow a "
        "trend; the KK stand-in, the best KK fit to our curve, deviates from it by the RMS shown."
    )


def check(values: Fig05Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 5 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    measured = [
        (
            f"{x.abbr}: trend of ours / TS spread over the range / RMS(KK - ours) / RMS(TS - ours)",
            f"{word(x.trend_ours)} / {x.ts_spread:.1e} / {x.kk_rms:.4f} / {x.ts_rms:.4f}",
        )
        for x in values.materials
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig05Values, out: pathlib.Path) -> None:
    """Write `figures/fig05.png` (+ SVG) and `data/fig05.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    specs = [
        dict(
            title=f"({'abc'[i]}) {x.name}: mu = {x.mu:.3g}, n = {x.n}",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel="coefficient of restitution $e$ (-)",
            lines=[
                dict(x=c.v0, y=c.restitution, label=name, **MODEL_STYLE[name]) for name, c in x.curves.items()
            ],
        )
        for i, x in enumerate(values.materials)
    ]
    panels(
        out / "figures/fig05.png",
        specs,
        title="Fig. 5: restitution against v0, particle/particle (ours: Table 2; KK, TS: stand-ins)",
        note=ASSUMED_NOTE
        + " The paper's experimental points (Stevens & Hrenya 2005; Goldsmith 1960) are not in "
        "the paper and are not shown.",
    )
    write_csv(
        out / "data/fig05.csv",
        long_columns(
            [(f"{x.abbr} {n}", c) for x in values.materials for n, c in x.curves.items()], ("restitution",)
        ),
        "Fig. 5: restitution, particle/particle. Assumed sphere properties; KK/TS are calibrated stand-ins.",
    )
