"""Master curves: a model's collision as a smooth function of its one dimensionless group.

Scaled by D = (m*·v0²/K)^(1/(1+α)) and T = D/v0, the contact ODE depends on Λ = C·D^(1+β)·v0^(γ-2)/m*
(and, for the non-Newtonian dashpot, on n = γ) alone: EQUATIONS.md, "Scaling". So restitution, the
contact times in units of T, the peak overlap in units of D and the peak force in units of
m*·v0²/D are functions f(log10 Λ, n) for the non-Newtonian dashpot, and f(log10 Λ) for each
fixed-exponent model (Kuwabara-Kono, Tsuji, Lee-Herrmann, the linear spring-dashpot).

`build_tables` tabulates them with the ODE solve itself (tight tolerances, batched) and writes
`data/master_tables.npz`; `jaxcontact tables` is its command. At run time the tables are
interpolated by tensor-product cubic B-splines with not-a-knot ends (coefficients solved once, in
numpy, when the tables are loaded), evaluated in JAX: smooth (C²), differentiable, and a few
hundred flops per collision. Outside a table's range nothing is extrapolated: concrete inputs raise
`ValueError`, traced ones give NaN with `separated=False`.
"""

import datetime
import functools
import json
import pathlib
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from ._contact import Contact
from ._models import (
    AbstractForceModel,
    KuwabaraKono,
    LeeHerrmann,
    LinearSpringDashpot,
    NonNewtonianDashpot,
    Tsuji,
)
from ._validation import check_positive, check_range, is_concrete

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

# name: (model class, (α, β, γ or None for n), u range and step, n range and step or None). The
# first axis is u = log10 Λ - SKEW·(n - N0) for the non-Newtonian dashpot (log10 Λ for the others):
# with n < 1 a heavily damped sphere creeps out and never separates, from log10 Λ ≈ 0.95 at n = 0.5
# to ≈ 2.35 at n = 0.9, so the table's upper edge rises with n. The ranges cover every Table 2/3
# material (log10 Λ from -5.3 to 1.5 over 1e-3-50 m/s, n from 0.57 to 1.76) with margin.
SKEW, N0 = 4.5, 0.5
# Edges tabulated beyond the range served (per axis, in axis units): the not-a-knot spline is less
# accurate in its outermost cells.
EDGES = {"NonNewtonianDashpot": (0.5, 0.05)}
SPECS = {
    "NonNewtonianDashpot": (NonNewtonianDashpot, (1.5, 1.0, None), (-13.0, -1.0, 0.05), (0.5, 2.0, 0.0125)),
    "KuwabaraKono": (KuwabaraKono, (1.5, 0.5, 1.0), (-7.0, 1.5, 0.02), None),
    "Tsuji": (Tsuji, (1.5, 0.25, 1.0), (-7.0, 0.2, 0.02), None),
    "LeeHerrmann": (LeeHerrmann, (1.5, 0.0, 1.0), (-7.0, -0.2, 0.02), None),
    "LinearSpringDashpot": (LinearSpringDashpot, (1.0, 0.0, 1.0), (-7.0, 0.2, 0.01), None),
}


def _grid(lo, hi, step):
    return np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)


# ---------------------------------------------------------------------------------------------
# Cubic B-splines with not-a-knot ends (numpy for the coefficients, JAX or numpy for evaluation)


def _knots(x: np.ndarray) -> np.ndarray:
    """Not-a-knot cubic knots for data sites `x`: x0 and x_last four times, no knot at x1, x_{m-2}."""
    return np.concatenate([[x[0]] * 4, x[2:-2], [x[-1]] * 4])


