"""Master curves: a model's collision as a smooth function of its one dimensionless group.

Scaled by D = (m*·v0²/K)^(1/(1+α)) and T = D/v0, the contact ODE depends on Λ = C·D^(1+β)·v0^(γ-2)/m*
(and, where γ is free, as for the non-Newtonian dashpot's n, on γ) alone: docs/equations.md,
"Scaling". So restitution, the contact times in units of T, the peak overlap in units of D and the
peak force in units of m*·v0²/D are functions f(log10 Λ, n) for the non-Newtonian dashpot's
exponents, and f(log10 Λ) for each fixed-exponent model (Kuwabara-Kono, Tsuji, Lee-Herrmann, the
linear spring-dashpot). A table serves every model with its exponents, a `PowerLaw` included.

`build_tables` (in `build.py`) tabulates them with the ODE solve itself and writes
`data/master_tables.npz`. At run time the tables are interpolated by tensor-product cubic B-splines
with not-a-knot ends (coefficients solved once, in numpy, when the tables are loaded), evaluated in
JAX: smooth (C²), differentiable, and a few hundred flops per collision.
"""

import dataclasses
import functools
import json
import warnings

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float
import numpy as np

from .._physics.models import AbstractForceModel
from .._util.files import data_file
from .._util.lookup import Lookup
from .splines import basis, collocation, not_a_knot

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
# The first axis is u = log10 Λ - SKEW·(n - N0) where γ = n is free (log10 Λ for the others): with
# n < 1 a heavily damped sphere creeps out and never separates, from log10 Λ ≈ 0.95 at n = 0.5 to
# ≈ 2.35 at n = 0.9, so the table's upper edge rises with n. The ranges cover every Table 2/3
# material (log10 Λ from -5.3 to 1.5 over 1e-3-50 m/s, n from 0.57 to 1.76) with margin.
SKEW, N0 = 4.5, 0.5


@dataclasses.dataclass(frozen=True)
class TableSpec:
    """What one table covers: the exponents (γ `None` where it is the second axis, n), the first
    axis (lo, hi, step), the n axis (lo, hi, step) or `None`, and the edges tabulated beyond the
    range served (per axis): the not-a-knot spline is less accurate in its outermost cells."""

    exponents: tuple
    axis: tuple
    n_axis: tuple | None = None
    edges: tuple = (0.0,)


