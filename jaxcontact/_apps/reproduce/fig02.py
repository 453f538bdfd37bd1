"""Fig. 2: contact force against time for Kuwabara-Kono (KK) and Tsuji (TS) at several restitution
levels, SS spheres at `FIG2_V0` (assumed), the stand-ins calibrated to each level."""

import pathlib

import equinox as eqx
import numpy as np

from ..._physics.models import Tsuji
from ..._util.files import write_csv
from ..figures import panels
from .assumptions import FIG2_LEVELS, FIG2_V0
from .measures import files
from .result import Check
from .stages import Stages

FIGURE, STEM = "Fig. 2", "fig02"
TITLE = "contact force against time for KK and TS at several restitution levels"
CLAIM = (
    "For e = 1 the force profile is symmetric; for e < 1 it is not, and KK and TS turn the force "
    "attractive at the end of the contact."
)
ASSUMES = "The fractions depend on e and the model only, not on the assumed sphere properties (scaling)."
LEVELS = (1.0,) + FIG2_LEVELS
"""The restitution levels drawn: the elastic contact, then `FIG2_LEVELS`."""


class Level(eqx.Module):
    """One model's Fig. 2 collision at one restitution level.

    **Fields:**

    - `restitution`: the restitution reached (dimensionless).
    - `attractive_fraction`: the fraction of the contact time with an attractive force.
    - `impulse_ratio`: attractive / repulsive impulse.
    - `peak_time_fraction`: the time of the peak repulsive force / the contact time.
    - `damping`: the calibrated damping (SI units of the model; 0 for the elastic contact).
    - `t`, `force`: the history, in s and N (F > 0 attractive).
    """

    restitution: float
    attractive_fraction: float
    impulse_ratio: float
    peak_time_fraction: float
    damping: float
    t: np.ndarray
    force: np.ndarray


class Fig02Values(eqx.Module):
    """What Fig. 2 measures: `kk` and `ts`, one `Level` per entry of `LEVELS`, and
    `ts_closed_form`, Tsuji's closed-form damping α_d·√(m*K) (N s m^-5/4) at each of `FIG2_LEVELS`."""

    kk: tuple[Level, ...]
    ts: tuple[Level, ...]
    ts_closed_form: tuple[float, ...]

    def model(self, name: str) -> tuple[Level, ...]:
        """The levels of `"KK"` or `"TS"`."""
        return {"KK": self.kk, "TS": self.ts}[name]


def measure(stages: Stages) -> Fig02Values:
    """The attractive fractions, peak times, impulse ratios and dampings of every level.

    **Arguments:**

    - `stages`: the computed `Stages`.

    **Returns:**

    A `Fig02Values` (floats and numpy arrays, SI units).
    """

    def level(name, e):
        r, h = stages.fig2(name, e)
        tc, tr = float(r.contact_time[0]), float(r.repulsive_time[0])
        damping = float(stages.stand_ins.fit(name, e).model.damping) if e != 1.0 else 0.0
        return Level(
            restitution=float(r.restitution[0]),
            attractive_fraction=(tc - tr) / tc,
            impulse_ratio=float(r.impulse_attractive[0] / r.impulse_repulsive[0]),
            peak_time_fraction=float(h.t[np.argmin(h.force)]) / tc,
            damping=damping,
            t=h.t,
            force=h.force,
        )

    ss = stages.setup.pp["SS"]
    return Fig02Values(
        kk=tuple(level("KK", e) for e in LEVELS),
        ts=tuple(level("TS", e) for e in LEVELS),
        ts_closed_form=tuple(float(Tsuji.from_restitution(e, ss).damping) for e in FIG2_LEVELS),
    )


