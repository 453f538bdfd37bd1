"""What the commands share: the parser class, argument types and groups, the contact and the
non-Newtonian parameters from the arguments, the loss-history printer, and float64."""

import argparse
import sys

import jax
import numpy as np

from .._physics.contact import Contact
from .._physics.materials import Material, material
from .._physics.models import Hertz, KuwabaraKono, LeeHerrmann, NonNewtonianDashpot, Tsuji
from .._physics.paper import particle_wall_parameters


class Parser(argparse.ArgumentParser):
    """argparse, with usage errors as one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def enable_x64() -> None:
    """Computations in float64: the command line owns its process, so it sets this once, at start."""
    jax.config.update("jax_enable_x64", True)


def integer(minimum: int):
    """An argparse type: an integer ≥ `minimum`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {text!r}")
        return value

    return parse


def positive(text: str) -> float:
    """An argparse type: a finite float > 0."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


# --model choices and their classes.
MODELS = {
    "nonnewtonian": NonNewtonianDashpot,
    "kuwabara-kono": KuwabaraKono,
    "tsuji": Tsuji,
    "lee-herrmann": LeeHerrmann,
}


def velocities(text: str) -> np.ndarray:
    """'a:b:n' -> n evenly spaced velocities from a to b (m/s); 'a,b,c' -> those."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            out = np.linspace(float(a), float(b), int(n))
        else:
            out = np.array([float(x) for x in text.split(",")])
    except ValueError:
        raise ValueError(f"--v must be 'start:stop:count' or 'v1,v2,...' in m/s, got {text!r}") from None
    if out.size == 0 or not np.all(np.isfinite(out) & (out > 0)):
        raise ValueError(f"--v must give positive finite velocities in m/s, got {text!r}")
    return out


# Material fields the command line can set, and their flags.
_OVERRIDES = (
    ("radius", "radius"),
    ("density", "density"),
    ("youngs_modulus", "youngs"),
    ("poisson_ratio", "poisson"),
)


def add_contact_arguments(p) -> None:
    """--sphere, --wall, --pair and the sphere's property overrides (SI units)."""
    g = p.add_argument_group("contact (SI units)")
    g.add_argument(
        "--sphere", help="the sphere: a Table 1 abbreviation (e.g. LCS), or omit and give all overrides"
    )
    g.add_argument("--wall", default="SS", help="the plate: a Table 1 abbreviation (default: SS)")
    g.add_argument("--pair", nargs=2, metavar=("A", "B"), help="two Table 1 spheres colliding instead")
    g.add_argument("--radius", type=float, help="sphere radius, m (overrides Table 1)")
    g.add_argument("--density", type=float, help="sphere density, kg/m^3")
    g.add_argument("--youngs", type=float, help="sphere Young's modulus, Pa")
    g.add_argument("--poisson", type=float, help="sphere Poisson ratio")


def add_parameter_arguments(p, velocities: str) -> None:
    """--mu, --n (the non-Newtonian dashpot, default Table 3) and --v (the impact velocities)."""
    p.add_argument("--mu", type=float, help="mu, N m^-1 (m/s)^-n (default: Table 3 for --sphere on SS)")
    p.add_argument("--n", type=float, help="power-law index n (default: Table 3)")
    p.add_argument(
        "--v",
        default=velocities,
        help=f"velocities, start:stop:count or v1,v2,... m/s (default {velocities})",
    )


def _overrides(args) -> dict:
    """The sphere properties given on the command line, by Material field (SI units)."""
    return {field: getattr(args, flag) for field, flag in _OVERRIDES if getattr(args, flag) is not None}