SPECS = {
    "NonNewtonianDashpot": TableSpec((1.5, 1.0, None), (-13.0, -1.0, 0.05), (0.5, 2.0, 0.0125), (0.5, 0.05)),
    "KuwabaraKono": TableSpec((1.5, 0.5, 1.0), (-7.0, 1.5, 0.02)),
    "Tsuji": TableSpec((1.5, 0.25, 1.0), (-7.0, 0.2, 0.02)),
    "LeeHerrmann": TableSpec((1.5, 0.0, 1.0), (-7.0, -0.2, 0.02)),
    "LinearSpringDashpot": TableSpec((1.0, 0.0, 1.0), (-7.0, 0.2, 0.01)),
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


class MasterTable(eqx.Module):
    """One model's tabulated master curve and its spline coefficients (built by
    [`load_tables`][jaxcontact.load_tables]).

    **Fields:**

    - `name`: the model class the table was built for.
    - `exponents`: (α, β, γ), with γ `None` where γ (the non-Newtonian dashpot's n) is a table axis.
    - `axes`: the grids, (u,) or (u, n), u = log10 Λ (minus SKEW·(n - N0) where n is an axis).
    - `values`: the tabulated dimensionless [`MasterValues`][jaxcontact.MasterValues], of shape
        `[len(a) for a in axes]`.
    - `rows`: the B-spline coefficients, one row of all fields per grid point (C order over the
        grid), shape (points, fields): each evaluation gathers 4 (1-D) or 16 (2-D) rows.
    - `knots`: the knot vector of each axis.
    - `edges`: how far the range served stops short of the tabulated edges, per axis.
    """

    name: str = eqx.field(static=True)
    exponents: tuple = eqx.field(static=True)
    axes: tuple
    values: MasterValues
    rows: np.ndarray
    knots: tuple
    edges: tuple = eqx.field(static=True)

    @property
    def bounds(self) -> tuple:
        """The range served: ((lo, hi) of the first axis u; and of n, where n is an axis)."""
        return tuple((float(a[0]) + d, float(a[-1]) - d) for a, d in zip(self.axes, self.edges, strict=True))

    def serves(self, key: tuple) -> bool:
        """Whether this table serves a model with exponents `key` = (α, β, γ) (floats)."""
        alpha, beta, gamma = self.exponents
        return key[:2] == (alpha, beta) and (gamma is None or gamma == key[2])

    def coordinate(self, log_lam, n=None):
        """The first axis' coordinate u of (log10 Λ, n)."""
        return log_lam if n is None else log_lam - SKEW * (n - N0)

    def log_lam_bounds(self, n=None) -> tuple:
        """The range of log10 Λ the table covers (at index n)."""
        lo, hi = self.bounds[0]
        shift = 0.0 if n is None else SKEW * (n - N0)
        return lo + shift, hi + shift

    def __call__(self, log_lam, n=None) -> MasterValues:
        """The dimensionless fields at log10 Λ (and n), interpolated; JAX scalars or arrays."""
        if n is not None:
            log_lam = self.coordinate(log_lam, n)
        steps = [float(a[1] - a[0]) for a in self.axes]
        offsets = np.arange(4)
        rows = jnp.asarray(self.rows)
        i, bi = basis(jnp.asarray(self.knots[0]), log_lam, step=steps[0])
        if len(self.axes) == 1:
            index = i[..., None] - 3 + offsets
            weights = jnp.moveaxis(bi, 0, -1)
        else:
            j, bj = basis(jnp.asarray(self.knots[1]), n, step=steps[1])
            width = len(self.axes[1])
            index = (i[..., None] - 3 + offsets)[..., :, None] * width + (j[..., None] - 3 + offsets)[
                ..., None, :
            ]
            index = index.reshape(*index.shape[:-2], 16)
            weights = jnp.moveaxis(bi, 0, -1)[..., :, None] * jnp.moveaxis(bj, 0, -1)[..., None, :]
            weights = weights.reshape(*weights.shape[:-2], 16)
        out = jnp.einsum("...k,...kf->...f", weights, rows[index])
        return MasterValues(*(out[..., k] for k in range(len(FIELDS))))


def make_table(name: str, exponents: tuple, axes, values: dict, edges: tuple) -> MasterTable:
    """A [`MasterTable`][jaxcontact.MasterTable] from tabulated `values` (`{field: array}` on the
    grid `axes`), its spline coefficients solved."""
    stacked = np.stack([values[f] for f in FIELDS])
    coefficients = stacked
    for axis, x in enumerate(axes):
        inverse = np.linalg.inv(collocation(x))
        coefficients = np.moveaxis(np.tensordot(inverse, coefficients, axes=([1], [axis + 1])), 0, axis + 1)
    return MasterTable(
        name=name,
        exponents=tuple(exponents),
        axes=tuple(axes),
        values=MasterValues(*(values[f] for f in FIELDS)),
        rows=np.moveaxis(coefficients, 0, -1).reshape(-1, len(FIELDS)),
        knots=tuple(not_a_knot(x) for x in axes),
        edges=tuple(edges),
    )


@functools.cache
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
    path = data_file(TABLE_FILE) if path is None else path
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        tables = {}
        for name, spec in meta["tables"].items():
            axes = [z[f"{name}/{a}"] for a in spec["axes"]]
            values = {f: z[f"{name}/{f}"] for f in FIELDS}
            served = spec["range_served"]
            edges = tuple(float(round(b[0] - a[0], 12)) for a, b in zip(axes, served, strict=True))
            tables[name] = make_table(name, tuple(spec["exponents"]), axes, values, edges)
    return Lookup(tables, what="master table")


def table_metadata(path: str | None = None) -> dict:
    """The tables' provenance: generating command, date, tolerances, grids and measured accuracy
    (from the bundled file, or `path`)."""
    path = data_file(TABLE_FILE) if path is None else path
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z["meta"]))


def table_for(model: AbstractForceModel, path: str | None = None) -> MasterTable:
    """The table that serves `model`: found by its exponents
    ([`master_key`][jaxcontact.AbstractForceModel.master_key]), so a `PowerLaw` with
    Kuwabara-Kono's exponents uses Kuwabara-Kono's table. `ValueError` if none does."""
    key = model.master_key()
    tables = load_tables(path)
    exact = [t for t in tables.values() if t.serves(key) and t.exponents[2] is not None]
    free = [t for t in tables.values() if t.serves(key)]
    if exact or free:
        return (exact or free)[0]
    served = "; ".join(
        f"{name} (α, β, γ) = {tuple('n' if x is None else x for x in t.exponents)}"
        for name, t in tables.items()
    )
    raise ValueError(
        f"method='master' has no table for {type(model).__name__} with exponents (α, β, γ) = {key}; "
        f"tables: {served} (use method='ode')"
    )
