"""The master-curve fast path against the ODE path and scipy (issues 7, 17): throughput of
`collide(..., method="master")` and `method="ode"` (defaults) on the same 10^5 and 10^6
velocities (the non-Newtonian dashpot and Kuwabara-Kono), their ratio, the memory-bandwidth bound
of the same call on this machine, scipy `solve_ivp` (DOP853, rtol 1e-10) per collision, the
one-point inverse and the two-point (μ, n) fit. Medians after a warm-up call; prints and appends
to RESULTS.md.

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


def _floor(n: int) -> float:
    """Seconds for the least a collision call must do on this machine: read 10^n velocities and
    write the ten fields of a Collision (one fused elementwise pass, no table): the memory-bandwidth
    bound of the same evaluation."""
    v0 = jnp.linspace(0.05, 3.0, n)
    f = jax.jit(lambda v: tuple(v * (k + 1.0) for k in range(8)) + (v > 0, (v > 0).astype(jnp.int32)))
    return warm_median_time(lambda: f(v0))


def _side_by_side(log, label, model, contact, n):
    """master and ODE (defaults) on the same n velocities; returns (master s, ode s)."""
    v0 = jnp.linspace(0.05, 3.0, n)
    fast = warm_median_time(lambda: jc.collide(model, contact, v0, method="master").restitution)
    few = v0[:: n // 10**5]  # the ODE path on 10^5 of them (its cost is flat per collision)
    slow = warm_median_time(lambda: jc.collide(model, contact, few).restitution, repeats=3) * n / few.size
    e_fast = np.asarray(jc.collide(model, contact, few, method="master").restitution)
    e_slow = np.asarray(jc.collide(model, contact, few).restitution)
    log.say(
        f"  {label}: master {fast / n * 1e9:.0f} ns per collision, ode (defaults) {slow / n * 1e6:.1f} µs; "
        f"ratio {slow / fast:.0f}x; max |e_master - e_ode| {np.max(np.abs(e_fast - e_slow)):.1e}"
    )
    return fast, slow


def main():
    log = Log(__file__)
    log.machine()
    m = jc.materials()
    p = jc.particle_wall_parameters()["SS"]
    contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
    model = p.model()
    for n in (10**5, 10**6):
        log.say(f"{n} velocities over 0.05-3 m/s, float64, medians of 5 (ODE: of 3 calls on 10^5 of them):")
        floor = _floor(n)
        log.say(
            f"  bound: reading v0 and writing the ten fields of a Collision alone takes "
            f"{floor / n * 1e9:.1f} ns per collision on this machine"
        )
        _side_by_side(log, f"SS on SS, Table 3 (mu={p.mu:g}, n={p.n})", model, contact, n)
        _side_by_side(log, "Kuwabara-Kono (C = 2e3)", jc.KuwabaraKono(2e3), contact, n)
    sample = np.linspace(0.05, 3.0, 20)
    k_stiff = float(contact.hertz_stiffness)
    t = time.perf_counter()
    for v in sample:
        scipy_restitution(float(contact.mass), k_stiff, 4 * np.pi * p.mu, p.n, float(v))
    scipy_each = (time.perf_counter() - t) / sample.size
    log.say(f"  scipy DOP853 rtol 1e-10: {scipy_each * 1e6:.0f} µs per collision (20 collisions)")
    e = np.asarray(jc.collide(model, contact, jnp.array([0.8, 2.6]), method="master").restitution)
    inv = warm_median_time(lambda: jc.NonNewtonianDashpot.from_restitution(e[0], 0.8, p.n, contact).mu)
    fit = warm_median_time(lambda: jc.fit_master(np.array([0.8, 2.6]), e, contact).model.mu)
    log.say(
        f"  one-point inverse (mu given n): {inv * 1e3:.2f} ms; two-point (mu, n) fit: {fit * 1e3:.1f} ms"
    )
    log.append()


if __name__ == "__main__":
    main()
