"""[`reproduce`][jaxcontact.reproduce]: the stages, then each figure unit in the paper's order
(measure, draw, check), then the reports."""

from collections.abc import Callable
import itertools
import pathlib
import sys
import time

import jax

from ..report import write_reports
from . import fig02, fig05, fig06, fig07, fig08, fig09, fig10, fig11, fig12
from .assumptions import ASSUMPTIONS
from .result import Reproduction, Values
from .stages import make_setup, run_stages

UNITS = (fig02, fig05, fig06, fig07, fig08, fig09, fig10, fig11, fig12)
"""The figure units, in the paper's order. Each has `FIGURE`, `STEM`, `TITLE`, `CLAIM`, `ASSUMES`,
`measure(stages)`, a pure `verdict(values)` and `check(values)`, and `plot(values, out)`."""
STEPS = 6
"""Progress lines: four for the stages, one for the figures, one for the reports."""


def reproduce(out, *, points: int = 120, progress: Callable[[str], None] | None = None) -> Reproduction:
    """Compute every figure of the paper's results (Figs. 2, 5-12) from its tables, write the
    figures (PNG and SVG), their data (CSV) and the reports, and return what was measured.

    Needs float64 enabled (`jax.config.update("jax_enable_x64", True)`): the paper's claims are
    checked to 1e-6 and finer. Raises `RuntimeError` without it.

    **Arguments:**

    - `out`: the output folder. Written: `figures/fig*.png` (+ `.svg`), `data/fig*.csv`,
        `report.md` and `report.html` (self-contained, figures embedded).
    - `points`: velocities per curve (an integer ≥ 8).
    - `progress`: called with a line of text at each stage (default: print to stderr).

    **Returns:**

    A [`Reproduction`][jaxcontact.Reproduction]: one [`Check`][jaxcontact.Check] per figure
    (claim, measured numbers, verdict) and the values behind them, in SI units.
    """
    if not jax.config.jax_enable_x64:
        raise RuntimeError('reproduce needs float64: call jax.config.update("jax_enable_x64", True) first')
    if not isinstance(points, int) or points < 8:
        raise ValueError(f"`points` must be an integer ≥ 8, got {points!r}")
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    start, counter = time.perf_counter(), itertools.count(1)
    out = pathlib.Path(out)

    def step(msg):
        say(f"[{next(counter)}/{STEPS}] {msg} ({time.perf_counter() - start:.0f} s elapsed)")

    stages = run_stages(make_setup(points), step)
    step("measuring the claims and drawing the figures")
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "data").mkdir(parents=True, exist_ok=True)
    checks, values = [], {}
    for unit in UNITS:
        values[unit.STEM] = unit.measure(stages)
        unit.plot(values[unit.STEM], out)
        checks.append(unit.check(values[unit.STEM]))
    step("writing report.md and report.html")
    result = Reproduction(
        checks=checks,
        values=Values(**values, stand_ins=stages.stand_ins),
        assumptions=ASSUMPTIONS,
        out=out,
        seconds=time.perf_counter() - start,
    )
    write_reports(result, stand_in_table(result))
    return result


def stand_in_table(result: Reproduction) -> list[tuple[str, ...]]:
    """The KK/TS stand-ins of a reproduction, as the report lists them.

    **Arguments:**

    - `result`: a [`Reproduction`][jaxcontact.Reproduction].

    **Returns:**

    One row of text per fit: (model, dataset, damping in SI units, converged, RMS of e).
    """
    return result.values.stand_ins.table()