def _basis(knots, x, xp=jnp, step=None):
    """(span i, the four cubic B-splines B_{i-3..i} at x) by Cox-de Boor; `x` is clamped to the
    knot range (callers check the range first). With `step`, the data sites are uniform with that
    spacing, and the span is found by arithmetic instead of a search."""
    m = knots.shape[0]
    x = xp.clip(x, knots[0], knots[-1])
    if step is None:
        i = xp.clip(xp.searchsorted(knots, x, side="right") - 1, 3, m - 5)
    else:  # cell j of the sites lies in span j + 2 (the two end spans are two cells wide)
        i = xp.clip(xp.floor((x - knots[0]) / step).astype(int) + 2, 3, m - 5)
    values = [xp.ones_like(x)]
    left, right = [], []
    for j in range(1, 4):
        left.append(x - knots[i + 1 - j])
        right.append(knots[i + j] - x)
        saved = xp.zeros_like(x)
        new = []
        for r in range(j):
            temp = values[r] / (right[r] + left[j - r - 1])
            new.append(saved + right[r] * temp)
            saved = left[j - r - 1] * temp
        new.append(saved)
        values = new
    return i, xp.stack(values)


def _collocation(x: np.ndarray) -> np.ndarray:
    """The matrix A[k, j] = B_j(x_k) of the not-a-knot cubic spline on sites x."""
    knots = _knots(x)
    a = np.zeros((x.size, x.size))
    for k, xk in enumerate(x):
        i, b = _basis(knots, xk, xp=np)
        a[k, i - 3 : i + 1] = b
    return a


class MasterTable(eqx.Module):
    """One model's tabulated master curve and its spline coefficients (built by `load_tables`).

    **Fields:**

    - `name`: the model class's name.
    - `exponents`: (α, β, γ), with γ `None` for the non-Newtonian dashpot (γ = n, a table axis).
    - `axes`: the grids, (log10 Λ,) or (log10 Λ, n).
    - `values`: {field: the tabulated dimensionless values}, of shape `[len(a) for a in axes]`.
    - `rows`: the B-spline coefficients, one row of all fields per grid point (C order over the
        grid), shape (points, fields): each evaluation gathers 4 (1-D) or 16 (2-D) rows.
    - `knots`: the knot vector of each axis.
    """

    name: str = eqx.field(static=True)
    exponents: tuple = eqx.field(static=True)
    axes: tuple
    values: dict
    rows: np.ndarray
    knots: tuple

    @property
    def bounds(self) -> tuple:
        """The range served: ((lo, hi) of the first axis, u = log10 Λ - SKEW·(n - N0) for the
        non-Newtonian dashpot and log10 Λ for the others; and of n). It stops short of the
        tabulated edges by `EDGES`."""
        edges = EDGES.get(self.name, (0.0,) * len(self.axes))
        return tuple((float(a[0]) + d, float(a[-1]) - d) for a, d in zip(self.axes, edges, strict=True))

    def coordinate(self, log_lam, n=None):
        """The first axis' coordinate u of (log10 Λ, n)."""
        return log_lam if n is None else log_lam - SKEW * (n - N0)

    def log_lam_bounds(self, n=None) -> tuple:
        """The range of log10 Λ the table covers (at index n)."""
        lo, hi = self.bounds[0]
        shift = 0.0 if n is None else SKEW * (n - N0)
        return lo + shift, hi + shift

    def __call__(self, log_lam, n=None) -> dict:
        """The dimensionless fields at log10 Λ (and n), interpolated; JAX scalars or arrays."""
        if n is not None:
            log_lam = self.coordinate(log_lam, n)
        steps = [float(a[1] - a[0]) for a in self.axes]
        offsets = np.arange(4)
        rows = jnp.asarray(self.rows)
        i, bi = _basis(jnp.asarray(self.knots[0]), log_lam, step=steps[0])
        if len(self.axes) == 1:
            index = i[..., None] - 3 + offsets
            weights = jnp.moveaxis(bi, 0, -1)
        else:
            j, bj = _basis(jnp.asarray(self.knots[1]), n, step=steps[1])
            width = len(self.axes[1])
            index = (i[..., None] - 3 + offsets)[..., :, None] * width + (j[..., None] - 3 + offsets)[
                ..., None, :
            ]
            index = index.reshape(*index.shape[:-2], 16)
            weights = jnp.moveaxis(bi, 0, -1)[..., :, None] * jnp.moveaxis(bj, 0, -1)[..., None, :]
            weights = weights.reshape(*weights.shape[:-2], 16)
        out = jnp.einsum("...k,...kf->...f", weights, rows[index])
        return {f: out[..., k] for k, f in enumerate(FIELDS)}


