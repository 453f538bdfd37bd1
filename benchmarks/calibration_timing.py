"""Calibration against the scipy route (issue 5, item 5), and the costs of single fits.

The data are generated from Table 3 (not measurements): for each of the eleven Table 3 materials on
the SS plate, restitution at 12 velocities over 0.8-2.6 m/s from the paper's fitted (μ, n), plus
noise σ = 0.005 (seed 0). Every fit starts from `jc.starting_model` (the data-driven start that
`jaxcontact fit` uses) and fits (log μ, n).

1. jaxcontact: all eleven in one `jc.calibrate_batch` call (LM, and optax L-BFGS): the first call
   (compile + fit) and the median of 5 further calls on the same data.
2. scipy: `scipy.optimize.least_squares` (trust-region reflective, 2-point finite differences) over
   `solve_ivp` (DOP853, terminal event at separation, rtol 1e-10 so that finite differences of the
   solves are meaningful), one material after another: the median of 5 runs of all eleven.
3. The ratio, and how far apart the two sets of fitted parameters are.
4. Single 12-point fits (`jc.calibrate`, SS): first call and the median of 5 fresh noise draws.
5. The same batch split over 2 forced CPU devices (`mesh=jc.batch_mesh()`), in a subprocess.

Prints its figures and appends them, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/calibration_timing.py` (or `make bench`).
"""

import math
import statistics
import time

import jax

jax.config.update("jax_enable_x64", True)
from _common import Log, run_json, TWO_CPU_DEVICES  # noqa: E402
from _scipy_route import restitution as scipy_restitution  # noqa: E402
import numpy as np  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

import jaxcontact as jc  # noqa: E402

REPEATS = 5
SIGMA = 0.005


def generated_from_table3():
    """(contacts, v0, restitution by material): generated from Table 3 with σ = 0.005 noise."""
    mats, params = jc.materials(), jc.particle_wall_parameters()
    v0 = np.linspace(0.8, 2.6, 12)
    contacts = {a: jc.Contact.sphere_wall(s, mats["SS"]) for a, s in mats.items()}
    rng = np.random.default_rng(0)
    data = {}
    for a in mats:
        clean = np.asarray(jc.collide(params[a].model(), contacts[a], v0, rtol=1e-12, atol=1e-14).restitution)
        data[a] = np.clip(clean + SIGMA * rng.standard_normal(v0.size), 0.0, 1.0)
    return contacts, v0, data


def _scipy_restitution(contact, mu, n, v0):
    """e at one velocity by `solve_ivp` (DOP853, rtol 1e-10) with a terminal event at δ = 0."""
    mass, stiffness = float(contact.mass), float(contact.hertz_stiffness)
    return scipy_restitution(mass, stiffness, 4.0 * math.pi * mu, n, v0)[0]


def _residuals(contact, v0, e):
    """θ = (log μ, n) ↦ (e_model - e)/σ, each point by `solve_ivp`."""

    def residuals(theta):
        mu, n = math.exp(theta[0]), theta[1]
        model = [_scipy_restitution(contact, mu, n, v) for v in v0]
        return (np.array(model) - e) / SIGMA

    return residuals


def _scipy_fit(contact, v0, e, start):
    return least_squares(_residuals(contact, v0, e), [math.log(start.mu), start.n], x_scale=[1.0, 0.1])


