"""The `jaxcontact` command line. Runs in float64 (set here, for the CLI process only)."""

import argparse
import csv
import json
import pathlib
import sys
import time

from .._util.files import write_atomic


class _Parser(argparse.ArgumentParser):
    """argparse, with usage errors as one line on stderr and exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _integer(minimum: int):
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


def _positive(text: str) -> float:
    """An argparse type: a finite float > 0."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (value > 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return value


def _enable_x64():
    import jax

    jax.config.update("jax_enable_x64", True)


def _demo(args) -> int:
    """Restitution curves of every Table 1 sphere on the SS plate with its Table 3 parameters."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    from .._apps.figures import restitution_curves

    out = pathlib.Path(args.out)
    mats = jc.materials()
    params = jc.particle_wall_parameters()
    wall = mats["SS"]
    report_at = (0.8, 1.6, 2.6)
    v0 = jnp.concatenate([jnp.linspace(0.05, 3.0, args.points), jnp.asarray(report_at)])
    rows, curves, table = [], {}, {}
    print(f"Restitution on the SS 304 plate, {args.points} velocities over 0.05-3 m/s, Table 3 parameters")
    for i, (abbr, sphere) in enumerate(mats.items(), 1):
        p = params[abbr]
        t = time.perf_counter()
        res = jc.collide(p.model(), jc.Contact.sphere_wall(sphere, wall), v0)
        e = np.asarray(res.restitution)
        table[abbr] = e[-len(report_at) :]
        res = jax.tree.map(lambda x: x[: -len(report_at)], res)
        e = e[: -len(report_at)]
        if not bool(np.all(res.separated)):
            print(f"  warning: {abbr}: {int(np.sum(~np.asarray(res.separated)))} collisions did not separate")
        grid = np.asarray(v0[: -len(report_at)])
        curves[abbr] = (grid, e)
        rows += [
            (abbr, float(v), float(x), float(tc), float(tr))
            for v, x, tc, tr in zip(
                grid, e, np.asarray(res.contact_time), np.asarray(res.repulsive_time), strict=True
            )
        ]
        print(
            f"  [{i:2d}/{len(mats)}] {abbr:4s} mu={p.mu:.3g} n={p.n:.2f}  ({time.perf_counter() - t:.1f} s)",
            file=sys.stderr,
        )

    def write(f):
        f.write("# Restitution curves generated from Table 3 of Alizadeh et al. 2013 (not measurements):\n")
        f.write("# each Table 1 sphere on the SS 304 plate, jaxcontact.NonNewtonianDashpot. SI units.\n")
        w = csv.writer(f)
        w.writerow(["abbr", "v0_m_s", "restitution", "contact_time_s", "repulsive_time_s"])
        w.writerows(rows)

    csv_path = out / "restitution_table3.csv"
    write_atomic(csv_path, write)
    png = restitution_curves(
        curves,
        out / "restitution_table3.png",
        title="Restitution on the SS 304 plate, generated from Table 3 (Alizadeh et al. 2013)",
        note="Curves computed by jaxcontact from the paper's fitted (mu, n); not measured data.",
        fitted_range=(0.8, 2.6),
    )
    print(f"\n{'sphere':6s} {'mu':>9s} {'n':>5s}   e(0.8)   e(1.6)   e(2.6)")
    for abbr, at in table.items():
        p = params[abbr]
        print(f"{abbr:6s} {p.mu:9.3g} {p.n:5.2f}   " + "   ".join(f"{x:.6f}" for x in at))
    print(f"\nwrote {csv_path} and {png}")
    return 0


_MODELS = {
    "nonnewtonian": "NonNewtonianDashpot",
    "kuwabara-kono": "KuwabaraKono",
    "tsuji": "Tsuji",
    "lee-herrmann": "LeeHerrmann",
}


def _velocities(text: str):
    """'a:b:n' -> n evenly spaced velocities from a to b (m/s); 'a,b,c' -> those."""
    import numpy as np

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


def _overrides(args) -> dict:
    """The sphere properties given on the command line, by Material field (SI units)."""
    return {field: getattr(args, flag) for field, flag in _OVERRIDES if getattr(args, flag) is not None}


def _contact(args):
    """The Contact and a description of it, from --sphere/--wall/--pair and the overrides."""
    import jaxcontact as jc

    given = _overrides(args)
    if args.pair:
        if args.sphere or given:
            raise ValueError(
                "--pair takes two Table 1 spheres; it cannot be combined with --sphere or overrides"
            )
        a, b = (jc.material(x) for x in args.pair)
        described = f"{args.pair[0]} sphere on {args.pair[1]} sphere (Table 1 properties)"
        return jc.Contact.sphere_sphere(a, b), described
    if args.sphere:
        sphere = jc.material(args.sphere)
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
    sphere = jc.Material(name=name, **fields)
    wall = jc.material(args.wall)
    changed = f" with {', '.join(f'{k}={v:g}' for k, v in given.items())} (SI)" if given else ""
    return jc.Contact.sphere_wall(sphere, wall), f"{name} sphere{changed} on {args.wall} plate"


def _progress(k, loss):
    import numpy as np

    print(f"  iteration {int(np.max(k)) + 1:3d}: loss {float(np.max(loss)):.6g}", file=sys.stderr, flush=True)


def _fit(args) -> int:
    """Fit a contact model to restitution data and report the parameters with their errors."""
    import numpy as np

    import jaxcontact as jc

    from .._apps.figures import calibration_plot

    data = jc.load_restitution(args.data)
    contact, described = _contact(args)
    cls = getattr(jc, _MODELS[args.model])
    if cls is jc.NonNewtonianDashpot and (args.mu0 is not None or args.n0 is not None):
        guess = jc.starting_model(cls, contact, data.v0, data.restitution)
        start = jc.NonNewtonianDashpot(
            args.mu0 if args.mu0 is not None else float(guess.mu), args.n0 if args.n0 is not None else 1.0
        )
    elif args.damping0 is not None and cls is not jc.NonNewtonianDashpot:
        start = cls(args.damping0)
    else:
        start = jc.starting_model(cls, contact, data.v0, data.restitution)
    print(f"Fitting {cls.__name__} to {data.v0.size} points from {data.source}: {described}")
    for line in data.comments:
        print(f"  data: {line}")
    print(f"  start: {start}", file=sys.stderr)
    print(f"  method {args.method}; the first fit in a process compiles (tens of seconds)", file=sys.stderr)
    t = time.perf_counter()
    cal = jc.calibrate(
        start,
        contact,
        data.v0,
        data.restitution,
        sigma=data.sigma,
        method=args.method,
        steps=args.steps,
        tol=args.tol,
        progress=_progress,
    )
    cal = _to_numpy(cal)
    print(f"  done in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    print(cal.summary())
    if args.json:
        out = {
            "model": cls.__name__,
            "method": args.method,
            "data": data.source,
            "data_comments": list(data.comments),
            "contact": {
                "description": described,
                "mass_kg": float(contact.mass),
                "radius_m": float(contact.radius),
                "modulus_pa": float(contact.modulus),
            },
            "parameters": {k: {"value": v, "standard_error": e} for k, (v, e) in cal.parameters().items()},
            "free_parameters": list(cal.names),
            "params": np.asarray(cal.params).tolist(),
            "covariance": np.asarray(cal.covariance).tolist(),
            "loss": float(cal.loss),
            "rms_restitution": float(cal.rms),
            "converged": bool(cal.converged),
            "reason": cal.reason,
            "identifiable": bool(cal.identifiable),
            "iterations": int(cal.num_steps),
            "loss_history": [float(x) for x in np.asarray(cal.loss_history) if np.isfinite(x)],
            "v0_m_s": data.v0.tolist(),
            "restitution": data.restitution.tolist(),
            "sigma": None if data.sigma is None else data.sigma.tolist(),
            "fitted_restitution": np.asarray(cal.fitted_restitution).tolist(),
            "residuals": np.asarray(cal.residuals).tolist(),
        }
        write_atomic(pathlib.Path(args.json), lambda f: json.dump(out, f, indent=2, allow_nan=False))
        print(f"wrote {args.json}")
    if args.plot:
        note = f"data: {pathlib.Path(data.source).name}" + (f". {data.comments[0]}" if data.comments else "")
        calibration_plot(
            cal, args.plot, title=f"{cls.__name__} fitted to restitution: {described}", note=note
        )
        print(f"wrote {args.plot}")
    return 0 if bool(cal.converged) else 1


def _to_numpy(tree):
    """Device arrays to host numpy arrays (cheap printing and JSON)."""
    import jax
    import numpy as np

    return jax.tree.map(lambda x: np.asarray(x) if isinstance(x, jax.Array) else x, tree)


def _generate(args) -> int:
    """Write restitution 'data' generated from the non-Newtonian dashpot model, labelled as such."""
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    from .._util.restitution_data import write_restitution

    contact, described = _contact(args)
    mu, n, source = _nonnewtonian_parameters(args)
    v0 = _velocities(args.v)
    e = np.asarray(jc.collide(jc.NonNewtonianDashpot(mu, n), contact, jnp.asarray(v0)).restitution)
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
    comments.append("command: jaxcontact " + " ".join(sys.argv[1:]) if sys.argv[1:] else "")
    write_atomic(
        pathlib.Path(args.out), lambda f: write_restitution(f, v0, e, sigma, [c for c in comments if c])
    )
    print(f"wrote {args.out}: {v0.size} points generated from {source}")
    return 0


def _nonnewtonian_parameters(args) -> tuple[float, float, str]:
    """(mu, n, where they came from): --mu and --n, or Table 3 for a Table 1 sphere on the SS plate."""
    import jaxcontact as jc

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
    table = jc.particle_wall_parameters()[args.sphere]
    mu = table.mu if args.mu is None else args.mu
    n = table.n if args.n is None else args.n
    return (
        mu,
        n,
        "Table 3 of Alizadeh et al. 2013" if (args.mu, args.n) == (None, None) else "Table 3 and --mu/--n",
    )


def _curve_model(args):
    """The force model of `jaxcontact curve`, and a description of where its parameters came from."""
    import jaxcontact as jc

    if args.model == "nonnewtonian":
        if args.damping is not None:
            raise ValueError(
                "--damping is for the other models; the non-Newtonian dashpot takes --mu and --n"
            )
        mu, n, source = _nonnewtonian_parameters(args)
        return jc.NonNewtonianDashpot(mu, n), f"NonNewtonianDashpot(mu={mu:g}, n={n:g}), {source}"
    if args.mu is not None or args.n is not None:
        raise ValueError(
            f"--mu and --n are for the non-Newtonian dashpot; --model {args.model} takes --damping"
        )
    if args.model == "hertz":
        return jc.Hertz(), "Hertz (elastic)"
    if args.damping is None:
        raise ValueError(f"--model {args.model} needs --damping (SI units)")
    cls = getattr(jc, _MODELS[args.model])
    return cls(args.damping), f"{cls.__name__}(damping={args.damping:g})"


def _curve(args) -> int:
    """One restitution curve: restitution, both contact times and the impulses at each velocity."""
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    contact, described = _contact(args)
    model, source = _curve_model(args)
    v0 = _velocities(args.v)
    print(f"{source}; {described}")
    res = _to_numpy(jc.collide(model, contact, jnp.asarray(v0)))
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

        def write(f):
            f.write(f"# jaxcontact curve: {source}; {described}. SI units.\n")
            f.write("# command: jaxcontact " + " ".join(sys.argv[1:]) + "\n")
            w = csv.writer(f)
            w.writerow(list(columns))
            w.writerows(zip(*[np.asarray(c).tolist() for c in columns.values()], strict=True))

        write_atomic(pathlib.Path(args.csv), write)
        print(f"wrote {args.csv}")
    if args.plot:
        from .._apps.figures import panels

        spec = lambda y, label, scale=1.0: dict(  # noqa: E731
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel=label,
            lines=[dict(x=v0, y=np.asarray(y) * scale)],
            legend=False,
        )
        panels(
            args.plot,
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
        print(f"wrote {args.plot}")
    return 0 if bool(np.all(res.separated)) else 1


def _reproduce(args) -> int:
    """Reproduce the paper's Figs. 2 and 5-12 and write the reports."""
    import jaxcontact as jc

    print(
        "Reproducing Alizadeh, Bertrand & Chaouki (2013) from its Tables 1-3. Assumptions "
        "(what the paper does not give):"
    )
    for a in jc.reproduction_assumptions():
        print(f"  - {a}")
    result = jc.reproduce(args.out, points=args.points)
    print(f"\n{'figure':8s} {'verdict':18s} claim")
    for c in result.checks:
        print(f"{c.figure:8s} {c.verdict:18s} {c.claim}")
    out = pathlib.Path(args.out)
    print(
        f"\nwrote {out / 'report.md'}, {out / 'report.html'}, figures in {out / 'figures'}, "
        f"data in {out / 'data'} ({result.seconds:.0f} s)"
    )
    return 0


