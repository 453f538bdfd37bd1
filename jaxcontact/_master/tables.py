"""Master curves: a model's collision as a smooth function of its one dimensionless group.

Scaled by D = (m*·v0²/K)^(1/(1+α)) and T = D/v0, the contact ODE depends on Λ = C·D^(1+β)·v0^(γ-2)/m*
(and, where γ is free, as for the non-Newtonian dashpot's n, on γ) alone: docs/equations.md,
"Scaling". So restitution, the contact times in units of T, the peak overlap in units of D and the
peak force in units of m*·v0²/D are functions f(log10 Λ, n) for the non-Newtonian dashpot's
exponents, and f(log10 Λ) for each fixed-exponent model (Kuwabara-Kono, Tsuji, Lee-Herrmann, the
linear spring-dashpot). A table serves every model with its exponents, a `PowerLaw` included.

Above a boundary in Λ (rising with n) the collision stops separating: the rebound vanishes, or
takes longer than the ODE path's time budget, or is slower than its resolution. Each table runs
from log10 Λ = -9 up to an upper edge A(n) just below that boundary (on a grid graded towards it),
and records the boundary itself, so that the master path reports a collision beyond it as
captured, as the ODE path does, and refuses one in between. Beyond the boundary, a second table per
model (`RepulsiveTable`) gives the fields of the repulsive phase, which are answers for a captured
collision too, from below the boundary up to log10 Λ = 3.

`build_tables` (in `build.py`) tabulates them with the ODE solve itself and writes
`data/master_tables.npz`. At run time the tables are cubic B-splines with not-a-knot ends (solved
once, in numpy, when the tables are loaded), stored as one cubic per cell along the first axis:
a collision costs one gather of those cubics and a few dozen flops, smooth and differentiable.
"""

import dataclasses
import functools
import json
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float
import numpy as np

from .._physics.models import AbstractForceModel
from .._util.arrays import as_array
from .._util.files import data_file
from .._util.lookup import Lookup
from .splines import basis, cell_polynomials, evaluate, interpolate, not_a_knot

TABLE_FILE = "master_tables.npz"
# Dimensionless fields tabulated: times in T, overlap in D, force in m*·v0²/D. The impulses follow
# from the two restitutions exactly (I_rep = m*v0·(1 + e_rep), I_att = m*v0·(e_rep - e)).
FIELDS = (
    "restitution",
    "restitution_no_attraction",
    "contact_time",
    "repulsive_time",
    "max_overlap",
    "max_force",
)
# The fields of the repulsive phase (up to where the force first turns attractive), tabulated again
# beyond the separation boundary, where the collision is captured: they depend only on the phases
# up to the force's zero, so they are smooth in Λ straight through the boundary.
REPULSIVE_FIELDS = ("restitution_no_attraction", "repulsive_time", "max_overlap", "max_force")
# The first axis: x = ζ - GRADING·ln(-ζ), with ζ = log10 Λ - A(n) < 0 the distance below the
# table's upper edge A (the anchor). Far from A, x ≈ log10 Λ (a uniform grid in log10 Λ); near
# it the grid is graded geometrically, so that where the collision stops separating at A (e and
# the times vanish or grow like powers of the distance), the fields are smooth in x.
GRADING = 0.1
# The second axis (n, where it is one) is uniform in m = ln(n + N_SHIFT): finer at small n, where
# the fields change fastest with n.
N_SHIFT = 0.5


def n_coordinate(n, xp=jnp):
    """m = ln(n + N_SHIFT), the coordinate in which the n grid is uniform."""
    return xp.log(n + N_SHIFT)


def stretch(zeta, xp=jnp):
    """x of ζ < 0 (see `GRADING`)."""
    return zeta - GRADING * xp.log(-zeta)


def unstretch(x, xp=jnp):
    """ζ < 0 of x: the inverse of `stretch`, by Newton from the branch it tends to at either end
    (seven steps reach round-off for every x)."""
    zeta = xp.where(x < 0, x, -xp.exp(-x / GRADING))
    for _ in range(7):
        zeta = xp.minimum(zeta - (stretch(zeta, xp) - x) / (1 - GRADING / zeta), -1e-300)
    return zeta


