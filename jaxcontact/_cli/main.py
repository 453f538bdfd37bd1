"""The `jaxcontact` parser, assembled from the commands' modules, and `main`."""

import argparse
import sys

from . import cache, curve, demo, fit, generate, identifiability, lammps, posterior, reproduce, tables, warmup
from .common import enable_x64, Parser

# In the order `jaxcontact --help` lists them.
COMMANDS = (demo, fit, posterior, curve, reproduce, generate, tables, identifiability, lammps, warmup, cache)


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser: each command's module adds its subcommand (`add_parser`)."""
    parser = Parser(
        prog="jaxcontact",
        description="Normal impacts of spheres with DEM contact force models (Alizadeh et al. 2013), in JAX. "
        "SI units throughout; computations in float64.",
        epilog="examples:\n"
        "  jaxcontact demo --out out                  restitution of every Table 1 sphere on the SS plate\n"
        "  jaxcontact reproduce --out out             the paper's Figs. 2, 5-12 and a report (about 40 s)\n"
        "  jaxcontact curve --sphere SS --mu 1.74e5 --n 1.48 --v 0.05:3:200 --plot curve.png\n"
        "  jaxcontact fit data/example_LCS_on_SS_generated_from_table3.csv --sphere LCS --plot fit.png\n"
        "  jaxcontact posterior data/example_LCS_on_SS_generated_from_table3.csv --sphere LCS --plot p.png\n"
        "  jaxcontact generate --sphere LCS --v 0.8:2.6:12 --sigma 0.005 --out generated.csv\n"
        "  jaxcontact lammps --sphere LCS --wall SS --out in.contact   LAMMPS commands of the Table 3 model\n"
        "  jaxcontact warmup                          compile the common calls once, for later processes\n"
        "  jaxcontact cache info                      where compiled executables are kept, and their size\n"
        "Run 'jaxcontact COMMAND --help' for each command's options. Table 1 spheres: SS LCS BR CS Ti Al GB "
        "NY AC DE CE.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    subparsers = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(subparsers)
    return parser


def main(argv=None) -> int:
    """Run the command in `argv` (default: `sys.argv[1:]`) in float64, enabled here once for the
    process before the command runs. Returns the exit status: the command's (0 on success), or 2
    for bad input, reported as one line on stderr."""
    args = build_parser().parse_args(argv)
    enable_x64()
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"jaxcontact: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