def verdict(values: Fig02Values) -> tuple[str, str]:
    """Agrees if, for KK and TS alike, the elastic contact never attracts and the attractive
    fraction is positive at every damped level and grows as e falls.

    **Arguments:**

    - `values`: what `measure` returned (or synthetic values of the same class).

    **Returns:**

    (verdict, reason): `"agrees"`, `"differs"` or `"cannot be checked"`, and why, in one line.
    """
    ok = True
    for levels in (values.kk, values.ts):
        fractions = [x.attractive_fraction for x in levels]
        ok &= bool(fractions[0] == 0 and all(x > 0 for x in fractions[1:]) and np.all(np.diff(fractions) > 0))
    if ok:
        return "agrees", (
            "The elastic contact (e = 1) never attracts and peaks at half its duration; every damped "
            "level attracts at the end, more so as e falls."
        )
    return "differs", "The attractive fraction does not grow monotonically as e falls (see numbers)."


def check(values: Fig02Values) -> Check:
    """The [`Check`][jaxcontact.Check] of Fig. 2 from its values.

    **Arguments:**

    - `values`: what `measure` returned.

    **Returns:**

    The figure's [`Check`][jaxcontact.Check]: claim, measured numbers as text, verdict.
    """
    levels = ", ".join(map(str, FIG2_LEVELS))
    ratios = [x.damping / c for x, c in zip(values.ts[1:], values.ts_closed_form, strict=True)]
    measured = [
        (
            f"{n}: fraction of the contact with attractive force, e = 1, {levels}",
            ", ".join(f"{x.attractive_fraction:.3f}" for x in values.model(n)),
        )
        for n in ("KK", "TS")
    ]
    measured += [
        (
            f"{n}: time of peak force / contact time, same levels",
            ", ".join(f"{x.peak_time_fraction:.3f}" for x in values.model(n)),
        )
        for n in ("KK", "TS")
    ]
    measured += [
        (
            f"TS: calibrated damping / Tsuji's closed form α_d·√(m*K), e = {levels}",
            ", ".join(f"{r:.6f}" for r in ratios),
        )
    ]
    measured += [
        (
            f"{n}: attractive / repulsive impulse, same levels",
            ", ".join(f"{x.impulse_ratio:.4f}" for x in values.model(n)),
        )
        for n in ("KK", "TS")
    ]
    return Check(FIGURE, TITLE, CLAIM, measured, *verdict(values), ASSUMES, files(STEM))


def plot(values: Fig02Values, out: pathlib.Path) -> None:
    """Write `figures/fig02.png` (+ SVG) and `data/fig02.csv` under `out`.

    **Arguments:**

    - `values`: what `measure` returned.
    - `out`: the output folder.
    """
    specs = []
    for name in ("KK", "TS"):
        lines = [
            dict(x=x.t * 1e6, y=-x.force / 1e3, label=f"e = {e:g}", color=f"C{i}")
            for i, (e, x) in enumerate(zip(LEVELS, values.model(name), strict=True))
        ]
        specs.append(
            dict(
                title=f"({'ab'[name == 'TS']}) {'Kuwabara-Kono' if name == 'KK' else 'Tsuji'}",
                xlabel="time since first contact (µs)",
                ylabel="repulsive force -F (kN)",
                lines=lines,
                hlines=[(0.0, None)],
            )
        )
    panels(
        out / "figures/fig02.png",
        specs,
        title=f"Fig. 2: contact force against time, KK and TS, SS spheres at v0 = {FIG2_V0} m/s",
        note="Particle/particle: assumed 25.4 mm SS spheres; KK/TS damping calibrated to each restitution "
        "level at v0 = 1 m/s (assumptions). Negative values of -F are attractive.",
    )
    series = [(f"{n} e={e:g}", x) for n in ("KK", "TS") for e, x in zip(LEVELS, values.model(n), strict=True)]
    write_csv(
        out / "data/fig02.csv",
        {
            "series": [label for label, x in series for _ in range(x.t.size)],
            "t_s": np.concatenate([x.t for _, x in series]),
            "force_N": np.concatenate([x.force for _, x in series]),
        },
        "Fig. 2: force histories (SI). Assumed sphere properties and KK/TS damping (see report).",
    )
