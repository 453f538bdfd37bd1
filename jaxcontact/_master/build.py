"""Building the master tables with the ODE solve itself: tight tolerances, batched; the separation
boundary found by bisection; the interpolation error measured at fresh random points."""

import dataclasses
import functools
import io
import json
import pathlib
import time
import zipfile

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._solve.options import SolverOptions
from .._solve.phases import solve_scaled
from .._solve.problem import Scaled
from .._util.arrays import pad
from .._util.files import write_atomic
from .splines import evaluate, interpolate, not_a_knot
from .tables import (
    FIELDS,
    GRADING,
    make_repulsive_table,
    make_table,
    MasterTable,
    MasterValues,
    n_coordinate,
    N_SHIFT,
    REPULSIVE_FIELDS,
    RepulsiveSpec,
    RepulsiveTable,
    SPECS,
    stretch,
    TableSpec,
    unstretch,
)

TIGHT = dict(rtol=1e-12, atol=1e-14, max_steps=16384)
# The ODE path at its defaults calls a collision separated when δ returns to 0 within its time
# budget at a rebound speed above 100·atol (float64: 1e-8 of v0); the boundary tabulated is that.
RESOLVED = 100 * 1e-10
BUDGET = SolverOptions().max_scaled_time
FRESH_POINTS = {1: 400, 2: 2000}
# The repulsive tables' solves: TIGHT, with a short time budget (the repulsive phase ends within a
# few T; the attractive phase, which they do not use, stops there); a solve that fails (an
# isolated one, where the root finder loses an event) is solved again at these rtol (atol 1e-2 of
# each), and the build fails if it fails at all of them.
REPULSIVE_RTOLS = (1e-12, 5e-13, 2e-12)


def _grid(lo, hi, step):
    return np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)


@functools.cache
def _runner(exponents: tuple):
    """One compiled batched solve per set of exponents (shared by the bisection and the grid)."""
    alpha, beta, gamma = exponents

    @eqx.filter_jit
    def run(x, g, options):
        def one(x, g):
            problem = Scaled(alpha, beta, g if gamma is None else gamma, 10.0**x)
            s = solve_scaled(problem, options, jnp.float64)
            ok = s.separated & (s.restitution > RESOLVED) & (s.contact_time < BUDGET)
            return MasterValues(*(getattr(s, f) for f in FIELDS)), ok

        return jax.lax.map(lambda a: jax.vmap(one)(*a), (x, g), batch_size=None)

    return run


