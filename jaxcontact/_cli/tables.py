"""`jaxcontact tables`: regenerate the master-curve tables with the ODE solve."""

from .._master.build import build_tables


def add_parser(subparsers) -> None:
    tables = subparsers.add_parser(
        "tables",
        help="regenerate the master-curve tables (data/master_tables.npz) with the ODE solve",
        description="Tabulate restitution, contact times, peak overlap and force of each model as "
        "functions of its dimensionless damping group (and n) with tight ODE solves, up to where the "
        "collision stops separating (found by bisection); write an .npz with its provenance and the "
        "interpolation error measured at fresh random points. The same command rebuilds the bundled "
        "file byte for byte.",
    )
    tables.add_argument("--out", default="data/master_tables.npz", help="the .npz to write")
    tables.set_defaults(func=run)


def run(args) -> int:
    """Tabulate, printing the progress lines of `build_tables`."""
    print(f"Tabulating the master curves (tight ODE solves, float64) into {args.out}")
    build_tables(args.out, log=lambda line: print(line, flush=True))
    return 0
