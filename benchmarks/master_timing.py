"""The master-curve fast path against the ODE path and scipy (issue 7): throughput of
`collide(..., method="master")` and `method="ode"` (defaults) on the same 10^5 SS-on-SS
velocities, scipy `solve_ivp` (DOP853, rtol 1e-10) per collision, the one-point inverse and the
two-point (μ, n) fit. Medians of 5 after a warm-up call; prints and appends to RESULTS.md.

Run: `.venv/bin/python benchmarks/master_timing.py`
"""

import pathlib
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from _common import Log, median_time  # noqa: E402
from _scipy_route import restitution as scipy_restitution  # noqa: E402


def warm_median_time(fn, repeats=5):
    """One warm-up call (compiling), then the median of `repeats` timed calls, in s."""
    jax.block_until_ready(fn())
    return median_time(fn, repeats)


def main():
    log = Log(__file__)
    log.machine()
    m = jc.materials()
    p = jc.particle_wall_parameters()["SS"]
    contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
    model = p.model()
    n = 10**5
    v0 = jnp.linspace(0.05, 3.0, n)
    fast = warm_median_time(lambda: jc.collide(model, contact, v0, method="master").restitution)
    slow = warm_median_time(lambda: jc.collide(model, contact, v0).restitution, repeats=3)
    e_fast = np.asarray(jc.collide(model, contact, v0, method="master").restitution)
    e_slow = np.asarray(jc.collide(model, contact, v0).restitution)
    k_stiff = float(contact.hertz_stiffness)
    sample = np.asarray(v0[:: n // 20])
    t = time.perf_counter()
    for v in sample:
        scipy_restitution(float(contact.mass), k_stiff, 4 * np.pi * p.mu, p.n, float(v))
    scipy_each = (time.perf_counter() - t) / sample.size
    log.say(f"SS on SS, Table 3 (mu={p.mu:g}, n={p.n}), {n} velocities over 0.05-3 m/s, float64:")
    log.say(f"  master: {fast:.4f} s = {fast / n * 1e9:.0f} ns per collision")
    log.say(f"  ode (defaults): {slow:.3f} s = {slow / n * 1e6:.1f} µs per collision")
    log.say(f"  scipy DOP853 rtol 1e-10: {scipy_each * 1e6:.0f} µs per collision (20 collisions)")
    log.say(f"  master vs ode: {slow / fast:.0f}x; master vs scipy: {scipy_each / (fast / n):.0f}x")
    log.say(f"  max |e_master - e_ode| over the batch: {np.max(np.abs(e_fast - e_slow)):.1e}")
    e = np.asarray(jc.collide(model, contact, jnp.array([0.8, 2.6]), method="master").restitution)
    inv = warm_median_time(lambda: jc.NonNewtonianDashpot.from_restitution(e[0], 0.8, p.n, contact).mu)
    fit = warm_median_time(lambda: jc.fit_master(np.array([0.8, 2.6]), e, contact).model.mu)
    log.say(
        f"  one-point inverse (mu given n): {inv * 1e3:.2f} ms; two-point (mu, n) fit: {fit * 1e3:.1f} ms"
    )
    log.append()


if __name__ == "__main__":
    main()