@dataclasses.dataclass(frozen=True)
class TableSpec:
    """What one table covers.

    **Fields:**

    - `exponents`: (α, β, γ), γ `None` where it is the second axis (the non-Newtonian dashpot's n).
    - `step`: the step of the first axis, x (about log10 Λ far from the upper edge).
    - `low`: the smallest log10 Λ served, at every n.
    - `n_axis`: (lo, hi, step) of the n served, or `None`; the step is in ln(n + 0.5).
    - `cap`: the largest log10 Λ served, where the collision separates beyond it.
    - `gap`: the table serves up to `gap` (in log10 Λ) below its upper edge A(n); above the
        separation boundary (the ODE's, at its defaults) the collision is reported as not
        separated, in between it is refused.
    - `physical_n`: up to this n the boundary is where the rebound vanishes, and the upper edge
        A(n) follows it (the grid is graded towards it).
    - `line`: `(n1, a1, slope)`: from n1 on, the upper edge is the line A = a1 + slope·(n - n1),
        below the boundary (which there is a time or resolution limit of the ODE path, rising
        far faster than the curves of constant e); between `physical_n` and n1 a cubic joins the
        two smoothly. `None` for one-dimensional tables.
    - `edge_cells`: cells tabulated beyond the range served on each side (the not-a-knot spline
        is less accurate in its outermost cells).
    - `repulsive`: the `RepulsiveSpec` of the table of the repulsive
        phase beyond the separation boundary, or `None` (none: the master path refuses there).
    """

    exponents: tuple
    step: float
    low: float = -9.0
    n_axis: tuple | None = None
    cap: float = 7.0
    gap: float = 1e-3
    physical_n: float = 0.0
    line: tuple | None = None
    edge_cells: int = 2
    repulsive: "RepulsiveSpec | None" = None


@dataclasses.dataclass(frozen=True)
class RepulsiveSpec:
    """What one table's repulsive table covers: the four `REPULSIVE_FIELDS` from below the
    separation boundary to far beyond it, where the collision is captured.

    Its first axis is y = (log10 Λ - `low`)/(B(n) - `low`), uniform, served from 0 to 1, with B(n)
    its upper edge: `top` for one-dimensional tables; for two-dimensional ones the smooth minimum
    `top` - ln(1 + exp(`sharpness`·(`top` - L(n))))/`sharpness` of `top` and the line
    L(n) = a1 + slope·(n - n1) of `rise` = (n1, a1, slope), which keeps the table below where the
    ODE solve at small n loses the force's zero (a rebound speed below about 1e-7 of v0).

    **Fields:**

    - `count`: cells of y from 0 to 1.
    - `low`: the smallest log10 Λ (below the separation boundary).
    - `top`: the largest log10 Λ (or its cap, with `rise`).
    - `n_axis`: (lo, hi, step) of the n served, the step in ln(n + 0.5), or `None`.
    - `rise`: (n1, a1, slope), or `None`.
    - `sharpness`: of the smooth minimum.
    - `max_scaled_time`: the solves' time budget (in T): the repulsive phase ends well within it,
        and the attractive phase, which the table does not use, stops there.
    - `edge_cells`: cells tabulated beyond the range served on each side.
    """

    count: int
    low: float
    top: float = 3.0
    n_axis: tuple | None = None
    rise: tuple | None = None
    sharpness: float = 5.0
    max_scaled_time: float = 20.0
    edge_cells: int = 2

    def upper_edge(self, n=None, xp=jnp):
        """B(n): the largest log10 Λ the repulsive table serves (at index n)."""
        if self.rise is None or n is None:
            return xp.asarray(self.top, float) if xp is np else jnp.asarray(self.top, float)
        n1, a1, slope = self.rise
        line = a1 + slope * (n - n1)
        return self.top - xp.logaddexp(0.0, self.sharpness * (self.top - line)) / self.sharpness

    def log_lam(self, y, n=None, xp=jnp):
        """log10 Λ at coordinate y (and n)."""
        return self.low + y * (self.upper_edge(n, xp) - self.low)

    def coordinate(self, log_lam, n=None, xp=jnp):
        """The coordinate y of (log10 Λ, n)."""
        return (log_lam - self.low) / (self.upper_edge(n, xp) - self.low)