def _tables(args) -> int:
    """Regenerate the master-curve tables with the ODE solve."""
    from .._master.build import build_tables

    print(f"Tabulating the master curves (tight ODE solves, float64) into {args.out}")
    build_tables(args.out, log=lambda line: print(line, flush=True))
    return 0


def _identifiability(args) -> int:
    """Map the standard error of n over the (lowest, highest) measured velocity."""
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    from .._apps.figures import identifiability_map

    contact, described = _contact(args)
    mu, n, source = _nonnewtonian_parameters(args)
    model = jc.NonNewtonianDashpot(mu, n)
    grid = np.geomspace(args.v_min, args.v_max, 25)
    lo, hi = np.meshgrid(grid, grid, indexing="ij")
    # Each design: `points` velocities evenly spaced in log between its lowest and highest.
    designs = np.geomspace(lo, np.maximum(hi, lo * 1.0001), args.points, axis=-1)
    ident = jc.identifiability(model, contact, jnp.asarray(designs), sigma=args.sigma)
    valid = hi > lo * 1.01
    se_n = np.where(valid, np.asarray(ident.standard_errors[..., 1]), np.nan)
    cond = np.where(valid, np.asarray(ident.condition_number), np.nan)
    print(f"NonNewtonianDashpot(mu={mu:g}, n={n:g}), {source}; {described}")
    print(
        f"{args.points} restitution measurements, sigma = {args.sigma:g}, log-spaced between v_low and v_high"
    )
    print(f"{'v_low (m/s)':>12s} {'v_high (m/s)':>13s} {'se(n)':>10s} {'se(mu)/mu':>10s} {'corr':>7s}")
    spans = [(0.8, 2.6), (0.5, 5.0), (0.1, 10.0), (args.v_min, args.v_max)]
    ellipses = {}
    for a, b in spans:
        one = jc.identifiability(model, contact, jnp.geomspace(a, b, args.points), sigma=args.sigma)
        se = np.asarray(one.standard_errors)
        print(f"{a:12.4g} {b:13.4g} {se[1]:10.3g} {se[0]:10.3g} {float(one.correlation):7.3f}")
        ellipses[f"{a:g}-{b:g} m/s"] = np.asarray(one.covariance)
    if args.plot:
        identifiability_map(
            grid,
            grid,
            se_n,
            cond,
            args.plot,
            title=f"How well restitution data pin down n: NonNewtonianDashpot(mu={mu:.3g}, n={n:.2f}), "
            f"{described}",
            note=f"Gauss-Newton information of {args.points} measurements with sigma = {args.sigma:g}, "
            f"computed on the master curve; parameters: {source}.",
            ellipses=ellipses,
        )
        print(f"wrote {args.plot}")
    return 0


