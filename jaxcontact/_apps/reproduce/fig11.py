"""Fig. 11: overlap, velocity and force against time for SS, BR and LE particle/particle collisions
at `FIG11_V0` (assumed), ours against the KK and TS stand-ins."""

import pathlib

import equinox as eqx
import numpy as np

from ..._util.files import write_csv
from ..figures import panels
from .assumptions import ASSUMED_NOTE, FIG11_V0
from .measures import files, MODEL_STYLE
from .result import Check
from .rows import History
from .stages import Stages

FIGURE, STEM = "Fig. 11", "fig11"
TITLE = "overlap, velocity and force histories for SS, BR and LE, ours against KK and TS"
CLAIM = (
    "The models agree for the nearly elastic SS and part for BR and LE. KK and TS end with an attractive "
    "force that slows the rebound; ours attracts for a shorter time (SS, BR; for lead the durations "
    "are similar), its velocity levels off, and its peak attractive force is much lower."
)
ASSUMES = (
    "Depends on the assumed sphere properties and on the KK/TS stand-ins (the paper's KK/TS "
    "parameters are not given)."
)
MATERIALS = ("SS", "BR", "LE")
SIMILAR_DURATION = ("LE",)
"""The spheres for which the paper calls the attractive phases of the three models similar."""
SIMILAR = 0.3
"""How far (relative) our attractive fraction may differ from KK's and TS's to count as similar."""
PEAK_RATIO = 0.5
"""The largest ratio of our peak attractive force to KK's and TS's that counts as much lower."""


class Fig11Model(eqx.Module):
    """One model's Fig. 11 collision: its `restitution`, `attractive_fraction` of the contact time,
    `max_attractive_force` and `max_repulsive_force` (N), `max_overlap` (m), `velocity_lost` while
    the force attracts (in units of v0), and its `history`."""

    restitution: float
    attractive_fraction: float
    max_attractive_force: float
    max_repulsive_force: float
    max_overlap: float
    velocity_lost: float
    history: History


class Fig11Material(eqx.Module):
    """One sphere of Fig. 11: `abbr`, its Table 2 `name`, and the models `ours`, `kk`, `ts`."""

    abbr: str
    name: str
    ours: Fig11Model
    kk: Fig11Model
    ts: Fig11Model

    def items(self) -> tuple[tuple[str, Fig11Model], ...]:
        """(name, model) pairs in the figures' order: ours, KK, TS."""
        return (("ours", self.ours), ("KK", self.kk), ("TS", self.ts))


class Fig11Values(eqx.Module):
    """What Fig. 11 measures: one `Fig11Material` per entry of `MATERIALS`."""

    materials: tuple[Fig11Material, ...]


def measure(stages: Stages) -> Fig11Values:
    """The attractive phase, peak forces, overlap and lost velocity of each model and sphere.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig11Values` (floats and numpy arrays, SI units).
    """

    def model(name, k):
        r, h = stages.fig11(name, k)
        tc, tr = float(r.contact_time[0]), float(r.repulsive_time[0])
        return Fig11Model(
            restitution=float(r.restitution[0]),
            attractive_fraction=(tc - tr) / tc,
            max_attractive_force=float(max(h.force.max(), 0.0)),
            max_repulsive_force=float(r.max_force[0]),
            max_overlap=float(r.max_overlap[0]),
            velocity_lost=float(r.restitution_no_attraction[0] - r.restitution[0]),
            history=h,
        )

    return Fig11Values(
        tuple(
            Fig11Material(k, stages.setup.table2[k].name, model("ours", k), model("KK", k), model("TS", k))
            for k in MATERIALS
        )
    )


def verdict(values: Fig11Values) -> tuple[str, str]:
    """Agrees if, at every sphere, ours attracts for a shorter part of the contact than KK and TS
    (within `SIMILAR` of them for `SIMILAR_DURATION`), with at most `PEAK_RATIO` of their peak
    attractive force.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    ok = True
    for x in values.materials:
        theirs = (x.kk, x.ts)
        if x.abbr in SIMILAR_DURATION:
            ok &= all(abs(x.ours.attractive_fraction / t.attractive_fraction - 1) < SIMILAR for t in theirs)
        else:
            ok &= all(x.ours.attractive_fraction < t.attractive_fraction for t in theirs)
        ok &= all(x.ours.max_attractive_force <= PEAK_RATIO * t.max_attractive_force for t in theirs)
    if ok:
        return "agrees", (
            "For SS and BR ours has the shortest attractive phase, for lead a similar one (within 30%), and "
            "everywhere at most half the peak attractive force of KK and TS."
        )
    return "differs", (
        "At least one of: a shorter attractive phase (SS, BR), a similar one (LE, within 30%), a "
        "peak attractive force at most half of KK's and TS's, fails (see numbers)."
    )


def check(values: Fig11Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 11 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    rows = (
        ("attractive fraction of contact ours / KK / TS", lambda m: f"{m.attractive_fraction:.3f}"),
        ("peak attractive force ours / KK / TS (N)", lambda m: f"{m.max_attractive_force:.3g}"),
        ("rebound velocity lost while attracting, ours / KK / TS (v/v0)", lambda m: f"{m.velocity_lost:.2e}"),
    )
    measured = [
        (f"{x.abbr}: {what}", " / ".join(show(m) for _, m in x.items()))
        for what, show in rows
        for x in values.materials
    ]
    measured += [
        (
            f"{x.abbr}: max overlap KK/ours, TS/ours",
            f"{x.kk.max_overlap / x.ours.max_overlap:.3f}, {x.ts.max_overlap / x.ours.max_overlap:.3f}",
        )
        for x in values.materials
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig11Values, out: pathlib.Path) -> None:
    """Write `figures/fig11.png` (+ SVG) and `data/fig11.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    rows = (
        ("overlap", "overlap δ (µm)", 1e6),
        ("velocity", "v / v0 (-)", 1 / FIG11_V0),
        ("force", "force F (N)", 1.0),
    )
    # Panels row-major, one column per sphere.
    specs = [
        dict(
            title=f"({'abc'[i]}) {x.name}" if row == 0 else "",
            xlabel="time (µs)",
            ylabel=label,
            lines=[
                dict(x=m.history.t * 1e6, y=getattr(m.history, field) * scale, label=n, **MODEL_STYLE[n])
                for n, m in x.items()
            ],
            hlines=[(0.0, None)] if field != "overlap" else [],
            legend="best" if row == 0 else False,
        )
        for row, (field, label, scale) in enumerate(rows)
        for i, x in enumerate(values.materials)
    ]
    panels(
        out / "figures/fig11.png",
        specs,
        title=f"Fig. 11: overlap, velocity and force against time, particle/particle at v0 = {FIG11_V0} m/s",
        note=ASSUMED_NOTE + " F > 0 is attractive.",
        ncols=3,
    )
    series = [(f"{x.abbr} {n}", m.history) for x in values.materials for n, m in x.items()]
    columns = {"series": [label for label, h in series for _ in range(h.t.size)]}
    for column, field in (
        ("t_s", "t"),
        ("overlap_m", "overlap"),
        ("velocity_m_s", "velocity"),
        ("force_N", "force"),
    ):
        columns[column] = np.concatenate([getattr(h, field) for _, h in series])
    write_csv(
        out / "data/fig11.csv",
        columns,
        "Fig. 11: histories (SI), particle/particle. Assumed sphere properties; KK/TS stand-ins.",
    )