SPECS = {
    "NonNewtonianDashpot": TableSpec(
        (1.5, 1.0, None),
        0.025,
        n_axis=(0.2, 3.0, 0.007),
        physical_n=0.34,
        line=(0.5, 0.36, 1.95),
        repulsive=RepulsiveSpec(
            160, -0.5, 3.0, n_axis=(0.2, 0.95, 0.01), rise=(0.2, 0.9, 7.0), sharpness=5.0
        ),
    ),
    "KuwabaraKono": TableSpec((1.5, 0.5, 1.0), 0.01, repulsive=RepulsiveSpec(150, 1.24)),
    "Tsuji": TableSpec((1.5, 0.25, 1.0), 0.01, repulsive=RepulsiveSpec(300, -0.16)),
    "LeeHerrmann": TableSpec((1.5, 0.0, 1.0), 0.01, repulsive=RepulsiveSpec(300, -0.45)),
    "LinearSpringDashpot": TableSpec((1.0, 0.0, 1.0), 0.01, repulsive=RepulsiveSpec(300, -0.21)),
}


class MasterValues(eqx.Module):
    """The dimensionless fields of a master curve at some points: restitutions, times in T, the
    peak overlap in D, the peak force in m*·v0²/D (see [`Collision`][jaxcontact.Collision])."""

    restitution: Float[Array, "..."]
    restitution_no_attraction: Float[Array, "..."]
    contact_time: Float[Array, "..."]
    repulsive_time: Float[Array, "..."]
    max_overlap: Float[Array, "..."]
    max_force: Float[Array, "..."]

    def __getitem__(self, field: str):
        """Deprecated: `values["restitution"]` (these were a dict until 0.1); use
        `values.restitution`. Kept for one release."""
        warnings.warn(
            "MasterValues[field] is deprecated (master-table values were a dict until jaxcontact 0.1); "
            "use attribute access, e.g. values.restitution",
            DeprecationWarning,
            stacklevel=2,
        )
        if field not in FIELDS:
            raise KeyError(f"unknown field {field!r}; fields: {', '.join(FIELDS)}")
        return getattr(self, field)


# Batches of at least this many collisions at one n take the cubics along x at that n first
# (one small contraction per call), then one gather of 4·fields coefficients per collision;
# smaller ones (e.g. under a user's vmap over models) gather the 4 n-columns per collision.
SLICE_BATCH = 2048


class MasterTable(eqx.Module):
    """One model's tabulated master curve (built by [`load_tables`][jaxcontact.load_tables]).

    **Fields:**

    - `name`: the model class the table was built for.
    - `exponents`: (α, β, γ), with γ `None` where γ (the non-Newtonian dashpot's n) is a table axis.
    - `axes`: the grids, (x,) or (x, n), with x = ζ - 0.1·ln(-ζ), ζ = log10 Λ - A(n) (tuples
        of floats, static: the arrays are JAX arrays, passed to compiled code as arguments, not
        embedded in it).
    - `anchor`: the upper edge A: a number, or the B-spline coefficients of A(n) on the n grid.
    - `boundary`: where the collision stops separating (log10 Λ, the ODE path's at its defaults):
        a number, or its values on the grid `boundary_n` (linear in between).
    - `boundary_n`: that grid of n (empty for one-dimensional tables).
    - `values`: the tabulated dimensionless [`MasterValues`][jaxcontact.MasterValues], of shape
        `[len(a) for a in axes]`.
    - `cells`: one cubic per cell of x, in power form, of every field (and along n, the
        B-spline coefficients): shape (cells, [n,] fields, 4).
    - `edges`: the range served, ((x lo, x hi), and (n lo, n hi)).
    - `cap`: the largest log10 Λ served.
    - `repulsive`: the `RepulsiveTable` of the repulsive phase
        beyond the separation boundary, or `None`.
    """

    name: str = eqx.field(static=True)
    exponents: tuple = eqx.field(static=True)
    axes: tuple = eqx.field(static=True)
    anchor: Array
    boundary: Array
    boundary_n: Array
    values: MasterValues
    cells: Array
    edges: tuple = eqx.field(static=True)
    cap: float = eqx.field(static=True)
    repulsive: "RepulsiveTable | None" = None

    @property
    def bounds(self) -> tuple:
        """The range served: ((lo, hi) of the first axis x; and of n, where n is an axis)."""
        return self.edges

    def serves(self, key: tuple) -> bool:
        """Whether this table serves a model with exponents `key` = (α, β, γ) (floats)."""
        alpha, beta, gamma = self.exponents
        return key[:2] == (alpha, beta) and (gamma is None or gamma == key[2])

    def _n_knots(self):
        """(the knots of the n axis, in m = ln(n + N_SHIFT), and its step)."""
        sites = n_coordinate(np.asarray(self.axes[1]), np)
        return jnp.asarray(not_a_knot(sites)), float(sites[1] - sites[0])

    def _n_basis(self, n):
        knots, step = self._n_knots()
        return basis(knots, n_coordinate(n), step=step)

    def upper_edge(self, n=None):
        """A(n), the log10 Λ of the table's upper edge (at index n)."""
        if n is None:
            return jnp.asarray(self.anchor)
        knots, step = self._n_knots()
        return evaluate(knots, jnp.asarray(self.anchor), n_coordinate(n), step=step)

    def separation_boundary(self, n=None):
        """The log10 Λ above which the collision does not separate (the ODE path at its defaults)."""
        if n is None:
            return jnp.asarray(self.boundary)
        return jnp.interp(n, jnp.asarray(self.boundary_n), jnp.asarray(self.boundary))

    def coordinate(self, log_lam, n=None):
        """The first axis' coordinate x of (log10 Λ, n); +inf at or above the upper edge."""
        zeta = log_lam - self.upper_edge(n)
        safe = jnp.where(zeta < 0, zeta, -1.0)
        return jnp.where(zeta < 0, stretch(safe), jnp.inf)

    def log_lam(self, x, n=None):
        """log10 Λ at coordinate x (and n): the inverse of `coordinate`."""
        return self.upper_edge(n) + unstretch(x)

    def log_lam_bounds(self, n=None) -> tuple:
        """The range of log10 Λ the table serves (at index n)."""
        lo, hi = self.edges[0]
        return self.log_lam(jnp.asarray(lo), n), self.log_lam(jnp.asarray(hi), n)

    def __call__(self, log_lam, n=None) -> MasterValues:
        """The dimensionless fields at log10 Λ (and n), interpolated; JAX scalars or arrays
        (callers check the range first: outside it the nearest cell's cubic is extrapolated)."""
        x = self.coordinate(log_lam, n)
        return self.at(x, n)

    def at(self, x, n=None) -> MasterValues:
        """The dimensionless fields at coordinate x (and n)."""
        basis = None if n is None else self._n_basis
        return MasterValues(*_interpolate(self.cells, self.axes[0], x, n, basis, len(FIELDS)))


