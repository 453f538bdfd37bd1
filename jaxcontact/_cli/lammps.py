"""`jaxcontact lammps`: a LAMMPS input snippet (`include`-able) for a model and its contacts."""

import importlib.metadata
import pathlib
import sys

from .._util.files import write_atomic
from ..lammps import Friction, LammpsNotInstalled, pair_commands, PluginBuildError, wall_commands
from .common import add_contact_arguments, bodies, command_line, model as model_from_args, MODELS

PLANES = ("xplane", "yplane", "zplane")


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "lammps",
        help="write the LAMMPS commands (an include-able snippet) of a model and its contacts",
        description="Write the LAMMPS commands (units si, atom_style sphere) under which spheres collide as "
        "jaxcontact computes: pair_style granular / fix wall/gran with explicit coefficients for "
        "kuwabara-kono, lee-herrmann and hertz, the jaxcontact plugin (pair_style jc/powerlaw, fix "
        'jc/wall/powerlaw; built on first use, needs pip install "jaxcontact[lammps]" and g++) for '
        "nonnewtonian and tsuji. With --sphere: the sphere/sphere contact of every atom type and the sphere "
        "on the --wall plate; with --pair A B: types 1 (A) and 2 (B). Example: jaxcontact lammps --sphere "
        "LCS --wall SS --out in.contact, then 'include in.contact' after create_box. Exit status 0, 1 if "
        "the plugin did not build, 2 for bad input.",
    )
    add_contact_arguments(p)
    p.add_argument(
        "--model", choices=list(MODELS) + ["hertz"], default="nonnewtonian", help="default: nonnewtonian"
    )
    p.add_argument("--mu", type=float, help="mu, N m^-1 (m/s)^-n (default: Table 3 for --sphere on SS)")
    p.add_argument("--n", type=float, help="power-law index n (default: Table 3)")
    p.add_argument(
        "--damping", type=float, help="damping C of kuwabara-kono, tsuji or lee-herrmann, SI units"
    )
    p.add_argument(
        "--limit-damping",
        action="store_true",
        help="clip the force at 0 where it would attract (LAMMPS's limit_damping): restitution is then "
        "jaxcontact's restitution_no_attraction",
    )
    p.add_argument("--plane", choices=PLANES, default="zplane", help="the wall's normal (default zplane)")
    p.add_argument("--lo", type=float, default=0.0, help="the wall's position on that axis, m (default 0)")
    p.add_argument(
        "--soften",
        type=float,
        metavar="E",
        help="soften every material's Young's modulus to E (Pa) and re-calibrate the damping so that "
        "e(v0) over --velocities is kept (refused where it cannot be kept within 1e-3)",
    )
    p.add_argument(
        "--velocities",
        type=float,
        nargs=2,
        metavar=("LO", "HI"),
        help="with --soften: the impact velocities (m/s) over which to keep e, e.g. your data's range",
    )
    p.add_argument(
        "--friction",
        type=float,
        metavar="MU",
        help="Coulomb friction MU with Mindlin's tangential spring (8 G* from the materials) beside the "
        "normal force; default: frictionless",
    )
    p.add_argument(
        "--tangential-damping",
        type=float,
        default=0.0,
        metavar="XT",
        help="with --friction: the tangential dashpot, XT times the normal one (default 0)",
    )
    p.add_argument(
        "--rolling",
        type=float,
        nargs=3,
        metavar=("MUR", "KR", "GR"),
        help="with --friction: rolling resistance MUR with a spring KR (N/m) and a dashpot GR (N s/m)",
    )
    p.add_argument("--out", required=True, help="the snippet to write, e.g. in.contact")
    p.set_defaults(func=run)


def snippet(args) -> str:
    """The commented snippet: provenance, how to use it, then the commands."""
    sphere, other, pair, described = bodies(args)
    the_model, source = model_from_args(args)
    limit = args.limit_damping
    convention = (
        "limit_damping: the force is clipped at 0 where it would attract, so LAMMPS's restitution is "
        "jaxcontact's restitution_no_attraction"
        if limit
        else "no limit_damping: attractive dashpot forces are kept, so LAMMPS's restitution is "
        "jaxcontact's restitution"
    )
    version = importlib.metadata.version("jaxcontact")
    head = [
        f"LAMMPS input snippet written by jaxcontact {version}: {command_line()}",
        "Units: units si (m, kg, s, N, Pa). Needs atom_style sphere; use it after create_box:",
        f"  include {pathlib.Path(args.out).name}",
        f"Model: {source}.",
        f"Contact: {described}.",
        f"Convention: {convention}.",
        _friction_line(args),
        "Hertz's K = 4/3 E* sqrt(R*) is computed per contact from its own radii (spheres of any size of",
        "these materials may share a type), except that Kuwabara-Kono's eta0 is computed for these",
        "materials' radii and masses: with it, give spheres of another size their own type.",
    ]
    soft = dict(youngs_modulus=args.soften, velocity_range=args.velocities, friction=_friction(args))
    if args.soften is not None and args.velocities:
        head.append(
            f"Softened: every material's E = {args.soften:g} Pa; damping re-calibrated so that e(v0) over "
            f"{args.velocities[0]:g}-{args.velocities[1]:g} m/s is kept (per contact: the comments below)."
        )
    if pair:
        body = pair_commands(the_model, sphere, other, limit_damping=limit, **soft)
        head.append(f"Atom types: 1 = {args.pair[0]}, 2 = {args.pair[1]} (and their cross pair).")
    else:
        body = pair_commands(the_model, sphere, limit_damping=limit, **soft)
        body += wall_commands(
            the_model, sphere, other, plane=args.plane, lo=args.lo, limit_damping=limit, **soft
        )
        head.append(
            f"Every atom type is the sphere; the {args.wall} wall is a {args.plane} at {args.lo:g} m "
            "(fix jc_wall)."
        )
        if args.model == "nonnewtonian" and args.mu is None:
            head.append("Table 3 holds particle/wall parameters: the sphere/sphere contacts use them too.")
    return "".join(f"# {line}\n" for line in head) + body


def _friction(args) -> Friction | None:
    """The `Friction` of --friction, --tangential-damping and --rolling (`ValueError` for bad ones)."""
    if args.friction is None:
        if args.rolling is not None or args.tangential_damping:
            raise ValueError("--rolling and --tangential-damping need --friction MU")
        return None
    rolling = {}
    if args.rolling is not None:
        rolling = dict(zip(("rolling_mu", "rolling_stiffness", "rolling_damping"), args.rolling, strict=True))
    return Friction(mu=args.friction, damping=args.tangential_damping, **rolling)


def _friction_line(args) -> str:
    if args.friction is None:
        return (
            "Frictionless, normal force only (--friction MU adds Coulomb friction and a tangential spring)."
        )
    return (
        f"Friction: Coulomb mu = {args.friction:g} with Mindlin's tangential spring (ASSUMED: your value, "
        "not calibrated here); the Coulomb limit sees the whole normal force."
    )


def run(args) -> int:
    """Write the snippet atomically. 0, 1 if the plugin did not build, 2 for bad input."""
    try:
        text = snippet(args)
    except LammpsNotInstalled as exc:
        print(f"jaxcontact: error: {exc}", file=sys.stderr)
        return 2
    except PluginBuildError as exc:
        print(f"jaxcontact: error: {exc}", file=sys.stderr)
        return 1
    write_atomic(pathlib.Path(args.out), lambda f: f.write(text))
    print(f"wrote {args.out}")
    return 0
