"""jaxcontact's posterior beside GrainLearning's iterative Bayesian filter (issue 24), both against a
brute-force grid posterior of the same data.

Datasets (LCS sphere on the SS plate, 12 points each, generated from Table 3 with Gaussian noise
σ = 0.005; not measurements): *narrow*, the bundled example over 0.8-2.6 m/s; *wide*, 0.05-5 m/s.
The parameters are (log μ, n); the prior is flat over log μ in [10.5, 13], n in [0.5, 3] for all
three methods.

- **grid**: the exact posterior on a 301 × 301 grid (restitution from jaxcontact's master path).
- **jaxcontact**: `jc.posterior` on the master path (4 chains × 1000 draws, 1000 warm-up steps).
- **GrainLearning** 2.0.5 (`pip install --no-deps grainlearning scikit-learn`: it declares numpy < 2,
  and is not a dependency of jaxcontact), as its documentation sets it up: `BayesianCalibration`
  with a `DynamicSystem` whose observations are the restitution at each velocity, its iterative
  Bayesian filter (`ess_target` 0.3, a Gaussian mixture of up to 2 components for resampling),
  NUM_SAMPLES samples an iteration, up to 10 iterations, jaxcontact's master path as the simulation
  callback. Its posterior is the last iteration's weighted samples.

Prints, for each dataset and method, each parameter's mean and 5-95 % interval, and their errors
against the grid in grid standard deviations; the collisions simulated; and the wall time (the
sampler once compiled, and GrainLearning's whole run), all in one run. Appends to RESULTS.md.

Run: `.venv/bin/python benchmarks/grainlearning_comparison.py [NUM_SAMPLES]` (default 100).
"""

import contextlib
import io
import sys
import tempfile
import time

import jax

jax.config.update("jax_enable_x64", True)

from _common import Log  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent
SIGMA = 0.005
BOUNDS = {"log_mu": (10.5, 13.0), "n": (0.5, 3.0)}


def datasets(contact):
    narrow = jc.load_restitution(ROOT / "data" / "example_LCS_on_SS_generated_from_table3.csv")
    v = np.geomspace(0.05, 5.0, 12)
    e = np.asarray(jc.collide(jc.particle_wall_parameters()["LCS"].model(), contact, v).restitution)
    e = e + SIGMA * np.random.default_rng(1).standard_normal(v.size)
    return {
        "narrow 0.8-2.6 m/s": (np.asarray(narrow.v0), np.asarray(narrow.restitution)),
        "wide 0.05-5 m/s": (v, e),
    }


def master_restitution(contact, v0):
    """(log μ, n) batch ↦ e at v0, on the master path: one jit-compiled function."""
    one = lambda lm, n: (
        jc.collide(jc.NonNewtonianDashpot(jnp.exp(lm), n), contact, v0, method="master").restitution
    )  # noqa: E731
    return jax.jit(jax.vmap(one))


def summary(samples, weights=None):
    """((mean, 5 %, 95 %) of each parameter) of weighted samples."""
    weights = (
        np.full(samples.shape[0], 1.0 / samples.shape[0]) if weights is None else weights / weights.sum()
    )
    out = []
    for k in range(samples.shape[1]):
        order = np.argsort(samples[:, k])
        cdf = np.cumsum(weights[order]) - 0.5 * weights[order]
        x = samples[order, k]
        out.append((np.sum(weights * samples[:, k]), np.interp(0.05, cdf, x), np.interp(0.95, cdf, x)))
    return out


def grid_posterior(restitution, v0, e):
    """(summary, sds) of the flat-prior posterior on a 301 × 301 grid over BOUNDS, refined to
    the region that holds its mass."""
    axes = [np.linspace(*BOUNDS[k], 301) for k in BOUNDS]
    for _ in range(2):
        mu, n = np.meshgrid(*axes, indexing="ij")
        model = np.asarray(restitution(jnp.asarray(mu.ravel()), jnp.asarray(n.ravel())))
        log_p = -0.5 * np.nansum(((model - e) / SIGMA) ** 2, axis=1).reshape(mu.shape)
        p = np.exp(log_p - np.nanmax(log_p))
        p = np.where(np.isfinite(p), p, 0.0)
        points = np.stack([mu.ravel(), n.ravel()], axis=1)
        stats = summary(points, p.ravel())
        sds = [np.sqrt(np.sum(p.ravel() * (points[:, k] - stats[k][0]) ** 2) / p.sum()) for k in range(2)]
        axes = [np.linspace(m - 8 * s, m + 8 * s, 301) for (m, _, _), s in zip(stats, sds, strict=True)]
    return stats, sds