def _interpolate(cells, x_axis, x, n, n_basis, count) -> list:
    """The `count` fields of `cells` (one cubic per cell of the uniform `x_axis`, and along n the
    B-spline coefficients, whose basis at n `n_basis` gives) at coordinate x (and n)."""
    x0, step = x_axis[0], x_axis[1] - x_axis[0]
    cells = jnp.asarray(cells)
    position = (x - x0) / step
    k = jnp.clip(jnp.floor(position), 0, cells.shape[0] - 1).astype(jnp.int32)
    if n is None or (jnp.ndim(n) == 0 and jnp.size(x) >= SLICE_BATCH):
        if n is None:
            by_cell = cells
        else:
            j, bj = n_basis(n)
            zero = jnp.zeros((), jnp.int32)
            start = (zero, (j - 3).astype(jnp.int32), zero, zero)
            slab = jax.lax.dynamic_slice(cells, start, (cells.shape[0], 4, *cells.shape[2:]))
            by_cell = jnp.einsum("j,kjfd->kfd", bj, slab)
        # One 1-D gather per coefficient and field: XLA's CPU gathers fuse with the cubic that
        # way, where splitting one (batch, fields) result into six outputs costs 4x more.
        by_field = jnp.moveaxis(by_cell, 0, -1)  # (fields, 4, cells)
        coefficients = [[by_field[f, d][k] for d in range(4)] for f in range(count)]
    else:
        j, bj = n_basis(jnp.broadcast_to(n, jnp.shape(x)))
        block = cells[k[..., None], j[..., None] - 3 + np.arange(4)]  # (..., 4, fields, 4)
        p = jnp.einsum("...j,...jfd->...fd", jnp.moveaxis(bj, 0, -1), block)
        coefficients = [[p[..., f, d] for d in range(4)] for f in range(count)]
    t = position - k
    return [c[0] + t * (c[1] + t * (c[2] + t * c[3])) for c in coefficients]


