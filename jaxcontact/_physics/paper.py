"""The paper's fitted parameters of the non-Newtonian dashpot: Tables 2 (particle/particle) and 3
(particle/wall) of Alizadeh, Bertrand & Chaouki (2013)."""

import dataclasses
import functools as ft

from .._util.files import read_table
from .._util.lookup import Lookup
from .materials import float_or_none
from .models import NonNewtonianDashpot


@dataclasses.dataclass(frozen=True)
class TableParameters:
    """One row of the paper's Table 2 or 3: fitted parameters of the non-Newtonian dashpot.

    **Fields:**

    - `abbr`, `name`: the material.
    - `mu`: μ, in N m⁻¹ (m/s)^-n.
    - `n`: the power-law index n_l, dimensionless.
    - `v_min`, `v_max`: the velocity range of the data it was fitted to, in m/s (`None` where the
      paper gives none).
    - `source`: which table of the paper.
    """

    abbr: str
    name: str
    mu: float
    n: float
    v_min: float | None
    v_max: float | None
    source: str

    def model(self):
        """This row as a [`NonNewtonianDashpot`][]."""
        return NonNewtonianDashpot(mu=self.mu, n=self.n)


@ft.cache
def _parameters(file: str, source: str) -> tuple[TableParameters, ...]:
    return tuple(
        TableParameters(
            abbr=row["abbr"],
            name=row.get("name", row["abbr"]),
            mu=float(row["mu"]),
            n=float(row["n_l"]),
            v_min=float_or_none(row["v_min_m_s"]),
            v_max=float_or_none(row["v_max_m_s"]),
            source=source,
        )
        for row in read_table(file)
    )


def particle_wall_parameters() -> Lookup[TableParameters]:
    """The paper's Table 3, by abbreviation: μ and n for each Table 1 sphere on the SS 304 plate.

    Includes `"PP"` (polypropylene, Section 5.1.2), whose elastic constants the paper does not give.
    μ is in N m⁻¹ (m/s)^-n; velocities in m/s.
    """
    return Lookup(
        ((p.abbr, p) for p in _parameters("table3_particle_wall.csv", "Table 3")), what="Table 3 row"
    )


def particle_particle_parameters() -> Lookup[TableParameters]:
    """The paper's Table 2, by abbreviation: μ and n for collisions of two identical spheres.

    The sizes and elastic constants of these spheres are **not** in the paper: whatever is used for
    them is an assumption. μ is in N m⁻¹ (m/s)^-n; velocities in m/s.
    """
    return Lookup(
        ((p.abbr, p) for p in _parameters("table2_particle_particle.csv", "Table 2")), what="Table 2 row"
    )