def _add_contact_arguments(p):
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


def _add_parameter_arguments(p, velocities: str):
    """--mu, --n (the non-Newtonian dashpot, default Table 3) and --v (the impact velocities)."""
    p.add_argument("--mu", type=float, help="mu, N m^-1 (m/s)^-n (default: Table 3 for --sphere on SS)")
    p.add_argument("--n", type=float, help="power-law index n (default: Table 3)")
    p.add_argument(
        "--v",
        default=velocities,
        help=f"velocities, start:stop:count or v1,v2,... m/s (default {velocities})",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="jaxcontact",
        description="Normal impacts of spheres with DEM contact force models (Alizadeh et al. 2013), in JAX. "
        "SI units throughout; computations in float64.",
        epilog="examples:\n"
        "  jaxcontact demo --out out                  restitution of every Table 1 sphere on the SS plate\n"
        "  jaxcontact reproduce --out out             the paper's Figs. 2, 5-12 and a report (about 2 min)\n"
        "  jaxcontact curve --sphere SS --mu 1.74e5 --n 1.48 --v 0.05:3:200 --plot curve.png\n"
        "  jaxcontact fit data/example_LCS_on_SS_generated_from_table3.csv --sphere LCS --plot fit.png\n"
        "  jaxcontact generate --sphere LCS --v 0.8:2.6:12 --sigma 0.005 --out generated.csv\n"
        "Run 'jaxcontact COMMAND --help' for each command's options. Table 1 spheres: SS LCS BR CS Ti Al GB "
        "NY AC DE CE.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser(
        "demo",
        help="restitution curves for every Table 1 sphere on the SS plate (Table 3 parameters)",
        description="Compute restitution against impact velocity (0.05-3 m/s) for every Table 1 sphere on "
        "the stainless steel 304 plate with the paper's Table 3 parameters; write a CSV and a PNG.",
    )
    demo.add_argument("--out", default="out", help="output folder (default: out)")
    demo.add_argument("--points", type=_integer(2), default=200, help="velocities per curve (default: 200)")
    demo.set_defaults(func=_demo)

    fit = sub.add_parser(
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
    _add_contact_arguments(fit)
    fit.add_argument("--model", choices=list(_MODELS), default="nonnewtonian", help="default: nonnewtonian")
    fit.add_argument(
        "--method",
        choices=["lm", "optax"],
        default="lm",
        help="lm: Levenberg-Marquardt (default here: compiles about 3x faster); optax: L-BFGS",
    )
    fit.add_argument("--mu0", type=float, help="starting mu, N m^-1 (m/s)^-n (default: from the data)")
    fit.add_argument("--n0", type=float, help="starting n (default: 1)")
    fit.add_argument("--damping0", type=float, help="starting damping for the other models, SI")
    fit.add_argument(
        "--steps", type=_integer(1), default=None, help="iteration budget (default: 100 lm, 200 optax)"
    )
    fit.add_argument("--tol", type=_positive, default=1e-8, help="tolerance on the parameters (default 1e-8)")
    fit.add_argument("--json", help="write the result as JSON here")
    fit.add_argument("--plot", help="write a PNG of data, fitted curve and residuals here")
    fit.set_defaults(func=_fit)

    curve = sub.add_parser(
        "curve",
        help="one restitution curve: e, both contact times and the impulses against v0",
        description="Simulate the impact at each velocity and print the restitution, the contact time "
        "(until the overlap is back at 0), the repulsive time (until the force first turns attractive) and "
        "the repulsive and attractive impulses. Example: jaxcontact curve --sphere SS --wall SS --model "
        "nonnewtonian --mu 1.74e5 --n 1.48 --v 0.05:3:200 --csv curve.csv --plot curve.png. Without --mu/--n "
        "the non-Newtonian model takes Table 3's parameters for the sphere. Exit status 0, 1 if some "
        "collision did not separate, 2 for bad input.",
    )
    _add_contact_arguments(curve)
    curve.add_argument(
        "--model", choices=list(_MODELS) + ["hertz"], default="nonnewtonian", help="default: nonnewtonian"
    )
    _add_parameter_arguments(curve, velocities="0.05:3:200")
    curve.add_argument(
        "--damping", type=float, help="damping C of kuwabara-kono, tsuji or lee-herrmann, SI units"
    )
    curve.add_argument("--csv", help="write the table as CSV here")
    curve.add_argument("--plot", help="write a PNG (and SVG) of restitution, times and impulse ratio here")
    curve.set_defaults(func=_curve)

    rep = sub.add_parser(
        "reproduce",
        help="reproduce the paper's Figs. 2 and 5-12 and write report.md / report.html",
        description="Compute every result figure of Alizadeh et al. 2013 from its Tables 1-3, measure the "
        "claim each figure makes, and write the figures (PNG, SVG), their data (CSV) and a report giving "
        "claim, measured numbers and verdict per figure (report.md, and report.html with the figures "
        "embedded). What the paper leaves out (particle/particle sphere properties, the KK/TS parameters, "
        "PP's constants) is replaced by labelled assumptions, printed first. About 2 minutes on 2 cores.",
    )
    rep.add_argument("--out", default="out", help="output folder (default: out)")
    rep.add_argument("--points", type=_integer(2), default=120, help="velocities per curve (default: 120)")
    rep.set_defaults(func=_reproduce)

    gen = sub.add_parser(
        "generate",
        help="write restitution data GENERATED from the model (e.g. from Table 3), labelled as such",
        description="Compute restitution with the non-Newtonian dashpot model at given velocities, "
        "optionally add Gaussian noise, and write a CSV that jaxcontact fit reads. The file says in its "
        "comments that it is generated, not measured.",
    )
    _add_contact_arguments(gen)
    _add_parameter_arguments(gen, velocities="0.8:2.6:12")
    gen.add_argument("--sigma", type=_positive, help="standard deviation of Gaussian noise added to e")
    gen.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    gen.add_argument("--out", required=True, help="CSV file to write")
    gen.set_defaults(func=_generate)
    tables = sub.add_parser(
        "tables",
        help="regenerate the master-curve tables (data/master_tables.npz) with the ODE solve",
        description="Tabulate restitution, contact times, peak overlap and force of each model as "
        "functions of its dimensionless damping group (and n) with tight ODE solves; write an .npz with "
        "its provenance and the interpolation error measured at every cell centre.",
    )
    tables.add_argument("--out", default="data/master_tables.npz", help="the .npz to write")
    tables.set_defaults(func=_tables)

    ident = sub.add_parser(
        "identifiability",
        help="how well restitution over a velocity range pins down (mu, n): a map and a table",
        description="The Gauss-Newton standard errors of (ln mu, n) from restitution measured between "
        "a lowest and a highest velocity, over a grid of both, on the master curve.",
    )
    _add_contact_arguments(ident)
    ident.add_argument("--mu", type=float, help="mu, N m^-1 (m/s)^-n (default: Table 3)")
    ident.add_argument("--n", type=float, help="power-law index n (default: Table 3)")
    ident.add_argument(
        "--sigma", type=_positive, default=0.01, help="restitution standard error (default 0.01)"
    )
    ident.add_argument("--points", type=_integer(2), default=12, help="measurements per design (default 12)")
    ident.add_argument("--v-min", type=_positive, default=0.05, help="lowest velocity of the map, m/s")
    ident.add_argument("--v-max", type=_positive, default=20.0, help="highest velocity of the map, m/s")
    ident.add_argument("--plot", help="write the map (PNG and SVG) here")
    ident.set_defaults(func=_identifiability)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _enable_x64()
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"jaxcontact: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
