"""`jaxcontact demo`: the Table 3 restitution curves of every Table 1 sphere on the SS plate."""

import pathlib
import sys

import numpy as np

from .._apps.curves import table3_curves
from .._util.files import write_csv
from .common import integer


def add_parser(subparsers) -> None:
    demo = subparsers.add_parser(
        "demo",
        help="restitution curves for every Table 1 sphere on the SS plate (Table 3 parameters)",
        description="Compute restitution against impact velocity (0.05-3 m/s) for every Table 1 sphere on "
        "the stainless steel 304 plate with the paper's Table 3 parameters; write a CSV and a PNG.",
    )
    demo.add_argument("--out", default="out", help="output folder (default: out)")
    demo.add_argument("--points", type=integer(2), default=200, help="velocities per curve (default: 200)")
    demo.set_defaults(func=run)


def run(args) -> int:
    """Compute the curves, print the restitution at the reported velocities, write CSV and plot."""
    from .._apps.figures import restitution_curves

    out = pathlib.Path(args.out)
    print(f"Restitution on the SS 304 plate, {args.points} velocities over 0.05-3 m/s, Table 3 parameters")
    curves = table3_curves(args.points, log=lambda line: print(line, file=sys.stderr))
    v0, separated = np.asarray(curves.v0), np.asarray(curves.separated)
    for abbr, ok in zip(curves.names, separated, strict=True):
        if not np.all(ok):
            print(f"  warning: {abbr}: {int(np.sum(~ok))} collisions did not separate")
    csv_path = write_csv(
        out / "restitution_table3.csv",
        {
            "abbr": np.repeat(curves.names, v0.size),
            "v0_m_s": np.tile(v0, len(curves.names)),
            "restitution": curves.restitution,
            "contact_time_s": curves.contact_time,
            "repulsive_time_s": curves.repulsive_time,
        },
        comments=[
            "Restitution curves generated from Table 3 of Alizadeh et al. 2013 (not measurements):",
            "each Table 1 sphere on the SS 304 plate, jaxcontact.NonNewtonianDashpot. SI units.",
        ],
    )
    png = restitution_curves(
        {abbr: (v0, np.asarray(e)) for abbr, e in zip(curves.names, curves.restitution, strict=True)},
        out / "restitution_table3.png",
        title="Restitution on the SS 304 plate, generated from Table 3 (Alizadeh et al. 2013)",
        note="Curves computed by jaxcontact from the paper's fitted (mu, n); not measured data.",
        fitted_range=(0.8, 2.6),
    )
    reported = np.asarray(curves.reported)
    print(f"\n{'sphere':6s} {'mu':>9s} {'n':>5s}   e(0.8)   e(1.6)   e(2.6)")
    for abbr, mu, n, at in zip(curves.names, curves.mu, curves.n, reported, strict=True):
        print(f"{abbr:6s} {mu:9.3g} {n:5.2f}   " + "   ".join(f"{x:.6f}" for x in at))
    print(f"\nwrote {csv_path} and {png}")
    return 0
