"""`jaxcontact curve`: one restitution curve, with both contact times and the impulses."""

import sys

import jax.numpy as jnp
import numpy as np

from .._collide import collide
from .._util.files import write_csv
from .common import (
    add_contact_arguments,
    add_parameter_arguments,
    command_line,
    contact,
    model as model_from_args,
    MODELS,
    to_numpy,
    velocities,
)


def add_parser(subparsers) -> None:
    curve = subparsers.add_parser(
        "curve",
        help="one restitution curve: e, both contact times and the impulses against v0",
        description="Simulate the impact at each velocity and print the restitution, the contact time "
        "(until the overlap is back at 0), the repulsive time (until the force first turns attractive) and "
        "the repulsive and attractive impulses. Example: jaxcontact curve --sphere SS --wall SS --model "
        "nonnewtonian --mu 1.74e5 --n 1.48 --v 0.05:3:200 --csv curve.csv --plot curve.png. Without --mu/--n "
        "the non-Newtonian model takes Table 3's parameters for the sphere. Exit status 0, 1 if some "
        "collision did not separate, 2 for bad input.",
    )
    add_contact_arguments(curve)
    curve.add_argument(
        "--model", choices=list(MODELS) + ["hertz"], default="nonnewtonian", help="default: nonnewtonian"
    )
    add_parameter_arguments(curve, velocities="0.05:3:200")
    curve.add_argument(
        "--damping", type=float, help="damping C of kuwabara-kono, tsuji or lee-herrmann, SI units"
    )
    curve.add_argument("--csv", help="write the table as CSV here")
    curve.add_argument("--plot", help="write a PNG (and SVG) of restitution, times and impulse ratio here")
    curve.set_defaults(func=run)


def run(args) -> int:
    """Print the table, write the CSV and the plot asked for. 0, or 1 if some collision did not separate."""
    the_contact, described = contact(args)
    model, source = model_from_args(args)
    v0 = velocities(args.v)
    print(f"{source}; {described}")
    res = to_numpy(collide(model, the_contact, jnp.asarray(v0)))
    print(
        f"{'v0 (m/s)':>10s} {'e':>10s} {'t_contact (s)':>14s} {'t_repulsive (s)':>15s} "
        f"{'P_rep (N s)':>12s} {'P_att (N s)':>12s}"
    )
    for i in range(v0.size):
        flag = "" if res.separated[i] else "  (did not separate)"
        print(
            f"{v0[i]:10.5g} {res.restitution[i]:10.6f} {res.contact_time[i]:14.6e} "
            f"{res.repulsive_time[i]:15.6e} "
            f"{res.impulse_repulsive[i]:12.5e} {res.impulse_attractive[i]:12.5e}{flag}"
        )
    if not np.all(res.separated):
        print(
            f"warning: {int(np.sum(~res.separated))} collisions did not separate within the budget",
            file=sys.stderr,
        )
    if args.csv:
        columns = {
            "v0_m_s": v0,
            "restitution": res.restitution,
            "contact_time_s": res.contact_time,
            "repulsive_time_s": res.repulsive_time,
            "impulse_repulsive_N_s": res.impulse_repulsive,
            "impulse_attractive_N_s": res.impulse_attractive,
            "max_overlap_m": res.max_overlap,
            "max_force_N": res.max_force,
            "separated": res.separated,
        }
        comments = [f"jaxcontact curve: {source}; {described}. SI units.", f"command: {command_line()}"]
        write_csv(args.csv, columns, comments)
        print(f"wrote {args.csv}")
    if args.plot:
        _plot(args.plot, v0, res, source, described)
        print(f"wrote {args.plot}")
    return 0 if bool(np.all(res.separated)) else 1


def _plot(path, v0, res, source, described) -> None:
    """Restitution, both contact times and the impulse ratio against v0 (a PNG and an SVG)."""
    from .._apps.figures import panels

    spec = lambda y, label, scale=1.0: dict(  # noqa: E731
        xlabel="impact velocity $v_0$ (m/s)",
        ylabel=label,
        lines=[dict(x=v0, y=np.asarray(y) * scale)],
        legend=False,
    )
    panels(
        path,
        [
            dict(spec(res.restitution, "coefficient of restitution $e$ (-)"), title="restitution"),
            dict(
                spec(res.contact_time, "time (µs)", 1e6),
                title="contact time (until δ = 0)",
                lines=[
                    dict(x=v0, y=res.contact_time * 1e6, label="until δ = 0"),
                    dict(x=v0, y=res.repulsive_time * 1e6, label="repulsive", ls="--"),
                ],
                legend="best",
            ),
            dict(
                spec(
                    res.impulse_attractive / np.maximum(res.impulse_repulsive, 1e-300),
                    "$P_{att}/P_{rep}$ (-)",
                ),
                title="attractive / repulsive impulse",
            ),
        ],
        title=f"{source}",
        note=described,
    )
