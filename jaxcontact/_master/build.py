"""Building the master tables with the ODE solve itself: tight tolerances, batched, with the
interpolation error measured at every cell's centre (points not in the table)."""

import datetime
import json
import pathlib
import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .._solve.options import SolverOptions
from .._solve.phases import solve_scaled
from .._solve.problem import Scaled
from .._util.arrays import pad
from .._util.files import write_atomic
from .tables import FIELDS, make_table, MasterValues, N0, SKEW, SPECS, TableSpec

TIGHT = dict(rtol=1e-12, atol=1e-14, max_steps=4096)


def _grid(lo, hi, step):
    return np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)


def _solve_grid(exponents, log_lam, n, options) -> tuple[MasterValues, np.ndarray]:
    """The dimensionless fields at each (log10 Λ, n) by the ODE solve (batched, float64), and
    whether each collision separated."""
    alpha, beta, gamma = exponents

    @jax.jit
    def run(x, g):
        def one(x, g):
            problem = Scaled(alpha, beta, g if gamma is None else gamma, 10.0**x)
            s = solve_scaled(problem, options, jnp.float64)
            return MasterValues(*(getattr(s, f) for f in FIELDS)), s.separated

        return jax.lax.map(lambda a: jax.vmap(one)(*a), (x, g), batch_size=None)

    x, g = (np.asarray(a, float).reshape(-1) for a in (log_lam, n))
    width = 256
    size = -(-x.size // width) * width
    xs, gs = (pad(a, size).reshape(-1, width) for a in (x, g))
    out = run(jnp.asarray(xs), jnp.asarray(gs))
    return jax.tree.map(lambda a: np.asarray(a).reshape(-1)[: x.size], out)


def _points(spec: TableSpec, axes):
    """(first-axis coordinate u as log10 Λ, γ) on the mesh of `axes`, and the mesh's shape."""
    mesh = np.meshgrid(*axes, indexing="ij")
    if spec.n_axis is None:
        return mesh[0], np.ones_like(mesh[0]), mesh
    return mesh[0] + SKEW * (mesh[1] - N0), mesh[1], mesh


def _build_one(name: str, spec: TableSpec, options, log):
    """(the arrays to store, the table's metadata) for one table."""
    t = time.perf_counter()
    axes = [_grid(*spec.axis)] + ([] if spec.n_axis is None else [_grid(*spec.n_axis)])
    log_lam, gamma, mesh = _points(spec, axes)
    out, separated = _solve_grid(spec.exponents, log_lam, gamma, options)
    if not np.all(separated):
        raise RuntimeError(f"{name}: {int(np.sum(~separated))} table points did not separate")
    values = {f: getattr(out, f).reshape(mesh[0].shape) for f in FIELDS}
    edges = spec.edges + (0.0,) * (len(axes) - len(spec.edges))
    table = make_table(name, spec.exponents, axes, values, edges)
    # Accuracy: every cell's centre (log10 Λ, and n) against the ODE.
    centres = [0.5 * (a[1:] + a[:-1]) for a in axes]
    centres = [c[(c >= lo) & (c <= hi)] for c, (lo, hi) in zip(centres, table.bounds, strict=True)]
    c_lam, c_gamma, c_mesh = _points(spec, centres)
    ref, _ = _solve_grid(spec.exponents, c_lam, c_gamma, options)
    got = table(jnp.asarray(c_lam), None if spec.n_axis is None else jnp.asarray(c_mesh[1]))
    errors = {
        f: float(np.max(np.abs(np.asarray(getattr(got, f)) - getattr(ref, f).reshape(c_lam.shape))))
        for f in FIELDS
    }
    arrays = {f"{name}/{a}": x for a, x in zip(["log10_lambda", "n"], axes, strict=False)}
    arrays |= {f"{name}/{f}": values[f] for f in FIELDS}
    meta = {
        "exponents": list(spec.exponents),
        "axes": ["log10_lambda"] + ([] if spec.n_axis is None else ["n"]),
        "first_axis": "log10 Lambda" if spec.n_axis is None else f"log10 Lambda - {SKEW} (n - {N0})",
        "shape": list(mesh[0].shape),
        "range_served": [list(b) for b in table.bounds],
        "max_error_at_cell_centres": errors,
    }
    log(
        f"  {name:20s} grid {'x'.join(map(str, mesh[0].shape)):>7s}: max |error| at cell centres "
        f"e {errors['restitution']:.1e}, contact time {errors['contact_time']:.1e} T "
        f"({time.perf_counter() - t:.0f} s)"
    )
    return arrays, meta


def build_tables(path, log=print, specs: dict[str, TableSpec] | None = None) -> dict:
    """Tabulate master curves with the ODE solve and write them to `path` (.npz), with their
    provenance and the interpolation error measured at every cell's centre.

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
    specs = SPECS if specs is None else specs
    options = SolverOptions(**TIGHT, solver=diffrax.Tsit5()).traced(jnp.float64)
    meta = {
        "version": 1,
        "command": "jaxcontact tables --out " + str(path),
        "created": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "jax": jax.__version__,
        "solver": "diffrax Tsit5, rtol 1e-12, atol 1e-14 (dimensionless), max_steps 4096",
        "fields": list(FIELDS),
        "units": "restitutions dimensionless; times in T = D/v0; max_overlap in D = "
        "(m*v0^2/K)^(1/(1+alpha)); max_force in m*v0^2/D; Lambda = C D^(1+beta) v0^(gamma-2)/m* "
        "(docs/equations.md, Scaling)",
        "tables": {},
    }
    arrays = {}
    for name, spec in specs.items():
        table_arrays, meta["tables"][name] = _build_one(name, spec, options, log)
        arrays |= table_arrays
    arrays["meta"] = np.array(json.dumps(meta))
    path = pathlib.Path(path)
    write_atomic(path, lambda f: np.savez_compressed(f, **arrays), binary=True)
    log(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
    return meta
