"""Time `jc.collide` on 10,000 velocities (NonNewtonianDashpot, SS on the SS plate): compile, then the
median of 5 steady-state calls. Prints its figures.

Run: `.venv/bin/python benchmarks/collide_timing.py`.
"""

import platform
import statistics
import time

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402

import jaxcontact as jc  # noqa: E402


def main():
    m = jc.materials()
    contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
    model = jc.particle_wall_parameters()["SS"].model()
    v0 = jnp.linspace(0.05, 3.0, 10_000)
    t = time.perf_counter()
    out = jax.block_until_ready(jc.collide(model, contact, v0))
    first = time.perf_counter() - t
    runs = []
    for i in range(5):
        t = time.perf_counter()
        jax.block_until_ready(jc.collide(model, contact, v0 * (1 + 1e-6 * (i + 1))))
        runs.append(time.perf_counter() - t)
    steady = statistics.median(runs)
    machine = platform.processor() or platform.machine()
    print(f"machine: {machine}, {jax.device_count()} {jax.default_backend()} device(s)")
    print(f"first call (compile + run): {first:.2f} s; compile ≈ {first - steady:.2f} s")
    per = steady / 1e4 * 1e6
    print(f"steady state, median of 5: {steady:.3f} s for 10^4 = {per:.1f} µs per collision")
    print(
        f"solver steps per collision: mean {float(out.num_steps.mean()):.1f}, max {int(out.num_steps.max())}"
    )


if __name__ == "__main__":
    main()
