"""Simulation-based calibration of `jc.posterior` (issue 24), larger than the test's: DATASETS
(default 200) datasets simulated by the ODE solve from (log μ, n) drawn from a bounded flat prior
(log μ in [11.7, 12.9], n in [1.2, 2.2]; the LCS sphere on the SS plate, 8 velocities over
0.8-2.6 m/s, Gaussian noise σ = 0.01), and every posterior sampled (4 chains × 1000 draws after 1000
warm-up steps, master path) in one `posterior_batch` call.

Prints, for each parameter, the χ² test of the ranks of the truth among the draws (thinned by 5,
20 bins) and the coverage of the 50 % and 90 % central intervals with their binomial 99 % bounds;
and the R-hats, divergences and wall time. Appends them to `benchmarks/RESULTS.md`.

Run: `.venv/bin/python benchmarks/posterior_sbc.py [DATASETS]`.
"""

import sys
import time

import jax

jax.config.update("jax_enable_x64", True)

from _common import Log  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

import jaxcontact as jc  # noqa: E402

V0 = np.linspace(0.8, 2.6, 8)  # m/s
SIGMA = 0.01
BOUNDS = {"log_mu": (11.7, 12.9), "n": (1.2, 2.2)}
BINS, THIN = 20, 5


def simulate(count: int, contact, rng):
    """(truth (dataset, parameter), noisy restitution per dataset), by the ODE solve."""
    low, high = np.array(list(BOUNDS.values())).T
    truth = low + (high - low) * rng.random((count, 2))
    data = []
    for log_mu, n in truth:
        model = jc.NonNewtonianDashpot(np.float64(np.exp(log_mu)), np.float64(n))
        data.append(
            np.asarray(jc.collide(model, contact, V0).restitution) + SIGMA * rng.standard_normal(V0.size)
        )
    return truth, data


def main():
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    log = Log(__file__)
    log.machine()
    contact = jc.Contact.sphere_wall(jc.material("LCS"), jc.material("SS"))
    truth, data = simulate(count, contact, np.random.default_rng(2026))
    start = jc.NonNewtonianDashpot(np.float64(np.exp(12.3)), np.float64(1.7))
    t = time.perf_counter()
    post = jc.posterior_batch(start, contact, [V0] * count, data, sigma=SIGMA, prior=BOUNDS, method="master")
    seconds = time.perf_counter() - t
    rhat = np.asarray(post.rhat)
    log.say(
        f"{count} datasets simulated by the ODE solve, posteriors on the master path (4 chains × 1000 after "
        f"1000 warm-up) in one call: {seconds:.1f} s (compile included); R-hat ≤ 1.01 for "
        f"{np.mean(np.all(rhat <= 1.01, axis=1)):.1%} of datasets (max {rhat.max():.4f}); divergences "
        f"{int(np.sum(post.divergences))} of {count * 4000}"
    )
    draws = np.asarray(post.draws)
    thinned = draws[:, :, ::THIN].reshape(count, -1, 2)
    ranks = np.sum(thinned < truth[:, None, :], axis=1)
    for k, name in enumerate(post.names):
        observed = np.bincount(ranks[:, k] * BINS // (thinned.shape[1] + 1), minlength=BINS)
        line = (
            f"  {name}: rank χ² p = {stats.chisquare(observed).pvalue:.3f} ({BINS} bins: {observed.tolist()})"
        )
        for coverage in (0.5, 0.9):
            tail = (1 - coverage) / 2
            low, high = np.quantile(draws.reshape(count, -1, 2)[:, :, k], [tail, 1 - tail], axis=1)
            inside = int(np.sum((low <= truth[:, k]) & (truth[:, k] <= high)))
            lo, hi = stats.binom.interval(0.99, count, coverage)
            line += f"; {coverage:.0%} interval covers {inside}/{count} (99 % bounds {lo:.0f}-{hi:.0f})"
        log.say(line)
    log.append()


if __name__ == "__main__":
    main()
