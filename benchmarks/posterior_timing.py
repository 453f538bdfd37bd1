"""Posterior sampling speed (issue 24): 4 chains × 1000 draws after 1000 warm-up steps on the bundled
example (LCS on SS, 12 points, generated from Table 3), on the master path and on the ODE path.

- *once compiled*: a second call in the same process (new seed), medians of ROUNDS (default 3);
- *first call, fresh process*: cold (an empty jaxcontact cache) and warm (the next process, which
  loads the compiled sampler from the cache), whole `jc.posterior` call after import.

Each line gives the wall seconds, the largest R-hat, the divergences and the log-density gradients
evaluated (each is one simulated collision per data point, with its derivatives). The ODE path runs
once, with ODE_STEPS draws after ODE_STEPS warm-up steps, and its time is also scaled to 1000 + 1000
(NUTS costs about the same per step in warm-up and draws); `--no-ode` leaves it out. Appends the
figures to `benchmarks/RESULTS.md`.

Run: `.venv/bin/python benchmarks/posterior_timing.py [ROUNDS] [--no-ode]`.
"""

import json
import os
import pathlib
import statistics
import sys
import tempfile

from _common import Log, run_json

ROOT = pathlib.Path(__file__).resolve().parent.parent
ODE_STEPS = 200  # the ODE path's draws and warm-up steps (its 1000 + 1000 take many minutes)
EXAMPLE = ROOT / "data" / "example_LCS_on_SS_generated_from_table3.csv"

_CODE = f"""
import json, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import numpy as np
import jaxcontact as jc
method, calls, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
data = jc.load_restitution({str(EXAMPLE)!r})
contact = jc.Contact.sphere_wall(jc.material("LCS"), jc.material("SS"))
start = jc.starting_model(jc.NonNewtonianDashpot, contact, data.v0, data.restitution)
out = []
for seed in range(calls):
    t = time.perf_counter()
    post = jc.posterior(start, contact, data.v0, data.restitution, sigma=data.sigma, method=method,
                        seed=seed, progress=False, num_samples=steps, num_warmup=steps)
    jax.block_until_ready(post.draws)
    out.append(dict(seconds=time.perf_counter() - t, rhat=float(np.max(post.rhat)),
                    divergences=int(np.sum(post.divergences)),
                    gradients=int(post.gradient_evaluations)))
print(json.dumps(out))
"""


def _run(method: str, calls: int, cache: str, steps: int):
    env = dict(os.environ, JAXCONTACT_CACHE_DIR=cache)
    out, error = run_json(_CODE, method, calls, steps, env=env)
    if error:
        raise RuntimeError(error)
    return out


def _line(log, label, runs):
    seconds = statistics.median(r["seconds"] for r in runs)
    worst = max(r["rhat"] for r in runs)
    divergences = sum(r["divergences"] for r in runs)
    gradients = statistics.median(r["gradients"] for r in runs)
    log.say(
        f"  {label:44} {seconds:8.2f} s   max R-hat {worst:.4f}   divergences {divergences}   "
        f"gradients {gradients:.0f}"
    )
    return seconds


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    rounds = int(args[0]) if args else 3
    log = Log(__file__)
    log.machine()
    log.say("jc.posterior, 4 chains × 1000 draws after 1000 warm-up steps, bundled example (12 points):")
    figures = {}
    for method in ["master"] + ([] if "--no-ode" in sys.argv else ["ode"]):
        steps = 1000 if method == "master" else ODE_STEPS
        if steps != 1000:
            log.say(
                f"  ({method}: {steps} draws after {steps} warm-up steps; × {1000 / steps:g} for 1000 + 1000)"
            )
        with tempfile.TemporaryDirectory() as cache:
            calls = 1 + (rounds if method == "master" else 1)
            runs = _run(method, calls, cache, steps)  # cold: the first call compiles; then compiled ones
            figures[method, "cold"] = _line(log, f"{method}: first call, fresh process, cold", runs[:1])
            warm = _run(method, 1, cache, steps)
            figures[method, "warm"] = _line(log, f"{method}: first call, fresh process, warm", warm)
            median = "median" if len(runs) > 2 else "one call"
            figures[method, "compiled"] = _line(log, f"{method}: once compiled ({median})", runs[1:])
            if steps != 1000:
                log.say(
                    f"  {method}: once compiled, scaled to 1000 + 1000: "
                    f"{figures[method, 'compiled'] * 1000 / steps:.0f} s"
                )
    log.say(json.dumps({f"{k[0]} {k[1]}": round(v, 3) for k, v in figures.items()}))
    log.append()


if __name__ == "__main__":
    main()
