"""Compile and first-fit times (issue 14, item 4), each case in a fresh Python process on this
machine, printed side by side:

1. `jc.collide` of the non-Newtonian dashpot (LCS on SS) at 128 velocities, as a function of
   θ = (log μ, n) under `jax.jit`: the forward solve, `jax.jacfwd` and `jax.grad` of the summed
   restitution. Compile = the first call minus the median of the next 5.
2. The first `jc.calibrate` call on 12 points (generated from Table 3), both methods, compile
   included.
3. `jaxcontact fit` on the bundled example (`data/example_LCS_on_SS_generated_from_table3.csv`) against
   the scipy script a user would write instead (`benchmarks/scipy_fit.py`), wall time of each
   process, in the same run.
4. The steady forward solve and the solve with sensitivities for (log μ, n), per collision, at
   10^4 velocities (SS on SS, Table 3), medians of 5.

Prints its figures and appends them, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/compile_timing.py` (or `make bench`).
"""

import pathlib
import subprocess
import sys
import time

from _common import Log, run_json

ROOT = pathlib.Path(__file__).resolve().parent.parent

COMPILE = """
import json, statistics, sys, time
import jax, jax.numpy as jnp
jax.config.update("jax_enable_x64", True)
import jaxcontact as jc
mats = jc.materials()
contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
v = jnp.linspace(0.8, 2.6, 128)
def e(theta):
    return jc.collide(jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1]), contact, v).restitution
fn = {"forward": e, "jacfwd": jax.jacfwd(e), "grad": jax.grad(lambda t: jnp.sum(e(t)))}[sys.argv[1]]
fn = jax.jit(fn)
theta = jnp.array([jnp.log(1.35e5), 1.72])
t = time.perf_counter(); jax.block_until_ready(fn(theta)); first = time.perf_counter() - t
runs = []
for _ in range(5):
    t = time.perf_counter(); jax.block_until_ready(fn(theta)); runs.append(time.perf_counter() - t)
print(json.dumps(first - statistics.median(runs)))
"""

FIRST_FIT = """
import json, sys, time
import jax, numpy as np
jax.config.update("jax_enable_x64", True)
import jaxcontact as jc
mats = jc.materials()
contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
v0 = np.linspace(0.8, 2.6, 12)
e = np.asarray(jc.collide(jc.NonNewtonianDashpot(1.35e5, 1.72), contact, v0).restitution)
start = jc.starting_model(jc.NonNewtonianDashpot, contact, v0, e)
t = time.perf_counter()
cal = jc.calibrate(start, contact, v0, e, method=sys.argv[1])
jax.block_until_ready(cal.params)
print(json.dumps([time.perf_counter() - t, bool(cal.converged)]))
"""

# The sphere is argv[1] (default SS), on the SS plate; PP with the reproduction's assumed properties.
STEADY = """
import json, sys
import jax, jax.numpy as jnp, numpy as np
jax.config.update("jax_enable_x64", True)
from _common import median_time
import jaxcontact as jc
mats = jc.materials()
sphere = sys.argv[1] if len(sys.argv) > 1 else "SS"
particle = jc.assumed_materials("particle/wall")[sphere] if sphere == "PP" else mats[sphere]
contact = jc.Contact.sphere_wall(particle, mats["SS"])
model = jc.particle_wall_parameters()[sphere].model()
v = jnp.asarray(np.random.default_rng(0).uniform(0.8, 2.6, 10_000))
def e(theta):
    return jc.collide(jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1]), contact, v).restitution
theta = jnp.array([jnp.log(model.mu), model.n])
forward, jacfwd = jax.jit(e), jax.jit(jax.jacfwd(e))
jax.block_until_ready((forward(theta), jacfwd(theta)))
print(json.dumps([median_time(lambda: forward(theta)) / 1e4, median_time(lambda: jacfwd(theta)) / 1e4]))
"""


def wall(command) -> float:
    t = time.perf_counter()
    subprocess.run(command, check=False, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t


def main():
    log = Log(__file__)
    say = log.say
    log.machine()
    compiles = {}
    for case in ("forward", "jacfwd", "grad"):
        compiles[case], error = run_json(COMPILE, case)
        if error:
            say(f"1. {case}: failed ({error})")
    if all(compiles.values()):
        f = compiles["forward"]
        say(
            f"1. compile, 128 velocities: forward {f:.1f} s, jacfwd {compiles['jacfwd']:.1f} s "
            f"({compiles['jacfwd'] / f:.2f}x), grad {compiles['grad']:.1f} s ({compiles['grad'] / f:.2f}x)"
        )
    for method in ("lm", "optax"):
        out, error = run_json(FIRST_FIT, method)
        say(
            f"2. first jc.calibrate call, 12 points, {method}: "
            + (f"{out[0]:.1f} s, compile included (converged: {out[1]})" if out else f"failed ({error})")
        )
    example = "data/example_LCS_on_SS_generated_from_table3.csv"
    cli = [str(ROOT / ".venv" / "bin" / "jaxcontact"), "fit", example, "--sphere", "LCS", "--wall", "SS"]
    cli += ["--json", "/tmp/jaxcontact-bench-fit.json"]
    scipy = [sys.executable, str(ROOT / "benchmarks" / "scipy_fit.py")]
    ours, theirs = wall(cli), wall(scipy)
    say(
        f"3. `jaxcontact fit` on the bundled example: {ours:.1f} s wall; the scipy script "
        f"(benchmarks/scipy_fit.py): {theirs:.1f} s; ratio {ours / theirs:.2f}"
    )
    out, error = run_json(STEADY)
    if out:
        say(
            f"4. steady, 10^4 velocities (SS on SS): forward {out[0] * 1e6:.1f} us per collision, with "
            f"sensitivities for (log mu, n) (jacfwd) {out[1] * 1e6:.1f} us ({out[1] / out[0]:.2f}x)"
        )
    else:
        say(f"4. steady: failed ({error})")
    log.append()


if __name__ == "__main__":
    main()
