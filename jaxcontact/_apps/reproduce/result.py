"""What [`reproduce`][jaxcontact.reproduce] returns: one [`Check`][jaxcontact.Check] per figure and
the measured values behind them."""

import dataclasses
import pathlib

import equinox as eqx


@dataclasses.dataclass
class Check:
    """One figure of the paper: its claim, what we measured, and our verdict.

    **Fields:**

    - `figure`: e.g. `"Fig. 7"`; `title`: what it shows.
    - `claim`: the paper's claim, in one line.
    - `measured`: (what, value) pairs, values as text with units.
    - `verdict`: `"agrees"`, `"differs"` or `"cannot be checked"`; `why`: the reason, in one line.
    - `assumptions`: which conclusions depend on the assumptions
        ([`reproduction_assumptions`][jaxcontact.reproduction_assumptions]; empty if none).
    - `files`: the figure's PNG and data CSV, relative to the output folder.
    """

    figure: str
    title: str
    claim: str
    measured: list[tuple[str, str]]
    verdict: str
    why: str
    assumptions: str
    files: list[str]


class Values(eqx.Module):
    """The measured numbers behind the checks (floats and numpy arrays, SI units), one module per
    figure: `fig02`, `fig05`, ..., `fig12` (each figure unit's values, e.g. `Fig07Values`), and
    `stand_ins`, the calibrated KK/TS stand-ins (a `StandIns`, whose `kk` and `ts` are batched
    [`Calibration`][jaxcontact.Calibration]s)."""

    fig02: eqx.Module
    fig05: eqx.Module
    fig06: eqx.Module
    fig07: eqx.Module
    fig08: eqx.Module
    fig09: eqx.Module
    fig10: eqx.Module
    fig11: eqx.Module
    fig12: eqx.Module
    stand_ins: eqx.Module

    def figure(self, name: str) -> eqx.Module:
        """The values of the figure `name`, as in [`Check`][jaxcontact.Check]`.figure` (`"Fig. 7"`)."""
        number = name.removeprefix("Fig.").strip()
        if not number.isdigit() or not hasattr(self, f"fig{int(number):02d}"):
            raise KeyError(f"no values for {name!r}; figures: Fig. 2, Fig. 5 ... Fig. 12")
        return getattr(self, f"fig{int(number):02d}")


@dataclasses.dataclass
class Reproduction:
    """The result of [`reproduce`][jaxcontact.reproduce].

    **Fields:**

    - `checks`: one [`Check`][jaxcontact.Check] per figure, in the paper's order.
    - `values`: the measured numbers behind the checks, one module per figure (floats and numpy
        arrays, SI units), for tests and further analysis: `values.fig07`, or
        `values.figure("Fig. 7")`; `values.stand_ins` holds the KK/TS calibrations.
    - `assumptions`: [`reproduction_assumptions`][jaxcontact.reproduction_assumptions]`()`.
    - `out`: the output folder; `seconds`: the wall time taken, in s.
    """

    checks: list[Check]
    values: Values
    assumptions: tuple[str, ...]
    out: pathlib.Path
    seconds: float
