"""Collide throughput against the scipy route a user would write (issue 5, items 1, 2 and 6, and the
2-device split). NonNewtonianDashpot, SS sphere on the SS plate (Table 3), velocities over 0.05-3 m/s.

1. `jc.collide` on 10^4 velocities: compile, steady-state median of 5, µs per collision, solver steps,
   vector-field evaluations (Dopri5: 6 per accepted step, FSAL), max restitution error against a tight
   solve (rtol 1e-12).
2. scipy `solve_ivp` with a terminal event in a Python loop over 300 of the same velocities, DOP853 and
   LSODA, at the loosest rtol from a ladder whose max restitution error is no worse than (1)'s.
3. float32 against float64: speed and restitution error.
4. The same 10^4 split over 2 forced CPU devices (`mesh=jc.batch_mesh()`), in a subprocess.

Prints its figures and appends them, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/collide_timing.py` (or `make bench`).
"""

import datetime
import math
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import textwrap
import time

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import jaxcontact as jc  # noqa: E402

N = 10_000
N_SCIPY = 300
REPEATS = 5
RESULTS = pathlib.Path(__file__).parent / "RESULTS.md"


def _setup():
    m = jc.materials()
    contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
    model = jc.particle_wall_parameters()["SS"].model()
    return contact, model, np.linspace(0.05, 3.0, N)


def _time(fn, repeats=REPEATS):
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        runs.append(time.perf_counter() - t)
    return statistics.median(runs)


def _scipy_restitution(mass, stiffness, damping, n, v0, method, rtol):
    def rhs(t, y):
        d = max(y[0], 0.0)
        return [y[1], -(stiffness * d**1.5 + damping * d * math.copysign(abs(y[1]) ** n, y[1])) / mass]

    def separation(t, y):
        return y[0]

    separation.terminal, separation.direction = True, -1
    scale = (mass * v0**2 / stiffness) ** 0.4
    sol = solve_ivp(
        rhs,
        (0.0, 100 * scale / v0),
        [0.0, v0],
        method=method,
        rtol=rtol,
        atol=[rtol * 1e-2 * scale, rtol * 1e-2 * v0],
        events=separation,
    )
    return -sol.y_events[0][0][1] / v0