def bodies(args) -> tuple[Material, Material, bool, str]:
    """(sphere, other, whether the other is a sphere, a description), from --sphere/--wall/--pair
    and the overrides: the sphere on the --wall plate, or the two spheres of --pair."""
    given = _overrides(args)
    if args.pair:
        if args.sphere or given:
            raise ValueError(
                "--pair takes two Table 1 spheres; it cannot be combined with --sphere or overrides"
            )
        a, b = (material(x) for x in args.pair)
        described = f"{args.pair[0]} sphere on {args.pair[1]} sphere (Table 1 properties)"
        return a, b, True, described
    if args.sphere:
        sphere = material(args.sphere)
        fields = dict(
            youngs_modulus=sphere.youngs_modulus,
            poisson_ratio=sphere.poisson_ratio,
            density=sphere.density,
            radius=sphere.radius,
        )
        name = args.sphere
    else:
        missing = [f"--{flag}" for field, flag in _OVERRIDES if field not in given]
        if missing:
            raise ValueError(
                "give --sphere ABBR (a Table 1 sphere), or all of --radius --density --youngs --poisson; "
                f"missing {' '.join(missing)}"
            )
        fields, name = {}, "custom"
    fields.update(given)
    sphere = Material(name=name, **fields)
    wall = material(args.wall)
    changed = f" with {', '.join(f'{k}={v:g}' for k, v in given.items())} (SI)" if given else ""
    return sphere, wall, False, f"{name} sphere{changed} on {args.wall} plate"


def contact(args) -> tuple[Contact, str]:
    """The Contact and a description of it, from --sphere/--wall/--pair and the overrides."""
    a, b, pair, described = bodies(args)
    return (Contact.sphere_sphere(a, b) if pair else Contact.sphere_wall(a, b)), described


def nonnewtonian_parameters(args) -> tuple[float, float, str]:
    """(mu, n, where they came from): --mu and --n, or Table 3 for a Table 1 sphere on the SS plate."""
    if args.mu is not None and args.n is not None:
        return args.mu, args.n, "parameters given on the command line"
    if (
        args.pair
        or args.wall != "SS"
        or not args.sphere
        or any(x is not None for x in (args.radius, args.density, args.youngs, args.poisson))
    ):
        raise ValueError(
            "give --mu and --n: Table 3 holds parameters only for Table 1 spheres on the SS plate"
        )
    table = particle_wall_parameters()[args.sphere]
    mu = table.mu if args.mu is None else args.mu
    n = table.n if args.n is None else args.n
    return (
        mu,
        n,
        "Table 3 of Alizadeh et al. 2013" if (args.mu, args.n) == (None, None) else "Table 3 and --mu/--n",
    )


def model(args):
    """The force model of `--model` with its parameters (`--mu`/`--n` or `--damping`, SI units),
    and a description of where they came from. `ValueError` for a parameter the model does not take."""
    if args.model == "nonnewtonian":
        if args.damping is not None:
            raise ValueError(
                "--damping is for the other models; the non-Newtonian dashpot takes --mu and --n"
            )
        mu, n, source = nonnewtonian_parameters(args)
        return NonNewtonianDashpot(mu, n), f"NonNewtonianDashpot(mu={mu:g}, n={n:g}), {source}"
    if args.mu is not None or args.n is not None:
        raise ValueError(
            f"--mu and --n are for the non-Newtonian dashpot; --model {args.model} takes --damping"
        )
    if args.model == "hertz":
        if args.damping is not None:
            raise ValueError("--model hertz is elastic: it takes no --damping")
        return Hertz(), "Hertz (elastic)"
    if args.damping is None:
        raise ValueError(f"--model {args.model} needs --damping (SI units)")
    cls = MODELS[args.model]
    return cls(args.damping), f"{cls.__name__}(damping={args.damping:g}) given on the command line"


def print_history(history) -> None:
    """A fit's loss at each iteration (`Calibration.loss_history`, NaN past the last), one line each
    on stderr. (Printed after the fit, not by a callback inside it: a compiled fit with a Python
    callback could not be kept in jaxcontact's cache.)"""
    for k, loss in enumerate(np.asarray(history).reshape(-1)):
        if np.isnan(loss):
            break
        print(f"  iteration {k + 1:3d}: loss {float(loss):.6g}", file=sys.stderr)


def to_numpy(tree):
    """Device arrays to host numpy arrays (cheap printing and JSON)."""
    return jax.tree.map(lambda x: np.asarray(x) if isinstance(x, jax.Array) else x, tree)


def command_line() -> str:
    """The command as typed, for the provenance comments of the files written."""
    return "jaxcontact " + " ".join(sys.argv[1:])
