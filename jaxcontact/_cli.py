"""The `jaxcontact` command line. Runs in float64 (set here, for the CLI process only)."""

import argparse
import csv
import os
import pathlib
import sys
import tempfile
import time


def _enable_x64():
    import jax

    jax.config.update("jax_enable_x64", True)


def write_atomic(path: pathlib.Path, write) -> None:
    """Write a file through a temporary sibling and a rename, so no half-written file is left."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise


def _demo(args) -> int:
    """Restitution curves of every Table 1 sphere on the SS plate with its Table 3 parameters."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    from ._figures import restitution_curves

    out = pathlib.Path(args.out)
    mats = jc.materials()
    params = jc.particle_wall_parameters()
    wall = mats["SS"]
    report_at = (0.8, 1.6, 2.6)
    v0 = jnp.concatenate([jnp.linspace(0.05, 3.0, args.points), jnp.asarray(report_at)])
    rows, curves, table = [], {}, {}
    print(f"Restitution on the SS 304 plate, {args.points} velocities over 0.05-3 m/s, Table 3 parameters")
    for i, (abbr, sphere) in enumerate(mats.items(), 1):
        p = params[abbr]
        t = time.perf_counter()
        res = jc.collide(p.model(), jc.Contact.sphere_wall(sphere, wall), v0)
        e = np.asarray(res.restitution)
        table[abbr] = e[-len(report_at) :]
        res = jax.tree.map(lambda x: x[: -len(report_at)], res)
        e = e[: -len(report_at)]
        if not bool(np.all(res.separated)):
            print(f"  warning: {abbr}: {int(np.sum(~np.asarray(res.separated)))} collisions did not separate")
        grid = np.asarray(v0[: -len(report_at)])
        curves[abbr] = (grid, e)
        rows += [
            (abbr, float(v), float(x), float(tc), float(tr))
            for v, x, tc, tr in zip(
                grid, e, np.asarray(res.contact_time), np.asarray(res.repulsive_time), strict=True
            )
        ]
        print(
            f"  [{i:2d}/{len(mats)}] {abbr:4s} mu={p.mu:.3g} n={p.n:.2f}  ({time.perf_counter() - t:.1f} s)",
            file=sys.stderr,
        )

    def write(f):
        f.write("# Restitution curves generated from Table 3 of Alizadeh et al. 2013 (not measurements):\n")
        f.write("# each Table 1 sphere on the SS 304 plate, jaxcontact.NonNewtonianDashpot. SI units.\n")
        w = csv.writer(f)
        w.writerow(["abbr", "v0_m_s", "restitution", "contact_time_s", "repulsive_time_s"])
        w.writerows(rows)

    csv_path = out / "restitution_table3.csv"
    write_atomic(csv_path, write)
    png = restitution_curves(
        curves,
        out / "restitution_table3.png",
        title="Restitution on the SS 304 plate, generated from Table 3 (Alizadeh et al. 2013)",
        note="Curves computed by jaxcontact from the paper's fitted (mu, n); not measured data.",
        fitted_range=(0.8, 2.6),
    )
    print(f"\n{'sphere':6s} {'mu':>9s} {'n':>5s}   e(0.8)   e(1.6)   e(2.6)")
    for abbr, at in table.items():
        p = params[abbr]
        print(f"{abbr:6s} {p.mu:9.3g} {p.n:5.2f}   " + "   ".join(f"{x:.6f}" for x in at))
    print(f"\nwrote {csv_path} and {png}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="jaxcontact",
        description="Normal impacts of spheres with DEM contact force models (Alizadeh et al. 2013), in JAX.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo",
        help="restitution curves for every Table 1 sphere on the SS plate (Table 3 parameters)",
        description="Compute restitution against impact velocity (0.05-3 m/s) for every Table 1 sphere on "
        "the stainless steel 304 plate with the paper's Table 3 parameters; write a CSV and a PNG.",
    )
    demo.add_argument("--out", default="out", help="output folder (default: out)")
    demo.add_argument("--points", type=int, default=200, help="velocities per curve (default: 200)")
    demo.set_defaults(func=_demo)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _enable_x64()
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"jaxcontact: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