def _make_table(name, exponents, axes, values) -> MasterTable:
    stacked = np.stack([values[f] for f in FIELDS])
    coefficients = stacked
    for axis, x in enumerate(axes):
        inverse = np.linalg.inv(_collocation(x))
        coefficients = np.moveaxis(np.tensordot(inverse, coefficients, axes=([1], [axis + 1])), 0, axis + 1)
    return MasterTable(
        name=name,
        exponents=exponents,
        axes=tuple(axes),
        values=values,
        rows=np.moveaxis(coefficients, 0, -1).reshape(-1, len(FIELDS)),
        knots=tuple(_knots(x) for x in axes),
    )


@functools.cache
def load_tables(path: str | None = None) -> dict:
    """The master tables, {model class name: [`MasterTable`][]}, from `data/master_tables.npz`
    (or `path`), with their spline coefficients solved. Cached: loaded once per process."""
    if path is None:
        from ._materials import _data_file

        path = _data_file(TABLE_FILE)
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        tables = {}
        for name, spec in meta["tables"].items():
            axes = [z[f"{name}/{a}"] for a in spec["axes"]]
            values = {f: z[f"{name}/{f}"] for f in FIELDS}
            exponents = tuple(spec["exponents"])
            tables[name] = _make_table(name, exponents, axes, values)
    return tables


def table_metadata(path: str | None = None) -> dict:
    """The tables' provenance: generating command, date, tolerances, grids and measured accuracy."""
    if path is None:
        from ._materials import _data_file

        path = _data_file(TABLE_FILE)
    with np.load(path, allow_pickle=False) as z:
        return json.loads(str(z["meta"]))


def _table_for(model: AbstractForceModel) -> MasterTable:
    name = type(model).__name__
    tables = load_tables()
    if name not in tables:
        raise ValueError(
            f"method='master' has tables for {', '.join(tables)}; not for {name} (use method='ode')"
        )
    return tables[name]


# ---------------------------------------------------------------------------------------------
# The fast path of `collide`


def _group(model, contact, v0):
    """(log10 Λ, n or None, D in m, T in s, force scale in N, valid) for impact velocities v0."""
    from ._collide import _scale

    def one(v):
        problem, length, time, force, valid = _scale(model, contact, v)
        return jnp.log10(problem.lam), problem.gamma, length, time, force, valid

    return jax.vmap(one)(v0)


def collide_master(model: AbstractForceModel, contact: Contact, v0):
    """`collide(model, contact, v0, method="master")` for a flat, float `v0` (see `collide`)."""
    table = _table_for(model)
    out, inside, log_lam, n = _collide_master(model, contact, v0)
    if is_concrete((log_lam, n)) and not bool(np.all(np.asarray(inside))):
        k = int(np.argmin(np.asarray(inside)))
        where = f"log10 Λ = {float(log_lam[k]):.4g}" + ("" if n is None else f", n = {float(n[k]):.4g}")
        if n is None:
            ranges = f"log10 Λ in [{table.bounds[0][0]}, {table.bounds[0][1]}]"
        else:
            ranges = (
                f"n in [{table.bounds[1][0]}, {table.bounds[1][1]}] and log10 Λ - {SKEW}·(n - {N0}) in "
                f"[{table.bounds[0][0]}, {table.bounds[0][1]}]"
            )
        raise ValueError(
            f"method='master': at v0 = {float(v0[k])!r} m/s the collision has {where}, outside the "
            f"{table.name} table ({ranges}); use method='ode' (no extrapolation)"
        )
    return out


