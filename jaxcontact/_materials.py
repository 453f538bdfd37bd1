"""Materials (sphere and plate properties) and the paper's parameter tables, loaded from `data/`."""

import csv
import dataclasses
import functools as ft
import importlib.resources
import math
import pathlib

import equinox as eqx
from jaxtyping import ArrayLike

from ._validation import check_positive, check_range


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


def _data_file(name: str):
    """Find a bundled CSV: inside the installed package, else in the source tree's `data/`."""
    packaged = importlib.resources.files("jaxcontact").joinpath("data", name)
    if packaged.is_file():
        return packaged
    source = pathlib.Path(__file__).resolve().parent.parent / "data" / name
    if source.is_file():
        return source
    raise FileNotFoundError(f"jaxcontact's bundled data file {name!r} is missing from the installation")


def _read_table(name: str) -> list[dict[str, str]]:
    with _data_file(name).open("r", encoding="utf-8") as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))


def _float_or_none(text: str) -> float | None:
    return float(text) if text.strip() else None


def _material(row: dict[str, str]) -> Material:
    """A row of `table1_materials.csv` (or of a file with its columns) as a Material, in SI units."""
    return Material(
        youngs_modulus=float(row["youngs_modulus_Pa"]),
        poisson_ratio=float(row["poisson_ratio"]),
        density=float(row["density_kg_m3"]),
        radius=float(row["diameter_mm"]) / 2000.0,
        name=row["abbr"],
        hardness_vickers=_float_or_none(row["hardness_vickers"]),
    )


@ft.cache
def _table1() -> tuple[Material, ...]:
    return tuple(_material(row) for row in _read_table("table1_materials.csv"))


def materials() -> dict[str, Material]:
    """The spheres of the paper's Table 1, by abbreviation.

    **Returns:**

    A dict from abbreviation (`"SS"`, `"LCS"`, `"BR"`, `"CS"`, `"Ti"`, `"Al"`, `"GB"`, `"NY"`,
    `"AC"`, `"DE"`, `"CE"`) to a [`Material`][] with E in Pa, ρ in kg/m³ and R in m (half the
    tabulated diameter). `"SS"` is also the stainless steel 304 plate of the particle/wall experiments.
    Source: Alizadeh, Bertrand & Chaouki, Powder Technology 237 (2013), Table 1 (supplier data).
    """
    return {m.name: m for m in _table1()}


def material(abbr: str) -> Material:
    """One Table 1 material by abbreviation; an unknown one raises `ValueError` listing the known ones."""
    table = materials()
    if abbr not in table:
        raise ValueError(f"unknown material {abbr!r}; Table 1 has {', '.join(table)}")
    return table[abbr]


@ft.cache
def _assumed() -> tuple[tuple[Material, str, str], ...]:
    return tuple(
        (_material(row), row["name"], row["used_for"]) for row in _read_table("assumed_properties.csv")
    )


def assumed_materials(used_for: str = "particle/particle") -> dict[str, Material]:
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
    return {m.name: m for m in rows}


def assumption_notes() -> dict[str, str]:
    """Abbreviation -> a one-line description of each assumed material, for printing."""
    return {f"{m.name} ({use})": name for m, name, use in _assumed()}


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
        from ._models import NonNewtonianDashpot

        return NonNewtonianDashpot(mu=self.mu, n=self.n)


@ft.cache
def _parameters(file: str, source: str) -> tuple[TableParameters, ...]:
    return tuple(
        TableParameters(
            abbr=row["abbr"],
            name=row.get("name", row["abbr"]),
            mu=float(row["mu"]),
            n=float(row["n_l"]),
            v_min=_float_or_none(row["v_min_m_s"]),
            v_max=_float_or_none(row["v_max_m_s"]),
            source=source,
        )
        for row in _read_table(file)
    )


def particle_wall_parameters() -> dict[str, TableParameters]:
    """The paper's Table 3, by abbreviation: μ and n for each Table 1 sphere on the SS 304 plate.

    Includes `"PP"` (polypropylene, Section 5.1.2), whose elastic constants the paper does not give.
    μ is in N m⁻¹ (m/s)^-n; velocities in m/s.
    """
    return {p.abbr: p for p in _parameters("table3_particle_wall.csv", "Table 3")}


def particle_particle_parameters() -> dict[str, TableParameters]:
    """The paper's Table 2, by abbreviation: μ and n for collisions of two identical spheres.

    The sizes and elastic constants of these spheres are **not** in the paper: whatever is used for
    them is an assumption. μ is in N m⁻¹ (m/s)^-n; velocities in m/s.
    """
    return {p.abbr: p for p in _parameters("table2_particle_particle.csv", "Table 2")}
