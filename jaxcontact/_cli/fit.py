"""`jaxcontact fit`: calibrate a contact model to restitution data; parameters with their errors."""

import json
import pathlib
import sys
import time

from .._inference.calibrate import calibrate, starting_model
from .._physics.models import NonNewtonianDashpot
from .._util.files import write_atomic
from .._util.restitution_data import load_restitution
from .common import add_contact_arguments, contact, integer, MODELS, positive, print_history, to_numpy


def add_parser(subparsers) -> None:
    fit = subparsers.add_parser(
        "fit",
        help="fit a contact model's damping to restitution data (CSV: v0,restitution[,sigma])",
        description="Calibrate a contact model to measured restitution by differentiating the paper's "
        "terminal-velocity misfit through the solver. Prints the fitted parameters with standard errors "
        "and the RMS misfit; optionally writes JSON and a plot. Exit status 0 if the fit converged, 1 if "
        "it did not, 2 for bad input.",
    )
    fit.add_argument(
        "data", help="CSV file with header v0,restitution[,sigma] (v0 in m/s); # lines are comments"
    )
    add_contact_arguments(fit)
    fit.add_argument("--model", choices=list(MODELS), default="nonnewtonian", help="default: nonnewtonian")
    fit.add_argument(
        "--method",
        choices=["lm", "optax"],
        default="lm",
        help="lm: Levenberg-Marquardt (default here); optax: L-BFGS",
    )
    fit.add_argument("--mu0", type=float, help="starting mu, N m^-1 (m/s)^-n (default: from the data)")
    fit.add_argument("--n0", type=float, help="starting n (default: 1)")
    fit.add_argument("--damping0", type=float, help="starting damping for the other models, SI")
    fit.add_argument(
        "--steps", type=integer(1), default=None, help="iteration budget (default: 100 lm, 200 optax)"
    )
    fit.add_argument("--tol", type=positive, default=1e-8, help="tolerance on the parameters (default 1e-8)")
    fit.add_argument("--json", help="write the result as JSON here")
    fit.add_argument("--plot", help="write a PNG of data, fitted curve and residuals here")
    fit.set_defaults(func=run)


def _start(args, cls, contact, data):
    """The starting model: --mu0/--n0 or --damping0 where given, else from the data."""
    if cls is NonNewtonianDashpot and (args.mu0 is not None or args.n0 is not None):
        guess = starting_model(cls, contact, data.v0, data.restitution)
        return NonNewtonianDashpot(
            args.mu0 if args.mu0 is not None else float(guess.mu), args.n0 if args.n0 is not None else 1.0
        )
    if args.damping0 is not None and cls is not NonNewtonianDashpot:
        return cls(args.damping0)
    return starting_model(cls, contact, data.v0, data.restitution)


def run(args) -> int:
    """Fit, print the summary, and write the JSON and the plot asked for. 0 if converged, else 1."""
    data = load_restitution(args.data)
    the_contact, described = contact(args)
    cls = MODELS[args.model]
    start = _start(args, cls, the_contact, data)
    print(f"Fitting {cls.__name__} to {data.v0.size} points from {data.source}: {described}")
    for line in data.comments:
        print(f"  data: {line}")
    print(f"  start: {start}", file=sys.stderr)
    print(
        f"  method {args.method}; the first fit compiles (tens of seconds) unless jaxcontact's cache "
        "holds it ('jaxcontact warmup' fills it)",
        file=sys.stderr,
    )
    t = time.perf_counter()
    cal = calibrate(
        start,
        the_contact,
        data.v0,
        data.restitution,
        sigma=data.sigma,
        method=args.method,
        steps=args.steps,
        tol=args.tol,
    )
    cal = to_numpy(cal)
    print_history(cal.loss_history)
    print(f"  done in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    print(cal.summary())
    if args.json:
        out = {"data": data.source, "data_comments": list(data.comments)} | cal.to_dict()
        out["contact"] = {"description": described} | out["contact"]
        # The keys of earlier versions of this file, beside to_dict's names for them.
        out |= {"free_parameters": list(cal.names), "iterations": int(cal.num_steps)}
        write_atomic(pathlib.Path(args.json), lambda f: json.dump(out, f, indent=2, allow_nan=False))
        print(f"wrote {args.json}")
    if args.plot:
        from .._apps.figures import calibration_plot

        note = f"data: {pathlib.Path(data.source).name}" + (f". {data.comments[0]}" if data.comments else "")
        calibration_plot(
            cal, args.plot, title=f"{cls.__name__} fitted to restitution: {described}", note=note
        )
        print(f"wrote {args.plot}")
    return 0 if bool(cal.converged) else 1