@eqx.filter_jit
def _collide_master(model, contact, v0):
    """(Collision, inside, log10 Λ, n or None): one compiled evaluation of the table."""
    from ._collide import Collision

    table = _table_for(model)
    log_lam, gamma, length, time, force, valid = _group(model, contact, v0)
    n = gamma if table.exponents[2] is None else None
    u = table.coordinate(log_lam, n)
    inside = valid & (u >= table.bounds[0][0]) & (u <= table.bounds[0][1])
    if n is not None:
        inside = inside & (n >= table.bounds[1][0]) & (n <= table.bounds[1][1])
    # Outside elements are moved to a table point (then reported NaN), so no NaN reaches a
    # derivative of the others.
    lo, hi = table.bounds[0]
    u_in = jnp.clip(jnp.where(inside, u, lo), lo, hi)
    n_in = None if n is None else jnp.clip(jnp.where(inside, n, table.bounds[1][0]), *table.bounds[1])
    f = table(u_in if n is None else u_in + SKEW * (n_in - N0), n_in)
    nan = lambda a: jnp.where(inside, a, jnp.nan)  # noqa: E731
    e = jnp.clip(f["restitution"], 0.0, 1.0)
    e_rep = jnp.clip(f["restitution_no_attraction"], 0.0, 1.0)
    momentum = contact.mass * v0
    out = Collision(
        restitution=nan(e),
        restitution_no_attraction=nan(e_rep),
        contact_time=nan(time * f["contact_time"]),
        repulsive_time=nan(time * jnp.minimum(f["repulsive_time"], f["contact_time"])),
        max_overlap=nan(length * f["max_overlap"]),
        max_force=nan(force * f["max_force"]),
        impulse_repulsive=nan(momentum * (1.0 + e_rep)),
        impulse_attractive=nan(momentum * jnp.maximum(e_rep - e, 0.0)),
        separated=inside,
        num_steps=jnp.zeros(v0.shape, jnp.int32),
    )
    return out, inside, log_lam, n


# ---------------------------------------------------------------------------------------------
# Inverse calibration on the master curve


def _log10_lam_offset(cls, contact, v0, n, stiffness=None):
    """log10 Λ - log10(damping coefficient C) at v0, n (so that log10 Λ = log10 C + this); K is
    the Hertz stiffness of `contact` unless `stiffness` (the linear spring's) is given."""
    alpha, beta, gamma = SPECS[cls.__name__][1]
    gamma = n if gamma is None else gamma
    stiffness = contact.hertz_stiffness if stiffness is None else stiffness
    length = (contact.mass * v0**2 / stiffness) ** (1.0 / (1.0 + alpha))
    return jnp.log10(length ** (1.0 + beta) * v0 ** (gamma - 2.0) / contact.mass)


def _damping_to_model(cls, log10_c, n, stiffness=None):
    c = 10.0**log10_c
    if cls is LinearSpringDashpot:
        return cls(stiffness, c)
    return NonNewtonianDashpot(c / (4.0 * np.pi), n) if cls is NonNewtonianDashpot else cls(c)


