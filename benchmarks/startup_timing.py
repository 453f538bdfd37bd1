"""Time to the first answer in a fresh process (issue 23): each case is a new Python process, run
cold (an empty jaxcontact cache of compiled executables) and then warm (a second process on the
cache the first one filled), with the scipy script a user would write instead (`scipy_fit.py`)
and `import diffrax` in the same run. Prints the medians of ROUNDS rounds (default 3) as a table,
in seconds of wall time, and appends it, with the machine, to `benchmarks/RESULTS.md`.

Cases: `import jaxcontact`; the first `collide` at 128 velocities after import; the first
`jax.jacfwd` of the restitution with respect to (ln μ, n) after import; the notebook fit (import,
load the bundled example, `starting_model`, the first `calibrate`), whole process; the first
`calibrate(method="optax")` and `calibrate(method="master")`; `jaxcontact fit` on the bundled
example, whole process.

Run: `.venv/bin/python benchmarks/startup_timing.py [ROUNDS]` (or `make bench`).
"""

import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

from _common import Log

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "data" / "example_LCS_on_SS_generated_from_table3.csv"

_SETUP = f"""
import time
T0 = time.perf_counter()
import jax
jax.config.update("jax_enable_x64", True)
import jaxcontact as jc
import numpy as np
T1 = time.perf_counter()
mats = jc.materials()
data = jc.load_restitution({str(EXAMPLE)!r})
contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
"""

_FIRST_CALIBRATE = """
start = jc.starting_model(jc.NonNewtonianDashpot, contact, data.v0, data.restitution)
t = time.perf_counter()
jax.block_until_ready(jc.calibrate(start, contact, data.v0, data.restitution, method="{method}").params)
print(time.perf_counter() - t)
"""

# Each prints one number: the seconds the case measures.
CASES = {
    "import jaxcontact": "import time\nt = time.perf_counter()\nimport jaxcontact\n"
    "print(time.perf_counter() - t)",
    "first collide, 128 velocities": _SETUP
    + """
model = jc.NonNewtonianDashpot(1.35e5, 1.72)
t = time.perf_counter()
jax.block_until_ready(jc.collide(model, contact, np.linspace(0.8, 2.6, 128)).restitution)
print(time.perf_counter() - t)
""",
    "first jacfwd in (ln mu, n)": _SETUP
    + """
v = np.linspace(0.8, 2.6, 128)
e = lambda th: jc.collide(jc.NonNewtonianDashpot(jax.numpy.exp(th[0]), th[1]), contact, v).restitution
t = time.perf_counter()
jax.block_until_ready(jax.jacfwd(e)(jax.numpy.array([np.log(1.35e5), 1.72])))
print(time.perf_counter() - t)
""",
    "notebook fit, whole process": _SETUP
    + """
start = jc.starting_model(jc.NonNewtonianDashpot, contact, data.v0, data.restitution)
cal = jc.calibrate(start, contact, data.v0, data.restitution, sigma=data.sigma)
jax.block_until_ready(cal.params)
print(time.perf_counter() - T0)
""",
    **{
        f"first calibrate, {method}": _SETUP + _FIRST_CALIBRATE.format(method=method)
        for method in ("optax", "master")
    },
}


def _python(code: str, env) -> float:
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return float(done.stdout.split()[-1])


def _wall(command, env) -> float:
    t = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(done.stderr[-2000:])
    return time.perf_counter() - t


def _round(results):
    """One round: every case cold then warm, each in a fresh cache; diffrax and scipy once."""
    cli = [str(ROOT / ".venv" / "bin" / "jaxcontact"), "fit", str(EXAMPLE), "--sphere", "LCS", "--wall", "SS"]
    for name, code in [*CASES.items(), ("jaxcontact fit, whole process", cli)]:
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, JAXCONTACT_CACHE_DIR=cache)
            for state in ("cold", "warm"):
                run = _wall if isinstance(code, list) else _python
                results.setdefault((name, state), []).append(run(code, env))
    plain = dict(os.environ)
    code = "import time\nt = time.perf_counter()\nimport diffrax\nprint(time.perf_counter() - t)"
    results.setdefault(("import diffrax", "-"), []).append(_python(code, plain))
    scipy = [sys.executable, str(ROOT / "benchmarks" / "scipy_fit.py")]
    results.setdefault(("scipy script, whole process", "-"), []).append(_wall(scipy, plain))


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    log = Log(__file__)
    log.machine()
    results = {}
    for r in range(rounds):
        _round(results)
        print(f"round {r + 1}/{rounds}: done", flush=True)
    med = {k: statistics.median(v) for k, v in results.items()}
    log.say(
        f"Wall seconds, medians of {rounds}, each a fresh process (cold: empty cache; warm: the next one):"
    )
    log.say(f"  {'case':34} {'cold':>7} {'warm':>7}")
    for name in [*CASES, "jaxcontact fit, whole process"]:
        log.say(f"  {name:34} {med[name, 'cold']:7.2f} {med[name, 'warm']:7.2f}")
    diffrax, scipy = med["import diffrax", "-"], med["scipy script, whole process", "-"]
    log.say(f"  {'import diffrax':34} {diffrax:7.2f}")
    log.say(f"  {'scipy script, whole process':34} {scipy:7.2f}")
    for name in ("notebook fit, whole process", "jaxcontact fit, whole process"):
        cold, warm = med[name, "cold"] / scipy, med[name, "warm"] / scipy
        log.say(f"  {name}: cold / scipy = {cold:.2f}, warm / scipy = {warm:.2f}")
    log.say(json.dumps({f"{k[0]} ({k[1]})": round(v, 3) for k, v in med.items()}))
    log.append()


if __name__ == "__main__":
    main()
