"""`jaxcontact posterior`: sample the posterior of a contact model's damping given restitution data."""

import json
import pathlib
import sys

import numpy as np

from .._inference.calibrate import starting_model
from .._inference.sampling import posterior
from .._util.files import write_atomic
from .._util.restitution_data import load_restitution
from .common import add_contact_arguments, contact, integer, MODELS, positive, to_numpy


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "posterior",
        help="sample the posterior of a contact model's damping given restitution data (NUTS)",
        description="Sample the posterior of a contact model's damping parameters given restitution data "
        "(CSV: v0,restitution[,sigma]) by the No-U-Turn sampler through the exact derivatives. Prints "
        "the prior, each parameter's mean, sd and 5-50-95 %% quantiles with R-hat and ESS, beside the "
        "least-squares estimate, and flags divergences and chains that have not mixed. Exit status 0 if "
        "the chains mixed (every R-hat ≤ 1.01, no divergences), 1 if not, 2 for bad input.",
    )
    p.add_argument(
        "data", help="CSV file with header v0,restitution[,sigma] (v0 in m/s); # lines are comments"
    )
    add_contact_arguments(p)
    p.add_argument("--model", choices=list(MODELS), default="nonnewtonian", help="default: nonnewtonian")
    p.add_argument(
        "--method",
        choices=["master", "ode"],
        default=None,
        help="master: the master table (the default where one serves the model); ode: the ODE solve",
    )
    p.add_argument(
        "--sigma",
        type=positive,
        default=None,
        help="one σ for every point (default: the file's sigma column; without one, σ is inferred)",
    )
    p.add_argument("--chains", type=integer(2), default=4, help="chains (default 4)")
    p.add_argument("--samples", type=integer(10), default=1000, help="draws kept per chain (default 1000)")
    p.add_argument("--warmup", type=integer(20), default=1000, help="warm-up steps per chain (default 1000)")
    p.add_argument("--seed", type=integer(0), default=0, help="random seed (default 0)")
    p.add_argument("--json", help="write the posterior as JSON here (Posterior.from_dict reads it)")
    p.add_argument("--plot", help="write a PNG of the corner plot and the restitution band here")
    p.set_defaults(func=run)


def run(args) -> int:
    """Sample, print the summary, write the JSON and the plot asked for. 0 if mixed, else 1."""
    data = load_restitution(args.data)
    the_contact, described = contact(args)
    cls = MODELS[args.model]
    start = starting_model(cls, the_contact, data.v0, data.restitution)
    sigma = args.sigma if args.sigma is not None else data.sigma
    print(f"Posterior of {cls.__name__} given {data.v0.size} points from {data.source}: {described}")
    for line in data.comments:
        print(f"  data: {line}")
    print("  the first run compiles (minutes) unless jaxcontact's cache holds it", file=sys.stderr)
    post = posterior(
        start,
        the_contact,
        data.v0,
        data.restitution,
        sigma=sigma,
        method=args.method,
        num_chains=args.chains,
        num_samples=args.samples,
        num_warmup=args.warmup,
        seed=args.seed,
    )
    post = to_numpy(post)
    print(post.summary())
    if args.json:
        out = {"data": data.source, "data_comments": list(data.comments)} | post.to_dict()
        out["contact"] = {"description": described} | out["contact"]
        write_atomic(pathlib.Path(args.json), lambda f: json.dump(out, f, indent=1, allow_nan=False))
        print(f"wrote {args.json}")
    if args.plot:
        from .._apps.figures import posterior_plot

        note = f"data: {pathlib.Path(data.source).name}" + (f". {data.comments[0]}" if data.comments else "")
        posterior_plot(post, args.plot, title=f"Posterior of {cls.__name__}: {described}", note=note)
        print(f"wrote {args.plot}")
    return 0 if post.mixed and int(np.sum(post.divergences)) == 0 else 1