def damping_for_restitution(cls, restitution, v0, contact: Contact, n=None) -> AbstractForceModel:
    """The model of class `cls` whose restitution at impact velocity `v0` is `restitution`: the
    inverse of the master curve e = f(Λ) (at fixed n), by bisection on log10 Λ (f is strictly
    decreasing in Λ: `tests/test_master.py` checks it on every tabulated column).

    **Arguments:**

    - `cls`: [`NonNewtonianDashpot`][], [`KuwabaraKono`][], [`Tsuji`][] or [`LeeHerrmann`][].
    - `restitution`: e, dimensionless, inside the table's range (about 1e-3 < e < 1 - 1e-6).
    - `v0`: the impact velocity, m/s.
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `n`: the power-law index, for the non-Newtonian dashpot only.

    **Returns:**

    The model (μ in N m^-1 (m/s)^-n, or the damping C in SI units). Differentiable in its
    inputs (implicit differentiation of the root).
    """
    name = cls.__name__
    if name not in SPECS or cls is LinearSpringDashpot:
        raise ValueError(f"no master-curve inverse for {name}")
    if (n is None) != (cls is not NonNewtonianDashpot):
        raise ValueError("`n` is needed for NonNewtonianDashpot, and only for it")
    check_range("restitution", restitution, 0.0, 1.0, closed_high=False)
    check_positive("v0", v0)
    if n is not None:
        check_range("n", n, 0.0, 5.0, closed_high=True)
    table = load_tables()[name]
    e, v0 = jnp.asarray(restitution, float), jnp.asarray(v0, float)
    n_arr = None if n is None else jnp.asarray(n, float)
    if (
        n_arr is not None
        and is_concrete(n_arr)
        and not table.bounds[1][0] <= float(n_arr) <= table.bounds[1][1]
    ):
        raise ValueError(f"`n` = {float(n_arr)!r} is outside the master table's range {table.bounds[1]}")
    if is_concrete((e, n_arr)):
        lo, hi = table.log_lam_bounds(n_arr)
        f = lambda x: table(x, n_arr)["restitution"]  # noqa: E731
        top, bottom = float(f(jnp.asarray(lo))), float(f(jnp.asarray(hi)))
        if not bottom < float(e) < top:
            raise ValueError(
                f"`restitution` = {float(e)!r} is outside the {name} master curve's range "
                f"({bottom:.6g}, {top:.6g}) at this n; use jaxcontact.calibrate"
            )
    log_lam = _inverse(name)(e, jnp.zeros(()) if n_arr is None else n_arr)
    log10_c = log_lam - _log10_lam_offset(cls, contact, v0, n_arr)
    return _damping_to_model(cls, log10_c, n_arr)


@functools.cache
def _inverse(name: str):
    """A jit-compiled (e, n) -> log10 Λ with f(log10 Λ, n) = e, for the `name` table (bisection,
    differentiable by the implicit function theorem)."""
    table = load_tables()[name]
    two_d = len(table.axes) == 2

    @jax.jit
    def invert(e, n):
        lo, hi = table.log_lam_bounds(n if two_d else None)
        sol = optx.root_find(
            lambda x, args: table(x, n if two_d else None)["restitution"] - args,
            optx.Bisection(rtol=1e-14, atol=1e-13),
            0.5 * (lo + hi),
            args=e,
            options=dict(lower=lo, upper=hi),
            max_steps=200,
            throw=False,
        )
        return sol.value

    return invert


def _residuals(theta, args):
    """Master-curve restitution minus the data at θ = (log10 C, n), C = 4πμ."""
    contact, v0, e = args
    table = load_tables()["NonNewtonianDashpot"]
    (lo, hi), (n_lo, n_hi) = table.bounds
    log10_c, n = theta[0], jnp.clip(theta[1], n_lo, n_hi)
    u = table.coordinate(log10_c + _log10_lam_offset(NonNewtonianDashpot, contact, v0, n), n)
    x = jnp.clip(u, lo, hi) + SKEW * (n - N0)
    return table(x, jnp.broadcast_to(n, x.shape))["restitution"] - e


@eqx.filter_jit
def _least_squares(theta0, args):
    return optx.least_squares(
        _residuals,
        optx.LevenbergMarquardt(rtol=1e-12, atol=1e-12),
        theta0,
        args=args,
        max_steps=200,
        throw=False,
    )


class MasterFit(eqx.Module):
    """The result of [`fit_master`][]: the fitted model, its residuals and whether it converged."""

    model: AbstractForceModel
    residuals: jax.Array
    converged: jax.Array


