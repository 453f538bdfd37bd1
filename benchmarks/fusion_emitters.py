"""XLA's CPU fusion emitters for jaxcontact's own executables (issue 34's sixth stop): the elemental
ones, which jaxcontact asks for (`jaxcontact._util.compiled.compiler_options`), against XLA's
default MLIR ones, which a caller gets by setting `XLA_FLAGS=--xla_cpu_use_fusion_emitters=true`
(jaxcontact then keeps the caller's choice).

Each case runs in a fresh process with jaxcontact's cache of executables off, the two settings
alternating, ROUNDS rounds (default 3): the first call (trace and compile, and one run), the
steady median of 15 calls, and the largest relative difference between the two settings' results.
Cases, all eager (through jaxcontact's compiled entry points): `collide` of the non-Newtonian
dashpot (SS sphere on the SS plate, Table 3) at 1024 velocities; `collide_oblique` of
Kuwabara-Kono with Mindlin's spring on Chung & Ooi's alumina at 1024 angles; `calibrate` (`lm`)
of the bundled example, generated from Table 3.

Prints the medians as a table and appends it, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/fusion_emitters.py [ROUNDS]`.
"""

import os
import pathlib
import statistics
import sys

from _common import Log, run_json
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "data" / "example_LCS_on_SS_generated_from_table3.csv"

_CASE = f"""
import json, statistics, sys, time
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp
import numpy as np
import jaxcontact as jc
from jaxcontact._util.compiled import compiler_options

case = sys.argv[1]
mats = jc.materials()
if case == "collide":
    contact = jc.Contact.sphere_wall(mats["SS"], mats["SS"])
    model = jc.particle_wall_parameters()["SS"].model()
    v = np.linspace(0.05, 3.0, 1024)
    call = lambda: jc.collide(model, contact, v).restitution
elif case == "collide_oblique":
    alumina = jc.Material(name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0,
                          radius=2.5e-3)
    contact = jc.Contact.sphere_wall(alumina, alumina)
    friction = jc.Friction(mu=0.092, stiffness=jc.mindlin_stiffness(alumina, alumina))
    th = np.radians(np.linspace(2.0, 89.0, 1024))
    call = lambda: jc.collide_oblique(jc.KuwabaraKono(1e4), friction, contact, 3.9 * np.cos(th),
                                      3.9 * np.sin(th)).rebound_angle
else:
    data = jc.load_restitution({str(EXAMPLE)!r})
    contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
    start = jc.NonNewtonianDashpot(1.0e5, 1.5)
    call = lambda: jc.calibrate(start, contact, data.v0, data.restitution).params
t = time.perf_counter()
out = np.asarray(jax.block_until_ready(call()))
first = time.perf_counter() - t
runs = []
for _ in range(15):
    t = time.perf_counter()
    jax.block_until_ready(call())
    runs.append(time.perf_counter() - t)
print(json.dumps([first, statistics.median(runs), out.tolist(), compiler_options()]))
"""

CASES = ("collide", "collide_oblique", "calibrate")
SETTINGS = {
    "elemental (jaxcontact's)": "",
    "MLIR (XLA's default)": "--xla_cpu_use_fusion_emitters=true",
}


def main(rounds: int) -> None:
    log = Log(__file__)
    log.machine()
    base = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    base["JAXCONTACT_CACHE_DIR"] = ""
    runs = {(case, s): [] for case in CASES for s in SETTINGS}
    for r in range(rounds):
        for case in CASES:
            for setting, flags in SETTINGS.items():
                env = dict(base, XLA_FLAGS=flags) if flags else base
                result, error = run_json(_CASE, case, env=env)
                if error:
                    raise SystemExit(f"{case}, {setting}: {error}")
                runs[case, setting].append(result)
                first, steady, _, options = result
                print(
                    f"round {r + 1}: {case}, {setting}: {first:.2f} s, then {1e3 * steady:.2f} ms, {options}"
                )
    log.say(f"{rounds} rounds, medians; first call = trace + compile + one run, in a fresh process")
    log.say("| case | emitters | first call, s | steady call, ms | max relative difference |")
    log.say("|---|---|---|---|---|")
    for case in CASES:
        outs = [np.asarray(runs[case, s][0][2]) for s in SETTINGS]
        diff = float(np.nanmax(np.abs(outs[0] - outs[1]) / np.nanmax(np.abs(outs[1]))))
        for setting in SETTINGS:
            first = statistics.median(x[0] for x in runs[case, setting])
            steady = statistics.median(x[1] for x in runs[case, setting])
            log.say(f"| {case} | {setting} | {first:.2f} | {1e3 * steady:.2f} | {diff:.1e} |")
    log.append()


if __name__ == "__main__":
    main(int(sys.argv[1]) if sys.argv[1:] else 3)