def grainlearning(restitution, v0, e, num_samples):
    """(summary, collisions, seconds) of GrainLearning's iterative Bayesian filter."""
    from grainlearning import BayesianCalibration
    from grainlearning.dynamic_systems import DynamicSystem

    count = {"collisions": 0}

    def callback(calibration):
        params = np.asarray(calibration.system.param_data)
        sim = np.asarray(restitution(jnp.asarray(params[:, 0]), jnp.asarray(params[:, 1])))
        count["collisions"] += sim.size
        calibration.system.set_sim_data(sim[:, None, :])

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder, contextlib.redirect_stdout(io.StringIO()):
        calibration = BayesianCalibration.from_dict(
            {
                "num_iter": 10,
                "callback": callback,
                "system": {
                    "system_type": DynamicSystem,
                    "model_name": "restitution",
                    "param_names": list(BOUNDS),
                    "param_min": [b[0] for b in BOUNDS.values()],
                    "param_max": [b[1] for b in BOUNDS.values()],
                    "num_samples": num_samples,
                    "obs_data": e,
                    "ctrl_data": v0,
                    "obs_names": ["e"],
                    "sim_data_dir": folder,
                },
                "inference": {"Bayes_filter": {"ess_target": 0.3}, "sampling": {"max_num_components": 2}},
                "save_fig": -1,
            }
        )
        calibration.run()
    seconds = time.perf_counter() - start
    samples, weights = np.asarray(calibration.system.param_data), np.asarray(calibration.inference.posterior)
    return summary(samples, weights), count["collisions"], seconds, calibration.curr_iter + 1


def main():
    num_samples = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    log = Log(__file__)
    log.machine()
    contact = jc.Contact.sphere_wall(jc.material("LCS"), jc.material("SS"))
    log.say(f"(log μ, n) of LCS on SS, 12 points, σ = {SIGMA}, flat prior over {BOUNDS}; errors in grid sds")
    for name, (v0, e) in datasets(contact).items():
        restitution = master_restitution(contact, v0)
        grid, sds = grid_posterior(restitution, v0, e)
        start = jc.starting_model(jc.NonNewtonianDashpot, contact, v0, e)
        sample = dict(sigma=SIGMA, prior=BOUNDS, progress=False)
        jc.posterior(start, contact, v0, e, seed=0, **sample)  # compiles
        t = time.perf_counter()
        post = jc.posterior(start, contact, v0, e, seed=1, **sample)
        jax.block_until_ready(post.draws)
        ours_seconds = time.perf_counter() - t
        ours = summary(np.asarray(post.draws).reshape(-1, 2))
        ours_collisions = int(post.gradient_evaluations) * v0.size
        theirs, their_collisions, their_seconds, iterations = grainlearning(restitution, v0, e, num_samples)
        log.say(f"{name}:")
        rows = [
            ("grid", grid, None, None),
            ("jaxcontact NUTS", ours, ours_collisions, ours_seconds),
            (f"GrainLearning ({iterations} it. × {num_samples})", theirs, their_collisions, their_seconds),
        ]
        for label, stats, collisions, seconds in rows:
            cells = []
            for k, param in enumerate(BOUNDS):
                mean, lo, hi = stats[k]
                g = grid[k]
                errors = [(mean - g[0]) / sds[k], (lo - g[1]) / sds[k], (hi - g[2]) / sds[k]]
                off = ", ".join(f"{x:+.2f}" for x in errors)
                cells.append(f"{param} {mean:.4f} [{lo:.4f}, {hi:.4f}] (err {off})")
            cost = "" if collisions is None else f"; {collisions} collisions, {seconds:.2f} s"
            log.say(f"  {label:32} " + "; ".join(cells) + cost)
    log.append()


if __name__ == "__main__":
    main()