class RepulsiveTable(eqx.Module):
    """The fields of the repulsive phase of one model's collisions (`REPULSIVE_FIELDS`:
    restitution without attraction, repulsive time in T, peak overlap in D, peak force in
    m*·v0²/D) from below the separation boundary to far beyond it, where the collision is
    captured: tabulated as logarithms (they are positive) on a grid uniform in y (see
    `RepulsiveSpec`) and n, cubic B-splines as the main table's.

    **Fields:**

    - `spec`: its `RepulsiveSpec` (static).
    - `axes`: the grids, (y,) or (y, n) (static).
    - `edges`: the range served, ((0, 1), and (n lo, n hi)).
    - `values`: the tabulated fields, `{field: array}` of shape `[len(a) for a in axes]`.
    - `cells`: one cubic per cell of y of the logarithm of every field: (cells, [n,] 4, 4).
    """

    spec: RepulsiveSpec = eqx.field(static=True)
    axes: tuple = eqx.field(static=True)
    edges: tuple = eqx.field(static=True)
    values: dict
    cells: Array

    def _n_basis(self, n):
        sites = n_coordinate(np.asarray(self.axes[1]), np)
        knots, step = jnp.asarray(not_a_knot(sites)), float(sites[1] - sites[0])
        return basis(knots, n_coordinate(n), step=step)

    def coordinate(self, log_lam, n=None):
        """The coordinate y of (log10 Λ, n)."""
        return self.spec.coordinate(log_lam, n)

    def log_lam_bounds(self, n=None) -> tuple:
        """The range of log10 Λ it serves (at index n)."""
        return self.spec.log_lam(jnp.asarray(0.0), n), self.spec.log_lam(jnp.asarray(1.0), n)

    def serves(self, y, n=None):
        """Whether it serves coordinate y (and n)."""
        inside = (y >= self.edges[0][0]) & (y <= self.edges[0][1])
        if n is not None:
            inside = inside & (n >= self.edges[1][0]) & (n <= self.edges[1][1])
        return inside

    def at(self, y, n=None) -> dict:
        """`{field: value}` of the `REPULSIVE_FIELDS` at coordinate y (and n)."""
        basis = None if n is None else self._n_basis
        logs = _interpolate(self.cells, self.axes[0], y, n, basis, len(REPULSIVE_FIELDS))
        return {f: jnp.exp(v) for f, v in zip(REPULSIVE_FIELDS, logs, strict=True)}

    def __call__(self, log_lam, n=None) -> dict:
        """`{field: value}` at log10 Λ (and n), interpolated (callers check the range first)."""
        return self.at(self.coordinate(log_lam, n), n)


def make_repulsive_table(spec: RepulsiveSpec, axes, values: dict) -> RepulsiveTable:
    """A `RepulsiveTable` from tabulated `values` (`{field: array}`,
    positive) on the grid `axes` ((y,) or (y, n)), its cubics solved."""
    stacked = np.log(np.stack([np.asarray(values[f], float) for f in REPULSIVE_FIELDS]))
    coefficients = _coefficients(stacked, [axes[0]] + [n_coordinate(a, np) for a in axes[1:]])
    cells = cell_polynomials(axes[0], np.moveaxis(coefficients, 0, -1))
    edges = ((0.0, 1.0),) + ((tuple(float(b) for b in spec.n_axis[:2]),) if len(axes) == 2 else ())
    return RepulsiveTable(
        spec=spec,
        axes=tuple(tuple(float(v) for v in a) for a in axes),
        edges=edges,
        values={f: as_array(values[f]) for f in REPULSIVE_FIELDS},
        cells=as_array(cells),
    )


def _coefficients(values: np.ndarray, axes) -> np.ndarray:
    """B-spline coefficients of the not-a-knot interpolant of `values` (fields first) on `axes`."""
    coefficients = values
    for axis, x in enumerate(axes):
        moved = np.moveaxis(coefficients, axis + 1, 0)
        solved = interpolate(x, moved)
        coefficients = np.moveaxis(solved, 0, axis + 1)
    return coefficients


def make_table(
    name: str, exponents: tuple, axes, values: dict, edges: tuple, anchor, boundary, cap, repulsive=None
) -> MasterTable:
    """A [`MasterTable`][jaxcontact.MasterTable] from tabulated `values` (`{field: array}` on the
    grid `axes`), its cubics solved. `anchor` is A (a number, or its values on the n grid),
    `boundary` the separation boundary (a number, or (n grid, values)); `repulsive` its
    `RepulsiveTable`, or `None`."""
    stacked = np.stack([values[f] for f in FIELDS])
    coefficients = _coefficients(
        stacked, [axes[0]] + [n_coordinate(a, np) for a in axes[1:]]
    )  # (fields, x, [n])
    cells = cell_polynomials(axes[0], np.moveaxis(coefficients, 0, -1))  # (cells, [n,] fields, 4)
    if len(axes) == 2:
        anchor = interpolate(n_coordinate(axes[1], np), np.asarray(anchor, float))
        boundary_n, boundary = (np.asarray(a, float) for a in boundary)
    else:
        anchor, boundary_n, boundary = np.asarray(anchor, float), np.zeros(0), np.asarray(boundary, float)
    return MasterTable(
        name=name,
        exponents=tuple(exponents),
        axes=tuple(tuple(float(v) for v in a) for a in axes),
        anchor=as_array(anchor),
        boundary=as_array(boundary),
        boundary_n=as_array(boundary_n),
        values=MasterValues(*(as_array(values[f]) for f in FIELDS)),
        cells=as_array(cells),
        edges=tuple(tuple(float(b) for b in e) for e in edges),
        cap=float(cap),
        repulsive=repulsive,
    )


