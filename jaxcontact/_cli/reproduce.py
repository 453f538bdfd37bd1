"""`jaxcontact reproduce`: the paper's Figs. 2 and 5-12, their data and the reports."""

import pathlib

from .._apps.reproduce import reproduce, reproduction_assumptions
from .common import integer


def add_parser(subparsers) -> None:
    rep = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's Figs. 2 and 5-12 and write report.md / report.html",
        description="Compute every result figure of Alizadeh et al. 2013 from its Tables 1-3, measure the "
        "claim each figure makes, and write the figures (PNG, SVG), their data (CSV) and a report giving "
        "claim, measured numbers and verdict per figure (report.md, and report.html with the figures "
        "embedded). What the paper leaves out (particle/particle sphere properties, the KK/TS parameters, "
        "PP's constants) is replaced by labelled assumptions, printed first. About 40 s on 2 cores.",
    )
    rep.add_argument("--out", default="out", help="output folder (default: out)")
    rep.add_argument("--points", type=integer(2), default=120, help="velocities per curve (default: 120)")
    rep.set_defaults(func=run)


def run(args) -> int:
    """Print the assumptions, reproduce, and print each figure's verdict."""
    print(
        "Reproducing Alizadeh, Bertrand & Chaouki (2013) from its Tables 1-3. Assumptions "
        "(what the paper does not give):"
    )
    for a in reproduction_assumptions():
        print(f"  - {a}")
    result = reproduce(args.out, points=args.points)
    print(f"\n{'figure':8s} {'verdict':18s} claim")
    for c in result.checks:
        print(f"{c.figure:8s} {c.verdict:18s} {c.claim}")
    out = pathlib.Path(args.out)
    print(
        f"\nwrote {out / 'report.md'}, {out / 'report.html'}, figures in {out / 'figures'}, "
        f"data in {out / 'data'} ({result.seconds:.0f} s)"
    )
    return 0
