"""Materials: the elastic and geometric properties of spheres and plates (the paper's Table 1, and the
labelled assumptions of `data/assumed_properties.csv`)."""

import functools as ft
import math

import equinox as eqx
from jaxtyping import ArrayLike

from .._util.files import read_table
from .._util.lookup import Lookup
from .._util.validation import check_positive, check_range


class Material(eqx.Module):
    """The elastic and geometric properties of one sphere, or of a flat wall.

    A PyTree: `jax.vmap` and `jax.grad` work over its numeric fields. `name` and
    `hardness_vickers` are static metadata.
    """

    youngs_modulus: ArrayLike
    poisson_ratio: ArrayLike
    density: ArrayLike
    radius: ArrayLike
    name: str = eqx.field(static=True, default="")
    hardness_vickers: float | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        check_positive("youngs_modulus", self.youngs_modulus)
        check_range("poisson_ratio", self.poisson_ratio, -1.0, 0.5, closed_high=False)
        check_positive("density", self.density)
        check_positive("radius", self.radius)

    @property
    def mass(self):
        """The sphere's mass ρ·4/3·π·R³, in kg."""
        return self.density * (4.0 / 3.0) * math.pi * self.radius**3


Material.__init__.__doc__ = """**Arguments:**

- `youngs_modulus`: Young's modulus E, in Pa.
- `poisson_ratio`: Poisson's ratio ν, dimensionless, in (-1, 0.5).
- `density`: density ρ, in kg/m³.
- `radius`: sphere radius R, in m. (Ignored when the material is used as a wall.)
- `name`: a label for printing and plots.
- `hardness_vickers`: Vickers hardness, in HV, where known (metadata only).

Non-positive or non-finite values raise `ValueError` when they are concrete (they are not
checked under a `jit` trace).
"""


def float_or_none(text: str) -> float | None:
    return float(text) if text.strip() else None


def _material(row: dict[str, str]) -> Material:
    """A row of `table1_materials.csv` (or of a file with its columns) as a Material, in SI units."""
    return Material(
        youngs_modulus=float(row["youngs_modulus_Pa"]),
        poisson_ratio=float(row["poisson_ratio"]),
        density=float(row["density_kg_m3"]),
        radius=float(row["diameter_mm"]) / 2000.0,
        name=row["abbr"],
        hardness_vickers=float_or_none(row["hardness_vickers"]),
    )


@ft.cache
def _table1() -> tuple[Material, ...]:
    return tuple(_material(row) for row in read_table("table1_materials.csv"))


def materials() -> Lookup[Material]:
    """The spheres of the paper's Table 1, by abbreviation.

    **Returns:**

    A dict from abbreviation (`"SS"`, `"LCS"`, `"BR"`, `"CS"`, `"Ti"`, `"Al"`, `"GB"`, `"NY"`,
    `"AC"`, `"DE"`, `"CE"`) to a [`Material`][] with E in Pa, ρ in kg/m³ and R in m (half the
    tabulated diameter). `"SS"` is also the stainless steel 304 plate of the particle/wall experiments.
    Source: Alizadeh, Bertrand & Chaouki, Powder Technology 237 (2013), Table 1 (supplier data).
    """
    return Lookup(((m.name, m) for m in _table1()), what="material")


def material(abbr: str) -> Material:
    """One Table 1 material by abbreviation; an unknown one raises `ValueError` listing the known ones."""
    table = materials()
    if abbr not in table:
        raise ValueError(f"unknown material {abbr!r}; Table 1 has {', '.join(table)}")
    return table[abbr]


@ft.cache
def _assumed() -> tuple[tuple[Material, str, str], ...]:
    return tuple(
        (_material(row), row["name"], row["used_for"]) for row in read_table("assumed_properties.csv")
    )


def assumed_materials(used_for: str = "particle/particle") -> Lookup[Material]:
    """Sphere properties the paper does **not** give, as labelled assumptions (`data/assumed_properties.csv`).

    **Arguments:**

    - `used_for`: `"particle/particle"` for the Table 2 spheres (SS, BR, LE, Al, MR, ChS: assumed
        1-inch spheres with Table 1 or handbook constants), or `"particle/wall"` for polypropylene
        (PP: the paper's 4 mm and 48 HV, handbook elastic constants and density).

    **Returns:**

    A dict from abbreviation to [`Material`][] (E in Pa, ρ in kg/m³, R in m). Every value is an
    assumption: label results that depend on it as such.
    """
    rows = [m for m, _, use in _assumed() if use == used_for]
    if not rows:
        uses = sorted({use for _, _, use in _assumed()})
        raise ValueError(f"`used_for` must be one of {uses}, got {used_for!r}")
    return Lookup(((m.name, m) for m in rows), what=f"assumed {used_for} material")


def assumption_notes() -> dict[str, str]:
    """Abbreviation -> a one-line description of each assumed material, for printing."""
    return {f"{m.name} ({use})": name for m, name, use in _assumed()}