def main():
    log = Log(__file__)
    say = log.say
    log.machine()
    say("data: generated from Table 3 (11 materials on SS, 12 points over 0.8-2.6 m/s, noise σ = 0.005)")
    contacts, v0, data = generated_from_table3()
    abbrs = list(data)
    starts = [jc.starting_model(jc.NonNewtonianDashpot, contacts[a], v0, data[a]) for a in abbrs]
    batch = (starts, [contacts[a] for a in abbrs], [v0] * len(abbrs), [data[a] for a in abbrs])
    sigma = [np.full(v0.size, SIGMA)] * len(abbrs)

    # 1. jaxcontact, all eleven in one call
    ours = {}
    for method in ("lm", "optax"):
        fit = lambda method=method: jc.calibrate_batch(*batch, sigma=sigma, method=method)  # noqa: E731
        t = time.perf_counter()
        cal = jax.block_until_ready(fit())
        first = time.perf_counter() - t
        runs = []
        for _ in range(REPEATS):
            t = time.perf_counter()
            jax.block_until_ready(fit().params)
            runs.append(time.perf_counter() - t)
        ours[method] = (first, statistics.median(runs), cal)
        say(
            f"1. jaxcontact calibrate_batch ({method}), 11 materials: first call {first:.1f} s, then median "
            f"{statistics.median(runs):.2f} s; converged {int(np.sum(cal.converged))}/11, "
            f"iterations median {int(np.median(cal.num_steps))}, max {int(np.max(cal.num_steps))}"
        )

    # 2. scipy, one material after another
    runs = []
    for _ in range(REPEATS):
        t = time.perf_counter()
        fits = [_scipy_fit(contacts[a], v0, data[a], s) for a, s in zip(abbrs, starts, strict=True)]
        runs.append(time.perf_counter() - t)
    scipy_time = statistics.median(runs)
    say(
        f"2. scipy least_squares over solve_ivp (DOP853, rtol 1e-10), 11 materials one after another: "
        f"median {scipy_time:.1f} s; succeeded {sum(f.success for f in fits)}/11, "
        f"residual evaluations median {int(np.median([f.nfev for f in fits]))} (each 12 solves, "
        f"plus 2 x 12 for each finite-difference Jacobian)"
    )

    # 3. ratios and agreement
    cal = ours["lm"][2]
    theta = np.asarray(cal.params)
    scipy_theta = np.array([f.x for f in fits])
    se = np.asarray(cal.standard_errors)
    gap = np.max(np.abs(theta - scipy_theta) / se)
    chi2 = lambda a, t: float(np.sum(_residuals(contacts[a], v0, data[a])(t) ** 2))  # noqa: E731
    excess = [chi2(a, scipy_theta[i]) - chi2(a, theta[i]) for i, a in enumerate(abbrs)]
    for method, (first, steady, _) in ours.items():
        say(
            f"3. {method}: {scipy_time / steady:.0f}x faster than scipy in steady state, "
            f"{scipy_time / first:.1f}x including the compile"
        )
    say(f"   fitted (log μ, n), ours (LM) against scipy: at most {gap:.2g} standard errors apart")
    say(
        f"   χ² by scipy's own residuals: ours lower for {sum(x > 0 for x in excess)}/11, scipy's higher "
        f"by up to {max(excess):.3g} (scipy stops on its step tolerance in the flat (log μ, n) valley)"
    )

    # 4. single fits
    rng = np.random.default_rng(1)
    clean = np.asarray(
        jc.collide(jc.particle_wall_parameters()["SS"].model(), contacts["SS"], v0).restitution
    )
    for method in ("lm", "optax"):
        fit = lambda method=method: jc.calibrate(  # noqa: E731
            starts[abbrs.index("SS")],
            contacts["SS"],
            v0,
            np.clip(clean + SIGMA * rng.standard_normal(v0.size), 0, 1),
            sigma=sigma[0],
            method=method,
        )
        t = time.perf_counter()
        jax.block_until_ready(fit().params)
        first = time.perf_counter() - t
        runs, iters = [], []
        for _ in range(REPEATS):
            t = time.perf_counter()
            one = fit()
            jax.block_until_ready(one.params)
            runs.append(time.perf_counter() - t)
            iters.append(int(one.num_steps))
        say(
            f"4. one 12-point fit (SS, {method}): first call {first:.1f} s, then median "
            f"{statistics.median(runs) * 1e3:.0f} ms over {REPEATS} noise draws "
            f"({statistics.median(iters)} iterations)"
        )

    # 5. the batch over 2 forced CPU devices
    code = f"""
        import json, statistics, time
        import jax
        jax.config.update("jax_enable_x64", True)
        import numpy as np
        import jaxcontact as jc
        from calibration_timing import generated_from_table3

        contacts, v0, data = generated_from_table3()
        abbrs = list(data)
        starts = [jc.starting_model(jc.NonNewtonianDashpot, contacts[a], v0, data[a]) for a in abbrs]
        batch = (starts, [contacts[a] for a in abbrs], [v0] * 11, [data[a] for a in abbrs])
        sigma = [np.full(12, {SIGMA})] * 11
        result = {{}}
        for name, kw in (("one", {{}}), ("mesh", dict(mesh=jc.batch_mesh()))):
            cal = jax.block_until_ready(jc.calibrate_batch(*batch, sigma=sigma, method="lm", **kw))
            runs = []
            for _ in range({REPEATS}):
                t = time.perf_counter()
                jax.block_until_ready(jc.calibrate_batch(*batch, sigma=sigma, method="lm", **kw).params)
                runs.append(time.perf_counter() - t)
            result[name] = statistics.median(runs)
            result[name + "_theta"] = np.asarray(cal.params).tolist()
        print(json.dumps(result))
        """
    r, error = run_json(code, env=TWO_CPU_DEVICES)
    if r is not None:
        diff = float(np.max(np.abs(np.array(r["mesh_theta"]) - np.array(r["one_theta"]))))
        say(
            f"5. LM batch over 2 forced CPU devices: {r['mesh']:.2f} s against {r['one']:.2f} s on one "
            f"(median of {REPEATS}) = {r['one'] / r['mesh']:.2f}x; parameters differ by at most {diff:.1e}"
        )
    else:
        say(f"5. LM batch over 2 forced CPU devices: failed: {error}")

    log.append()


if __name__ == "__main__":
    main()
