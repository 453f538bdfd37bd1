"""`jaxcontact identifiability`: how well restitution over a velocity range pins down (μ, n)."""

import jax.numpy as jnp
import numpy as np

from .._inference.identifiability import design_grid, identifiability
from .._physics.models import NonNewtonianDashpot
from .common import add_contact_arguments, contact, integer, nonnewtonian_parameters, positive


def add_parser(subparsers) -> None:
    ident = subparsers.add_parser(
        "identifiability",
        help="how well restitution over a velocity range pins down (mu, n): a map and a table",
        description="The Gauss-Newton standard errors of (ln mu, n) from restitution measured between "
        "a lowest and a highest velocity, over a grid of both, on the master curve.",
    )
    add_contact_arguments(ident)
    ident.add_argument("--mu", type=float, help="mu, N m^-1 (m/s)^-n (default: Table 3)")
    ident.add_argument("--n", type=float, help="power-law index n (default: Table 3)")
    ident.add_argument(
        "--sigma", type=positive, default=0.01, help="restitution standard error (default 0.01)"
    )
    ident.add_argument("--points", type=integer(2), default=12, help="measurements per design (default 12)")
    ident.add_argument("--v-min", type=positive, default=0.05, help="lowest velocity of the map, m/s")
    ident.add_argument("--v-max", type=positive, default=20.0, help="highest velocity of the map, m/s")
    ident.add_argument("--plot", help="write the map (PNG and SVG) here")
    ident.set_defaults(func=run)


def run(args) -> int:
    """Print the standard errors for a few velocity spans; write the map over (v_low, v_high)."""
    the_contact, described = contact(args)
    mu, n, source = nonnewtonian_parameters(args)
    model = NonNewtonianDashpot(mu, n)
    grid = design_grid(args.v_min, args.v_max, args.points)
    print(f"NonNewtonianDashpot(mu={mu:g}, n={n:g}), {source}; {described}")
    print(
        f"{args.points} restitution measurements, sigma = {args.sigma:g}, log-spaced between v_low and v_high"
    )
    print(f"{'v_low (m/s)':>12s} {'v_high (m/s)':>13s} {'se(n)':>10s} {'se(mu)/mu':>10s} {'corr':>7s}")
    ellipses = {}
    for a, b in [(0.8, 2.6), (0.5, 5.0), (0.1, 10.0), (args.v_min, args.v_max)]:
        one = identifiability(model, the_contact, jnp.geomspace(a, b, args.points), sigma=args.sigma)
        se = np.asarray(one.standard_errors)
        print(f"{a:12.4g} {b:13.4g} {se[1]:10.3g} {se[0]:10.3g} {float(one.correlation):7.3f}")
        ellipses[f"{a:g}-{b:g} m/s"] = np.asarray(one.covariance)
    if args.plot:
        from .._apps.figures import identifiability_map

        ident = identifiability(model, the_contact, jnp.asarray(grid.designs), sigma=args.sigma)
        identifiability_map(
            grid.velocities,
            grid.velocities,
            np.where(grid.valid, np.asarray(ident.standard_errors[..., 1]), np.nan),
            np.where(grid.valid, np.asarray(ident.condition_number), np.nan),
            args.plot,
            title=f"How well restitution data pin down n: NonNewtonianDashpot(mu={mu:.3g}, n={n:.2f}), "
            f"{described}",
            note=f"Gauss-Newton information of {args.points} measurements with sigma = {args.sigma:g}, "
            f"computed on the master curve; parameters: {source}.",
            ellipses=ellipses,
        )
        print(f"wrote {args.plot}")
    return 0
