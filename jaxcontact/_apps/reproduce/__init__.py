"""Reproduce the paper: the computations behind Figs. 2 and 5-12 of Alizadeh, Bertrand & Chaouki
(2013), the claim each figure makes, the numbers we measure that test it, and a verdict.

`jaxcontact reproduce` calls [`reproduce`][jaxcontact.reproduce]; `report.py` renders the result
as Markdown and HTML. The modules:

- `assumptions`: what stands in for what the paper does not give.
- `rows`: many collisions of any models in one vmapped call (the general `PowerLaw` family).
- `stages`: the materials, contacts and grids, the KK/TS stand-in calibrations and the two
    batched solve stages, padded to one size so that they share one compilation.
- `fig02` ... `fig12`: one unit per figure: its claim, `measure`, a pure `verdict`, `check` and
    `plot`.
- `result`: [`Check`][jaxcontact.Check], [`Reproduction`][jaxcontact.Reproduction] and the
    per-figure `Values`.
- `run`: [`reproduce`][jaxcontact.reproduce], a loop over the figure units.
"""

from .assumptions import ASSUMPTIONS as ASSUMPTIONS, reproduction_assumptions as reproduction_assumptions
from .result import Check as Check, Reproduction as Reproduction, Values as Values
from .run import reproduce as reproduce, stand_in_table as stand_in_table, UNITS as UNITS
