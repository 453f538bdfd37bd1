"""`jaxcontact generate`: restitution 'data' generated from the non-Newtonian dashpot, labelled so."""

import pathlib
import sys

import jax.numpy as jnp
import numpy as np

from .._collide import collide
from .._physics.models import NonNewtonianDashpot
from .._util.files import write_atomic
from .._util.restitution_data import write_restitution
from .common import (
    add_contact_arguments,
    add_parameter_arguments,
    command_line,
    contact,
    nonnewtonian_parameters,
    positive,
    velocities,
)


def add_parser(subparsers) -> None:
    gen = subparsers.add_parser(
        "generate",
        help="write restitution data GENERATED from the model (e.g. from Table 3), labelled as such",
        description="Compute restitution with the non-Newtonian dashpot model at given velocities, "
        "optionally add Gaussian noise, and write a CSV that jaxcontact fit reads. The file says in its "
        "comments that it is generated, not measured.",
    )
    add_contact_arguments(gen)
    add_parameter_arguments(gen, velocities="0.8:2.6:12")
    gen.add_argument("--sigma", type=positive, help="standard deviation of Gaussian noise added to e")
    gen.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    gen.add_argument("--out", required=True, help="CSV file to write")
    gen.set_defaults(func=run)


def run(args) -> int:
    """Write the generated restitution in the format `jaxcontact fit` reads (v0 in m/s)."""
    the_contact, described = contact(args)
    mu, n, source = nonnewtonian_parameters(args)
    v0 = velocities(args.v)
    e = np.asarray(collide(NonNewtonianDashpot(mu, n), the_contact, jnp.asarray(v0)).restitution)
    comments = [
        f"GENERATED, NOT MEASURED: restitution of NonNewtonianDashpot(mu={mu:g}, n={n:g}), {source}",
        f"contact: {described}",
    ]
    sigma = None
    if args.sigma is not None:
        rng = np.random.default_rng(args.seed)
        e = np.clip(e + args.sigma * rng.standard_normal(e.shape), 0.0, 1.0)
        sigma = np.full_like(e, args.sigma)
        comments.append(f"Gaussian noise of standard deviation {args.sigma:g} added (numpy seed {args.seed})")
    if sys.argv[1:]:
        comments.append(f"command: {command_line()}")
    # The format load_restitution reads, through the package's one CSV writer.
    write_atomic(pathlib.Path(args.out), lambda f: write_restitution(f, v0, e, sigma, comments))
    print(f"wrote {args.out}: {v0.size} points generated from {source}")
    return 0