def fit_master(v0, restitution, contact: Contact, n0: float = 1.0) -> MasterFit:
    """(μ, n) of the non-Newtonian dashpot from two or more (v0, e) points, by Levenberg-Marquardt
    least squares on the master curve: milliseconds, where [`calibrate`][] solves ODEs.

    **Arguments:**

    - `v0`: impact velocities, m/s, at least two distinct.
    - `restitution`: the restitution at each, dimensionless.
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `n0`: the starting n (μ starts from the one-point inverse at the median velocity).

    **Returns:**

    A [`MasterFit`][]: `model` (a [`NonNewtonianDashpot`][], μ in N m^-1 (m/s)^-n), `residuals`
    (fitted minus given e) and `converged`.
    """
    v0, e = np.asarray(v0, float).reshape(-1), np.asarray(restitution, float).reshape(-1)
    if v0.shape != e.shape:
        raise ValueError(f"`v0` and `restitution` need matching shapes, got {v0.shape} and {e.shape}")
    if np.unique(v0).size < 2:
        raise ValueError(
            "fit_master needs restitution at two or more distinct velocities (n is not identifiable)"
        )
    check_positive("v0", v0)
    check_range("restitution", e, 0.0, 1.0, closed_high=False)
    table = load_tables()["NonNewtonianDashpot"]
    (lo, hi), (n_lo, n_hi) = table.bounds
    k = int(np.argsort(v0)[v0.size // 2])
    start = damping_for_restitution(NonNewtonianDashpot, e[k], v0[k], contact, n=n0)
    v0j, ej = jnp.asarray(v0), jnp.asarray(e)

    theta0 = jnp.array([jnp.log10(4.0 * np.pi * start.mu), n0])
    sol = _least_squares(theta0, (contact, v0j, ej))
    theta = sol.value
    u = table.coordinate(theta[0] + _log10_lam_offset(NonNewtonianDashpot, contact, v0j, theta[1]), theta[1])
    inside = (n_lo < float(theta[1]) < n_hi) and bool(np.all((np.asarray(u) > lo) & (np.asarray(u) < hi)))
    model = _damping_to_model(NonNewtonianDashpot, theta[0], theta[1])
    ok = (sol.result == optx.RESULTS.successful) & inside
    return MasterFit(model=model, residuals=_residuals(theta, (contact, v0j, ej)), converged=jnp.asarray(ok))


# ---------------------------------------------------------------------------------------------
# Building the tables


def _solve_grid(exponents, log_lam, n, options):
    """The dimensionless fields at each (log10 Λ, n) by the ODE solve (batched, float64)."""
    from ._collide import _Scaled, _solve_scaled

    alpha, beta, gamma = exponents

    @jax.jit
    def run(x, g):
        def one(x, g):
            problem = _Scaled(alpha, beta, g if gamma is None else gamma, 10.0**x)
            s = _solve_scaled(problem, options, jnp.float64)
            return {f: getattr(s, f) for f in FIELDS} | {"separated": s.separated}

        return jax.lax.map(lambda a: jax.vmap(one)(*a), (x, g), batch_size=None)

    x, g = (np.asarray(a, float).reshape(-1) for a in (log_lam, n))
    width = 256
    pad = (-x.size) % width
    xs, gs = (np.concatenate([a, np.full(pad, a[-1])]).reshape(-1, width) for a in (x, g))
    out = jax.tree.map(lambda a: np.asarray(a).reshape(-1)[: x.size], run(jnp.asarray(xs), jnp.asarray(gs)))
    return out


def build_tables(path, log=print) -> dict:
    """Tabulate every master curve with the ODE solve and write them to `path` (.npz), with their
    provenance and the interpolation error measured at every cell's centre (points not in the
    table). Runs in float64 (it enables x64 for this process). Returns the metadata.
    """
    import diffrax

    from ._collide import SolverOptions

    jax.config.update("jax_enable_x64", True)
    tight = SolverOptions(rtol=1e-12, atol=1e-14, max_steps=4096, solver=diffrax.Tsit5()).traced(jnp.float64)
    arrays, meta = (
        {},
        {
            "version": 1,
            "command": "jaxcontact tables --out " + str(path),
            "created": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "jax": jax.__version__,
            "solver": "diffrax Tsit5, rtol 1e-12, atol 1e-14 (dimensionless), max_steps 4096",
            "fields": list(FIELDS),
            "units": "restitutions dimensionless; times in T = D/v0; max_overlap in D = "
            "(m*v0^2/K)^(1/(1+alpha)); max_force in m*v0^2/D; Lambda = C D^(1+beta) v0^(gamma-2)/m* "
            "(EQUATIONS.md, Scaling)",
            "tables": {},
        },
    )
    for name, (_, exponents, (lo, hi, step), n_spec) in SPECS.items():
        t = time.perf_counter()
        x = _grid(lo, hi, step)
        axes = [x] if n_spec is None else [x, _grid(*n_spec)]
        mesh = np.meshgrid(*axes, indexing="ij")
        g = mesh[1] if n_spec is not None else np.ones_like(mesh[0])
        shift = SKEW * (g - N0) if n_spec is not None else 0.0
        out = _solve_grid(exponents, mesh[0] + shift, g, tight)
        if not np.all(out["separated"]):
            raise RuntimeError(f"{name}: {int(np.sum(~out['separated']))} table points did not separate")
        values = {f: out[f].reshape(mesh[0].shape) for f in FIELDS}
        table = _make_table(name, exponents, axes, values)
        # Accuracy: every cell's centre (log10 Λ, and n) against the ODE.
        centres = [0.5 * (a[1:] + a[:-1]) for a in axes]
        centres = [c[(c >= lo) & (c <= hi)] for c, (lo, hi) in zip(centres, table.bounds, strict=True)]
        cmesh = np.meshgrid(*centres, indexing="ij")
        cg = cmesh[1] if n_spec is not None else np.ones_like(cmesh[0])
        cshift = SKEW * (cg - N0) if n_spec is not None else 0.0
        ref = _solve_grid(exponents, cmesh[0] + cshift, cg, tight)
        got = table(jnp.asarray(cmesh[0] + cshift), None if n_spec is None else jnp.asarray(cmesh[1]))
        errors = {
            f: float(np.max(np.abs(np.asarray(got[f]) - ref[f].reshape(cmesh[0].shape)))) for f in FIELDS
        }
        for a, axis_name in zip(axes, ["log10_lambda", "n"], strict=False):
            arrays[f"{name}/{axis_name}"] = a
        for f in FIELDS:
            arrays[f"{name}/{f}"] = values[f]
        meta["tables"][name] = {
            "exponents": [exponents[0], exponents[1], exponents[2]],
            "axes": ["log10_lambda"] + ([] if n_spec is None else ["n"]),
            "first_axis": "log10 Lambda" if n_spec is None else f"log10 Lambda - {SKEW} (n - {N0})",
            "shape": list(mesh[0].shape),
            "range_served": [list(b) for b in table.bounds],
            "max_error_at_cell_centres": errors,
        }
        log(
            f"  {name:20s} grid {'x'.join(map(str, mesh[0].shape)):>7s}: max |error| at cell centres "
            f"e {errors['restitution']:.1e}, contact time {errors['contact_time']:.1e} T "
            f"({time.perf_counter() - t:.0f} s)"
        )
    arrays["meta"] = np.array(json.dumps(meta))
    path = pathlib.Path(path)
    from ._files import write_atomic

    write_atomic(path, lambda f: np.savez_compressed(f, **arrays), binary=True)
    log(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return meta


if __name__ == "__main__":  # python -m jaxcontact._master OUT.npz
    build_tables(sys.argv[1] if len(sys.argv) > 1 else "data/" + TABLE_FILE)
