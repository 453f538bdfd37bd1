"""`posterior_oblique`'s cost (issue 34): μ and k_t of Kharaz et al.'s 24 measured points (digitised
by others) on Chung & Ooi's test 4 contact (Tsuji, e = 0.98; `mindlin_rescale/force`), in one
process with jaxcontact's cache off:

- the notebook's settings, 4 chains × 100 draws after 100 warm-up steps: the first call (it
  compiles) and a second (new seed), and the seconds per NUTS step of all chains;
- the defaults, 4 chains × 1000 draws after 1000 warm-up steps, once compiled.

Each line gives the wall seconds, the largest R-hat, the smallest ESS, the divergences, and the
log-density gradients evaluated (each one oblique solve with derivatives per data point), with μ's
posterior mean and sd beside the least-squares μ ± its standard error.

Run: `.venv/bin/python benchmarks/oblique_posterior.py [--no-defaults]`.
"""

import os
import sys
import time

os.environ.setdefault("JAXCONTACT_CACHE_DIR", "")  # (compile times are part of the figures)

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

from _common import Log  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

ALUMINA_ON_RIGID_PLANE = jc.Material(
    name="alumina (rigid plane: 2E)", youngs_modulus=7.6e11, poisson_ratio=0.23, density=4000.0, radius=2.5e-3
)


def _run(log, label, seed, **settings):
    contact = jc.Contact.sphere_wall(ALUMINA_ON_RIGID_PLANE, ALUMINA_ON_RIGID_PLANE)
    k = float(jc.mindlin_stiffness(ALUMINA_ON_RIGID_PLANE, ALUMINA_ON_RIGID_PLANE))
    start = jc.Friction(mu=0.1, stiffness=k, tangential="mindlin_rescale/force")
    t = time.perf_counter()
    post = jc.posterior_oblique(
        jc.Tsuji.from_restitution(0.98, contact),
        start,
        contact,
        jc.kharaz_measurements(),
        fit=("mu", "stiffness"),
        seed=seed,
        progress=False,
        **settings,
    )
    seconds = time.perf_counter() - t
    steps = settings["num_warmup"] + settings["num_samples"]
    mu = np.exp(post.values()[:, 0])
    cal = post.calibration
    chains = settings["num_chains"]
    log.say(
        f"  {label:38} {seconds:7.1f} s ({seconds / steps:.3f} s per step of {chains} chains)  "
        f"max R-hat {float(np.max(post.rhat)):.3f}  min ESS {float(np.min(post.ess)):.0f}  "
        f"divergences {int(np.sum(post.divergences))}  gradients {int(post.gradient_evaluations)}  "
        f"μ {mu.mean():.5f} ± {mu.std():.5f} (least squares {float(cal.friction.mu):.5f} ± "
        f"{float(cal.friction.mu * cal.standard_errors[0]):.5f})"
    )


def main():
    log = Log(__file__)
    log.machine()
    log.say("jc.posterior_oblique, Kharaz et al. (24 points), fit (μ, k_t), mindlin_rescale/force:")
    notebook = dict(num_chains=4, num_samples=100, num_warmup=100)
    _run(log, "4 × 100 after 100: first call", 0, **notebook)
    _run(log, "4 × 100 after 100: compiled", 1, **notebook)
    if "--no-defaults" not in sys.argv:
        defaults = dict(num_chains=4, num_samples=1000, num_warmup=1000)
        _run(log, "4 × 1000 after 1000: first call", 0, **defaults)
        _run(log, "4 × 1000 after 1000: compiled", 1, **defaults)
    log.append()


if __name__ == "__main__":
    main()