def main():
    lines = []

    def say(text):
        print(text, flush=True)
        lines.append(text)

    contact, model, v0 = _setup()
    machine = f"{platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores".replace(" ,", ",")
    say(f"machine: {machine}; {jax.device_count()} {jax.default_backend()} device(s); jax {jax.__version__}")

    # 1. collide
    x = jnp.asarray(v0)
    t = time.perf_counter()
    out = jax.block_until_ready(jc.collide(model, contact, x))
    first = time.perf_counter() - t
    steady = _time(lambda: jc.collide(model, contact, x * (1 + 1e-9)))
    per = steady / N * 1e6
    tight = jc.collide(model, contact, x, rtol=1e-12, atol=1e-14, max_steps=4096)
    err64 = float(np.max(np.abs(np.asarray(out.restitution) - np.asarray(tight.restitution))))
    steps = np.asarray(out.num_steps)
    say(f"1. collide, 10^4 velocities: first call {first:.2f} s (compile ≈ {first - steady:.2f} s)")
    say(f"   steady state, median of {REPEATS}: {steady:.3f} s = {per:.1f} µs per collision")
    say(
        f"   solver steps per collision: mean {steps.mean():.1f}, max {steps.max()}; "
        f"vector-field evaluations ≈ {6 * steps.mean():.0f} per collision (6 per step)"
    )
    say(f"   max |e - e_tight| = {err64:.1e}")

    # 2. scipy at matched error
    sample = v0[:: N // N_SCIPY][:N_SCIPY]
    ref = np.asarray(tight.restitution)[:: N // N_SCIPY][:N_SCIPY]
    mass, stiffness = float(contact.mass), float(contact.hertz_stiffness)
    damping = float(model.damping_coefficient(contact))
    for method in ("DOP853", "LSODA"):
        chosen = None
        for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
            e = np.array(
                [_scipy_restitution(mass, stiffness, damping, model.n, v, method, rtol) for v in sample[::10]]
            )
            if np.max(np.abs(e - ref[::10])) <= err64:
                chosen = rtol
                break
        if chosen is None:
            say(f"2. scipy {method}: no rtol down to 1e-12 reached the error of (1)")
            continue
        t = time.perf_counter()
        e = np.array(
            [_scipy_restitution(mass, stiffness, damping, model.n, v, method, chosen) for v in sample]
        )
        dt = time.perf_counter() - t
        scipy_per = dt / N_SCIPY * 1e6
        say(
            f"2. scipy {method} at rtol {chosen:g} (max error {np.max(np.abs(e - ref)):.1e} on {N_SCIPY}): "
            f"{scipy_per:.0f} µs per collision; jaxcontact is {scipy_per / per:.0f}x faster"
        )

    # 3. float32, in a process without x64 (diffrax's events mix dtypes otherwise)
    code32 = textwrap.dedent(
        """
        import statistics, time
        import jax
        import jax.numpy as jnp
        import numpy as np
        import jaxcontact as jc

        m = jc.materials()
        contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
        model = jc.particle_wall_parameters()["SS"].model()
        x = jnp.linspace(0.05, 3.0, 10_000, dtype=jnp.float32)
        out = jax.block_until_ready(jc.collide(model, contact, x))
        runs = []
        for _ in range(5):
            t = time.perf_counter()
            jax.block_until_ready(jc.collide(model, contact, x * jnp.float32(1 + 1e-6)))
            runs.append(time.perf_counter() - t)
        np.save("/tmp/jaxcontact_bench_e32.npy", np.asarray(out.restitution, np.float64))
        print(statistics.median(runs))
        """
    )
    proc = subprocess.run([sys.executable, "-c", code32], capture_output=True, text=True)
    if proc.returncode == 0:
        steady32 = float(proc.stdout.split()[-1])
        e32 = np.load("/tmp/jaxcontact_bench_e32.npy")
        err32 = float(np.max(np.abs(e32 - np.asarray(tight.restitution))))
        say(
            f"3. float32: {steady32 / N * 1e6:.1f} µs per collision "
            f"({steady / steady32:.2f}x float64's speed); "
            f"max |e32 - e_tight| = {err32:.1e}"
        )
    else:
        say(f"3. float32: failed: {proc.stderr.strip().splitlines()[-1]}")

    # 4. two forced CPU devices
    code = textwrap.dedent(
        """
        import statistics, time
        import jax
        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp
        import jaxcontact as jc

        m = jc.materials()
        contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
        model = jc.particle_wall_parameters()["SS"].model()
        x, mesh = jnp.linspace(0.05, 3.0, 10_000), jc.batch_mesh()
        jax.block_until_ready(jc.collide(model, contact, x, mesh=mesh))
        runs = []
        for _ in range(5):
            t = time.perf_counter()
            jax.block_until_ready(jc.collide(model, contact, x * (1 + 1e-9), mesh=mesh))
            runs.append(time.perf_counter() - t)
        print(statistics.median(runs))
        """
    )
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    if proc.returncode == 0:
        two = float(proc.stdout.split()[-1])
        say(f"4. mesh of 2 CPU devices: {two:.3f} s for 10^4 (median of 5) = {steady / two:.2f}x one device")
    else:
        say(f"4. mesh of 2 CPU devices: failed: {proc.stderr.strip().splitlines()[-1]}")

    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    with RESULTS.open("a", encoding="utf-8") as f:
        f.write(f"\n## collide_timing.py, {stamp}\n\n```\n" + "\n".join(lines) + "\n```\n")
    print(f"appended to {RESULTS}")


if __name__ == "__main__":
    main()