def _solve(exponents, log_lam, n, options, runner=None) -> tuple[MasterValues, np.ndarray]:
    """The dimensionless fields at each (log10 Λ, n) by the ODE solve (batched, float64), and
    whether each collision separated as the ODE path at its defaults would call it (with
    `runner=_repulsive_runner`: the repulsive phase's fields, and whether they are all finite and
    positive)."""
    x, g = (np.broadcast_to(np.asarray(a, float), np.shape(log_lam)).reshape(-1) for a in (log_lam, n))
    width = 256
    size = -(-x.size // width) * width
    xs, gs = (pad(a, size).reshape(-1, width) for a in (x, g))
    out = (runner or _runner)(tuple(exponents))(jnp.asarray(xs), jnp.asarray(gs), options)
    return jax.tree.map(lambda a: np.asarray(a).reshape(-1)[: x.size].reshape(np.shape(log_lam)), out)


@functools.cache
def _repulsive_runner(exponents: tuple):
    """One compiled batched solve per set of exponents for the repulsive tables: the
    `REPULSIVE_FIELDS`, and whether they are all finite and positive. The exponents are arrays,
    so that the solve is the one of a `PowerLaw` with array exponents (overlap w = ξ^(1/4), and
    rate z with u = z^3 at γ = 1): with Lee-Herrmann's own (w = ξ^(1/2), z = u), the solve loses
    the force's zero above log10 Λ ≈ 2.9 (and is off by 1e-3 in the repulsive time there)."""
    alpha, beta, gamma = exponents

    @eqx.filter_jit
    def run(x, g, options):
        def one(x, g):
            a, b = (jnp.asarray(e, jnp.float64) for e in (alpha, beta))
            problem = Scaled(a, b, g if gamma is None else jnp.full_like(g, gamma), 10.0**x)
            s = solve_scaled(problem, options, jnp.float64)
            values = {f: getattr(s, f) for f in REPULSIVE_FIELDS}
            ok = jnp.all(jnp.stack([jnp.isfinite(v) & (v > 0) for v in values.values()]))
            return values, ok

        return jax.lax.map(lambda a: jax.vmap(one)(*a), (x, g), batch_size=None)

    return run


def _repulsive_options(spec: RepulsiveSpec, rtol: float):
    return SolverOptions(
        rtol=rtol,
        atol=rtol / 100,
        max_steps=TIGHT["max_steps"],
        max_scaled_time=spec.max_scaled_time,
        solver=diffrax.Tsit5(),
    ).traced(jnp.float64)


def _solve_repulsive(exponents, spec: RepulsiveSpec, log_lam, n) -> tuple[dict, int]:
    """The `REPULSIVE_FIELDS` at each (log10 Λ, n), and how many solves were retried; a solve that
    fails is solved again at the next of `REPULSIVE_RTOLS`. `RuntimeError` if one fails at all."""
    log_lam = np.asarray(log_lam, float)
    n = np.broadcast_to(np.asarray(n, float), log_lam.shape)
    run = _repulsive_runner
    values, ok = _solve(exponents, log_lam, n, _repulsive_options(spec, REPULSIVE_RTOLS[0]), run)
    values = {f: np.array(v) for f, v in values.items()}
    retried = int(np.sum(~ok))
    for rtol in REPULSIVE_RTOLS[1:]:
        if np.all(ok):
            break
        again, fixed = _solve(exponents, log_lam[~ok], n[~ok], _repulsive_options(spec, rtol), run)
        for f in REPULSIVE_FIELDS:
            v = values[f][~ok]
            v[fixed] = again[f][fixed]
            values[f][~ok] = v
        ok = ok.copy()
        ok[~ok] = fixed
    if not np.all(ok):
        k = np.flatnonzero(~ok)[0]
        raise RuntimeError(
            f"{int(np.sum(~ok))} repulsive-table solves failed at every rtol, e.g. at log10 Λ = "
            f"{log_lam.flat[k]:.6g}, n = {n.flat[k]:.6g}"
        )
    return values, retried


def _boundary(exponents, n, options, lo=-3.0, hi=10.0, steps=32) -> np.ndarray:
    """The log10 Λ at each n above which the collision does not separate (bisection; `hi` where
    it separates up to `hi`)."""
    n = np.asarray(n, float)
    lo, hi = np.full(n.shape, lo), np.full(n.shape, hi)
    top = _solve(exponents, hi, n, options)[1]
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        ok = _solve(exponents, mid, n, options)[1]
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return np.where(top, hi, lo)


def _anchor(spec: TableSpec, n_sites, boundary_sites, n_fine, boundary_fine) -> np.ndarray:
    """The upper edge A at each n site: the boundary up to `spec.physical_n`, the line
    `spec.line` from its n1 on, a cubic (Hermite) in between. `RuntimeError` if the spline through
    the sites comes within `gap` of the boundary anywhere between them."""
    n_phys = spec.physical_n
    n1, a1, slope = spec.line
    k = int(np.argmin(np.abs(n_sites - n_phys)))
    a0, s0 = (
        boundary_sites[k] - 3 * spec.gap,
        (boundary_sites[k + 1] - boundary_sites[k - 1]) / (n_sites[k + 1] - n_sites[k - 1]),
    )
    h = n1 - n_phys
    t = np.clip((n_sites - n_phys) / h, 0.0, 1.0)
    bridge = (
        (2 * t**3 - 3 * t**2 + 1) * a0
        + (t**3 - 2 * t**2 + t) * h * s0
        + (-2 * t**3 + 3 * t**2) * a1
        + (t**3 - t**2) * h * slope
    )
    anchor = np.where(
        n_sites <= n_phys,
        boundary_sites - 3 * spec.gap,
        np.where(n_sites >= n1, a1 + slope * (n_sites - n1), bridge),
    )
    m_sites = n_coordinate(n_sites, np)
    spline = evaluate(not_a_knot(m_sites), interpolate(m_sites, anchor), n_coordinate(n_fine, np), xp=np)
    served = (n_fine >= spec.n_axis[0]) & (n_fine <= spec.n_axis[1])
    excess = np.where(served, spline - (boundary_fine - 0.5 * spec.gap), -np.inf)
    if np.max(excess) > 0:
        k = int(np.argmax(excess))
        raise RuntimeError(
            f"the table's upper edge comes within {spec.gap / 2} of the separation boundary at n = "
            f"{n_fine[k]:.4g} (by {excess[k]:.3g}): lower `line`"
        )
    return anchor


def _axes(spec: TableSpec, anchor_max):
    """(the x grid, the x range served): uniform in x from below `spec.low` to `spec.gap` under
    the upper edge, `edge_cells` beyond the range served on each side."""
    h, e = spec.step, spec.edge_cells
    hi = float(stretch(-spec.gap, np))
    count = int(np.ceil((hi - float(stretch(spec.low - anchor_max, np))) / h))
    return hi + h * np.arange(-count - e, e + 1), (hi - count * h, hi)


def _build_one(name: str, spec: TableSpec, options, log):
    """(the arrays to store, the table's metadata) for one table."""
    t = time.perf_counter()
    two_d = spec.n_axis is not None
    if two_d:
        lo, hi, hm = (n_coordinate(spec.n_axis[0], np), n_coordinate(spec.n_axis[1], np), spec.n_axis[2])
        count = int(np.ceil((hi - lo) / hm))  # uniform in m from lo, to hi or just beyond
        m_sites = lo + hm * np.arange(-spec.edge_cells, count + spec.edge_cells + 1)
        n_sites = np.exp(m_sites) - N_SHIFT
        n_fine = np.exp(np.linspace(m_sites[0], m_sites[-1], 2 * m_sites.size - 1)) - N_SHIFT
        b_fine = _boundary(spec.exponents, n_fine, options)
        anchor = _anchor(spec, n_sites, b_fine[::2], n_fine, b_fine)
        boundary = (n_fine, b_fine)
        anchor_max = float(np.max(anchor))
    else:
        b_fine = _boundary(spec.exponents, np.ones(1), options)
        anchor = np.asarray(min(float(b_fine[0]), spec.cap))
        boundary, anchor_max, n_sites = b_fine[0], float(anchor), None
    log(f"  {name:20s} separation boundary found ({time.perf_counter() - t:.0f} s)")
    x_sites, x_served = _axes(spec, anchor_max)
    axes = [x_sites] + ([n_sites] if two_d else [])
    edges = (x_served,) + ((tuple(spec.n_axis[:2]),) if two_d else ())
    mesh = np.meshgrid(*axes, indexing="ij")
    log_lam = (anchor[None, :] if two_d else anchor) + unstretch(mesh[0], np)
    gamma = mesh[1] if two_d else np.ones_like(log_lam)
    out, ok = _solve(spec.exponents, log_lam, gamma, options)
    if not np.all(ok):
        raise RuntimeError(f"{name}: {int(np.sum(~ok))} table points did not separate")
    values = {f: getattr(out, f) for f in FIELDS}
    table = make_table(name, spec.exponents, axes, values, edges, anchor, boundary, spec.cap)
    errors = _fresh_errors(table, spec, options)
    repulsive = None
    if spec.repulsive is not None:
        repulsive = _build_repulsive(name, spec.exponents, spec.repulsive, log)
    arrays = {f"{name}/x": x_sites, f"{name}/anchor": np.asarray(anchor)}
    if two_d:
        arrays |= {f"{name}/n": n_sites, f"{name}/boundary_n": boundary[0], f"{name}/boundary": boundary[1]}
    else:
        arrays[f"{name}/boundary"] = np.asarray(boundary)
    arrays |= {f"{name}/{f}": values[f] for f in FIELDS}
    meta = {
        "exponents": list(spec.exponents),
        "axes": ["x"] + (["n"] if two_d else []),
        "first_axis": f"x = zeta - {GRADING} ln(-zeta), zeta = log10 Lambda - A(n) (the upper edge)",
        "shape": list(mesh[0].shape),
        "range_served": [list(b) for b in edges],
        "log10_lambda_served": [spec.low, "A(n) - gap"],
        "cap": spec.cap,
        "gap": spec.gap,
        "max_error_at_fresh_points": errors,
    }
    if repulsive is not None:
        arrays |= repulsive[0]
        meta["repulsive"] = repulsive[2]
    log(
        f"  {name:20s} grid {'x'.join(map(str, mesh[0].shape)):>8s}: at {FRESH_POINTS[len(axes)]} fresh "
        f"points max |error| e {errors['restitution']:.1e}, times {errors['contact_time']:.1e} rel "
        f"({time.perf_counter() - t:.0f} s)"
    )
    return arrays, meta


def _repulsive_axes(spec: RepulsiveSpec) -> list:
    """The grids of a repulsive table: y uniform from 0 to 1 in `count` cells (and n uniform in
    ln(n + 0.5)), `edge_cells` beyond the range served on each side."""
    e = spec.edge_cells
    y = np.arange(-e, spec.count + e + 1) / spec.count
    if spec.n_axis is None:
        return [y]
    lo, hi, hm = (n_coordinate(spec.n_axis[0], np), n_coordinate(spec.n_axis[1], np), spec.n_axis[2])
    count = int(np.ceil((hi - lo) / hm - 1e-9))
    m = lo + (hi - lo) / count * np.arange(-e, count + e + 1)
    return [y, np.exp(m) - N_SHIFT]


def _build_repulsive(name: str, exponents: tuple, spec: RepulsiveSpec, log):
    """(the arrays to store, the RepulsiveTable, its metadata) for one table's repulsive table."""
    t = time.perf_counter()
    axes = _repulsive_axes(spec)
    mesh = np.meshgrid(*axes, indexing="ij")
    n = mesh[1] if len(axes) == 2 else None
    log_lam = spec.log_lam(mesh[0], n, np)
    values, retried = _solve_repulsive(exponents, spec, log_lam, np.ones_like(log_lam) if n is None else n)
    table = make_repulsive_table(spec, axes, values)
    errors = _repulsive_errors(table, exponents)
    arrays = {f"{name}/repulsive/y": axes[0]} | ({f"{name}/repulsive/n": axes[1]} if n is not None else {})
    arrays |= {f"{name}/repulsive/{f}": values[f] for f in REPULSIVE_FIELDS}
    meta = {
        "spec": dataclasses.asdict(spec),
        "axes": ["y"] + (["n"] if n is not None else []),
        "first_axis": "y = (log10 Lambda - low)/(B(n) - low), B the upper edge (RepulsiveSpec)",
        "shape": list(mesh[0].shape),
        "range_served": [list(b) for b in table.edges],
        "fields": list(REPULSIVE_FIELDS),
        "tabulated": "the values; interpolated as their logarithms",
        "solves_retried": retried,
        "max_error_at_fresh_points": errors,
    }
    log(
        f"  {name:20s} repulsive table {'x'.join(map(str, mesh[0].shape)):>7s} (log10 Λ {spec.low:g} to "
        f"{spec.top:g}): at {FRESH_POINTS[len(axes)]} fresh points max |error| e_rep "
        f"{errors['restitution_no_attraction']:.1e}, times {errors['repulsive_time']:.1e} rel, "
        f"{retried} solves retried ({time.perf_counter() - t:.0f} s)"
    )
    return arrays, table, meta


def _repulsive_errors(table: RepulsiveTable, exponents) -> dict:
    """The largest error of each field of a repulsive table at random points of its range against
    the ODE: absolute for the restitution, relative for the others."""
    rng = np.random.default_rng(1)
    two_d = len(table.axes) == 2
    count = FRESH_POINTS[len(table.axes)]
    y = rng.uniform(0.0, 1.0, count)
    n = rng.uniform(*table.edges[1], count) if two_d else None
    log_lam = table.spec.log_lam(y, n, np)
    ref, _ = _solve_repulsive(exponents, table.spec, log_lam, np.ones(count) if n is None else n)
    got = table.at(jnp.asarray(y), None if n is None else jnp.asarray(n))
    errors = {}
    for f in REPULSIVE_FIELDS:
        a, b = np.asarray(got[f]), ref[f]
        scale = 1.0 if f.startswith("restitution") else np.abs(b)
        errors[f] = float(np.max(np.abs(a - b) / scale))
    return errors


def _fresh_errors(table: MasterTable, spec: TableSpec, options) -> dict:
    """The largest error of each field at random points of the range served against the ODE:
    absolute for the restitutions, relative for the others."""
    rng = np.random.default_rng(0)
    count = FRESH_POINTS[len(table.axes)]
    x = rng.uniform(*table.edges[0], count)
    n = rng.uniform(*table.edges[1], count) if len(table.axes) == 2 else None
    log_lam = np.asarray(table.log_lam(jnp.asarray(x), None if n is None else jnp.asarray(n)))
    ref, _ = _solve(spec.exponents, log_lam, np.ones(count) if n is None else n, options)
    got = table.at(jnp.asarray(x), None if n is None else jnp.asarray(n))
    errors = {}
    for f in FIELDS:
        a, b = np.asarray(getattr(got, f)), getattr(ref, f)
        scale = 1.0 if f.startswith("restitution") else np.abs(b)
        errors[f] = float(np.max(np.abs(a - b) / scale))
    return errors


def _write_npz(f, arrays: dict) -> None:
    """An .npz (as `np.savez_compressed`) with fixed member times, so that equal arrays give an
    identical file."""
    with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for key in sorted(arrays):
            buffer = io.BytesIO()
            np.lib.format.write_array(buffer, np.asarray(arrays[key]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, buffer.getvalue())


_REPULSIVE_META = {
    "repulsive": "beside each table, its repulsive table: the repulsive phase's fields "
    f"({', '.join(REPULSIVE_FIELDS)}) from below the separation boundary to far beyond it, where "
    "the collision is captured",
    "repulsive_solver": "diffrax Tsit5, rtol 1e-12, atol 1e-14 (dimensionless), max_steps 16384, "
    "max_scaled_time as in its spec; a failed solve solved again at rtol "
    + ", ".join(f"{r:g}" for r in REPULSIVE_RTOLS[1:])
    + " (atol rtol/100)",
}


def add_repulsive_tables(path, out=None, log=print, specs: dict[str, TableSpec] | None = None) -> dict:
    """Build the repulsive tables of `specs` (the bundled ones by default) and write them beside
    the tables of the existing file `path` (to `out`, default `path`): the existing arrays are
    copied unchanged, the metadata extended, so that the file is the one `build_tables` writes,
    without solving the main tables again. Returns the metadata."""
    if not jax.config.jax_enable_x64:
        raise RuntimeError('add_repulsive_tables needs float64: jax.config.update("jax_enable_x64", True)')
    specs = SPECS if specs is None else specs
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    meta["version"] = 3
    meta |= _REPULSIVE_META
    for name, spec in specs.items():
        if spec.repulsive is None or name not in meta["tables"]:
            continue
        table_arrays, _, table_meta = _build_repulsive(name, spec.exponents, spec.repulsive, log)
        arrays = {k: v for k, v in arrays.items() if not k.startswith(f"{name}/repulsive/")} | table_arrays
        meta["tables"][name]["repulsive"] = table_meta
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    out = pathlib.Path(path if out is None else out)
    write_atomic(out, lambda f: _write_npz(f, arrays), binary=True)
    log(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return meta


def build_tables(path, log=print, specs: dict[str, TableSpec] | None = None) -> dict:
    """Tabulate master curves with the ODE solve and write them to `path` (.npz), with their
    provenance, the separation boundary and the interpolation error measured at fresh points.
    The file depends only on the specs and the solver: rebuilding it gives the same bytes.

    **Arguments:**

    - `path`: the `.npz` file to write (atomically); read it back with
        [`load_tables`][jaxcontact.load_tables]`(path)`.
    - `log`: called with each line of progress.
    - `specs`: `{name: TableSpec}` to build instead of the bundled set (e.g. a small grid).

    **Returns:**

    The metadata written with the tables (a dict, as [`table_metadata`][jaxcontact.table_metadata]).

    Needs float64 (`jax.config.update("jax_enable_x64", True)`): it raises `RuntimeError`
    otherwise, as every jaxcontact function that needs it does; it changes no setting itself.
    """
    if not jax.config.jax_enable_x64:
        raise RuntimeError('build_tables needs float64: jax.config.update("jax_enable_x64", True) first')
    bundled = specs is None
    specs = SPECS if specs is None else specs
    options = SolverOptions(**TIGHT, solver=diffrax.Tsit5()).traced(jnp.float64)
    meta = {
        "version": 3,
        "command": "jaxcontact tables --out FILE" if bundled else "build_tables(FILE, specs=...)",
        "jax": jax.__version__,
        "diffrax": diffrax.__version__,
        "solver": "diffrax Tsit5, rtol 1e-12, atol 1e-14 (dimensionless), max_steps 16384",
        "separated": "as the ODE path at its defaults: back at 0 within max_scaled_time "
        f"{BUDGET:g} T at a rebound speed above {RESOLVED:g} v0",
        "fields": list(FIELDS),
        "units": "restitutions dimensionless; times in T = D/v0; max_overlap in D = "
        "(m*v0^2/K)^(1/(1+alpha)); max_force in m*v0^2/D; Lambda = C D^(1+beta) v0^(gamma-2)/m* "
        "(docs/equations.md, Scaling)",
        **_REPULSIVE_META,
        "tables": {},
    }
    arrays = {}
    for name, spec in specs.items():
        table_arrays, meta["tables"][name] = _build_one(name, spec, options, log)
        arrays |= table_arrays
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    path = pathlib.Path(path)
    write_atomic(path, lambda f: _write_npz(f, arrays), binary=True)
    log(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return meta