def repulsive_spec(meta: dict) -> RepulsiveSpec:
    """The `RepulsiveSpec` recorded in a table's metadata."""
    fields = dict(meta)
    for key in ("n_axis", "rise"):
        fields[key] = None if fields[key] is None else tuple(fields[key])
    return RepulsiveSpec(**fields)


def load_tables(path: str | None = None) -> Lookup[MasterTable]:
    """The master tables, `{model class name: MasterTable}`, from the bundled
    `data/master_tables.npz` (or `path`, e.g. one written by `jaxcontact tables`), with their spline
    coefficients solved. Cached: loaded once per process and path.

    **Arguments:**

    - `path`: an `.npz` file written by `build_tables`, or `None` for the bundled one.

    **Returns:**

    A read-only mapping ([`Lookup`][jaxcontact.Lookup]) from the name of the model class a table
    was built for to its [`MasterTable`][jaxcontact.MasterTable] (dimensionless values).
    """
    # (One cache entry per file, however it is named: `load_tables()` and `load_tables(None)`
    # are the same tables.)
    return _load_tables(str(data_file(TABLE_FILE) if path is None else path))


@functools.cache
def _load_tables(path: str) -> Lookup[MasterTable]:
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        tables = {}
        for name, spec in meta["tables"].items():
            axes = [z[f"{name}/{a}"] for a in spec["axes"]]
            values = {f: z[f"{name}/{f}"] for f in FIELDS}
            two_d = len(axes) == 2
            boundary = (z[f"{name}/boundary_n"], z[f"{name}/boundary"]) if two_d else z[f"{name}/boundary"]
            repulsive = None
            if "repulsive" in spec:
                rep = repulsive_spec(spec["repulsive"]["spec"])
                rep_axes = [z[f"{name}/repulsive/{a}"] for a in spec["repulsive"]["axes"]]
                rep_values = {f: z[f"{name}/repulsive/{f}"] for f in REPULSIVE_FIELDS}
                repulsive = make_repulsive_table(rep, rep_axes, rep_values)
            tables[name] = make_table(
                name,
                tuple(spec["exponents"]),
                axes,
                values,
                tuple(tuple(b) for b in spec["range_served"]),
                z[f"{name}/anchor"],
                boundary,
                spec["cap"],
                repulsive,
            )
    return Lookup(tables, what="master table")


def table_metadata(path: str | None = None) -> dict:
    """The tables' provenance: generating command, date, tolerances, grids and measured accuracy
    (from the bundled file, or `path`)."""
    path = data_file(TABLE_FILE) if path is None else path
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z["meta"]))


@functools.cache
def _table_name(key: tuple, path: str | None):
    """The name of the table serving exponents `key` (one with γ fixed before one with γ free), or
    `None`."""
    tables = load_tables(path)
    exact = [name for name, t in tables.items() if t.serves(key) and t.exponents[2] is not None]
    free = [name for name, t in tables.items() if t.serves(key)]
    return (exact or free or [None])[0]


def table_for(model: AbstractForceModel, path: str | None = None) -> MasterTable:
    """The table that serves `model`: found by its exponents
    ([`master_key`][jaxcontact.AbstractForceModel.master_key]), so a `PowerLaw` with
    Kuwabara-Kono's exponents uses Kuwabara-Kono's table. `ValueError` if none does."""
    key = model.master_key()
    tables = load_tables(path)
    name = _table_name(key, path)
    if name is not None:
        return tables[name]
    served = "; ".join(
        f"{name} (α, β, γ) = {tuple('n' if x is None else x for x in t.exponents)}"
        for name, t in tables.items()
    )
    raise ValueError(
        f"method='master' has no table for {type(model).__name__} with exponents (α, β, γ) = {key}; "
        f"tables: {served} (use method='ode')"
    )
