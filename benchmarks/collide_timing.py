"""Collide throughput, gradients and scale against the scipy route a user would write (issue 5,
items 1-4 and 6, and the 2-device split). NonNewtonianDashpot, SS sphere on the SS plate (Table 3),
velocities over 0.05-3 m/s.

1. `jc.collide` on 10^4 velocities at the default options: compile, steady-state median of 5, µs per
   collision, solver steps, vector-field evaluations (Dopri5: 6 per accepted step, FSAL), max
   restitution error against a tight solve (rtol 1e-12). Then the loosest rtol of a ladder whose max
   error is ≤ 1e-7 (the target's accuracy), the chunk-width ladder, and a floor: one event-terminated
   solve to separation with the same vector field (restitution only, no phases).
2. scipy `solve_ivp` with a terminal event in a Python loop over 300 of the same velocities, DOP853 and
   LSODA, at the loosest rtol of a ladder whose max error is no worse than (1)'s at ≤ 1e-7; with the
   right-hand-side evaluations per collision.
3. Gradients of the 10^4 restitutions with respect to (log μ, n): `jax.jacfwd` (ForwardMode) and
   `jax.grad` of their sum (RecursiveCheckpointAdjoint), compile and steady state, against (1).
4. Millions: 10^4, 10^5, 10^6 velocities and a 100 × 10^4 (μ, v0) grid, each in a fresh process: time
   and peak RSS.
6. float32 against float64: speed and restitution error (a process without x64).
7. The same 10^4 split over 2 forced CPU devices (`mesh=jc.batch_mesh()`), in a subprocess.

Prints its figures and appends them, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/collide_timing.py` (or `make bench`).
"""

import math
import statistics
import textwrap
import time

import jax

jax.config.update("jax_enable_x64", True)
from _common import Log, median_time, run_json, TWO_CPU_DEVICES  # noqa: E402
from _scipy_route import restitution as scipy_restitution  # noqa: E402
import diffrax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

N = 10_000
N_SCIPY = 300
REPEATS = 5
TARGET_ERROR = 1e-7
SETUP = """
import jax
jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp
import jaxcontact as jc
m = jc.materials()
contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
model = jc.particle_wall_parameters()["SS"].model()
"""


def _setup():
    m = jc.materials()
    contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
    model = jc.particle_wall_parameters()["SS"].model()
    return contact, model, np.linspace(0.05, 3.0, N)


def _time(fn, repeats=REPEATS):
    """The median wall time of `repeats` calls of `fn`, in s."""
    return median_time(fn, repeats)


def _first_and_steady(fn, *args):
    """(first call, median steady call) of `fn(*args)` and of `fn` at slightly moved arguments."""
    t = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    first = time.perf_counter() - t
    moved = [a * (1 + 1e-9) for a in args]
    return out, first, _time(lambda: fn(*moved))


def _floor(model, contact, rtol):
    """The cheapest event-terminated diffrax solve of the same problem: one solve to separation,
    restitution only (no phases, so no peak force, repulsive time or impulses)."""

    def one(v):
        s = jc.scale(model, contact, v)
        problem = jc.Scaled(s.alpha, s.beta, s.gamma, s.lam)

        def field(t, y, args):
            return jnp.stack([y[1], -problem.force_at_overlap(y[0], y[1])])

        def cond(t, y, args, **kwargs):
            return y[0]

        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(field),
            diffrax.Dopri5(),
            0.0,
            1e3,
            None,
            jnp.array([0.0, 1.0]),
            saveat=diffrax.SaveAt(t1=True),
            stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol * 1e-2),
            event=diffrax.Event(cond, jc.SafeNewton(rtol=1e-12, atol=1e-12), direction=False),
            max_steps=512,
            throw=False,
        )
        return -sol.ys[-1, 1], sol.stats["num_steps"]

    return jax.jit(lambda v: jax.lax.map(jax.vmap(one), v.reshape(-1, 100)))


def main():
    log = Log(__file__)
    say = log.say
    contact, model, v0 = _setup()
    log.machine()
    x = jnp.asarray(v0)
    tight = np.asarray(jc.collide(model, contact, x, rtol=1e-12, atol=1e-14, max_steps=4096).restitution)

    # 1. collide at the default options, then at the target accuracy
    collide = lambda v, **kw: jc.collide(model, contact, v, **kw)  # noqa: E731
    out, first, steady = _first_and_steady(collide, x)
    per = steady / N * 1e6
    err = float(np.max(np.abs(np.asarray(out.restitution) - tight)))
    steps = np.asarray(out.num_steps)
    say(f"1. collide, 10^4 velocities, defaults (rtol 1e-8, chunks of {128}):")
    say(f"   first call {first:.2f} s (compile ≈ {first - steady:.2f} s)")
    say(f"   steady state, median of {REPEATS}: {steady:.3f} s = {per:.1f} µs per collision")
    say(
        f"   solver steps per collision: mean {steps.mean():.1f}, max {steps.max()}; vector-field "
        f"evaluations ≈ {6 * steps.mean():.0f} per collision; {per / (6 * steps.mean()) * 1e3:.0f} ns each"
    )
    say(f"   max |e - e_tight| = {err:.1e}")
    matched = None
    for rtol in (1e-8, 5e-9, 2e-9, 1e-9, 5e-10, 2e-10):
        kw = dict(rtol=rtol, atol=rtol * 1e-2)
        o = jc.collide(model, contact, x, **kw)
        e = float(np.max(np.abs(np.asarray(o.restitution) - tight)))
        if e <= TARGET_ERROR:
            t = _time(lambda kw=kw: collide(x * (1 + 1e-9), **kw))
            matched = dict(rtol=rtol, err=e, per=t / N * 1e6, evals=6 * float(np.mean(o.num_steps)))
            break
    if matched is None:
        say(f"   no rtol down to 2e-10 reached max error {TARGET_ERROR:g}")
        matched = dict(rtol=1e-8, err=err, per=per, evals=6 * float(steps.mean()))
    else:
        say(
            f"   at max error ≤ {TARGET_ERROR:g}: rtol {matched['rtol']:g} (error {matched['err']:.1e}), "
            f"{matched['per']:.1f} µs per collision, {matched['evals']:.0f} evaluations per collision"
        )
    for chunk in (32, 128, 512, N):
        t = _time(lambda chunk=chunk: collide(x * (1 + 1e-9), chunk_size=chunk), repeats=3)
        say(f"   chunk_size {chunk:>5}: {t / N * 1e6:.1f} µs per collision (median of 3)")
    floor = _floor(model, contact, matched["rtol"])
    (e_floor, n_floor), first_floor, t_floor = _first_and_steady(floor, x)
    say(
        f"   floor, one solve to separation (restitution only) at rtol {matched['rtol']:g}: "
        f"{t_floor / N * 1e6:.1f} µs per collision, {6 * float(np.mean(n_floor)):.0f} evaluations, "
        f"error {float(np.max(np.abs(np.asarray(e_floor).reshape(-1) - tight))):.1e}, "
        f"compile ≈ {first_floor - t_floor:.2f} s"
    )

    # 2. scipy at the error of (1) at ≤ 1e-7
    sample = v0[:: N // N_SCIPY][:N_SCIPY]
    ref = tight[:: N // N_SCIPY][:N_SCIPY]
    mass, stiffness = float(contact.mass), float(contact.hertz_stiffness)
    damping = float(model.damping_coefficient(contact))
    for method in ("DOP853", "LSODA"):
        chosen = None
        for rtol in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
            res = [scipy_restitution(mass, stiffness, damping, model.n, v, method, rtol) for v in sample]
            error = float(np.max(np.abs(np.array([r[0] for r in res]) - ref)))
            if error <= matched["err"]:
                chosen = rtol
                break
        if chosen is None:
            say(f"2. scipy {method}: no rtol down to 1e-12 reached the error of (1)")
            continue
        nfev = np.mean([r[1] for r in res])
        subset = sample[::3]
        runs = []
        for _ in range(REPEATS):
            t = time.perf_counter()
            for v in subset:
                scipy_restitution(mass, stiffness, damping, model.n, v, method, chosen)
            runs.append((time.perf_counter() - t) / subset.size * 1e6)
        scipy_per = statistics.median(runs)
        say(
            f"2. scipy {method} at rtol {chosen:g} (max error {error:.1e} on {N_SCIPY}): {scipy_per:.0f} µs "
            f"per collision (median of {REPEATS} loops over {subset.size}), {nfev:.0f} evaluations; "
            f"jaxcontact at rtol {matched['rtol']:g} is {scipy_per / matched['per']:.0f}x faster"
        )

    # 3. gradients with respect to (log μ, n)
    def restitution(theta, v, adjoint):
        m = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return jc.collide(m, contact, v, adjoint=adjoint).restitution

    theta = jnp.array([math.log(model.mu), model.n])
    jacfwd = jax.jit(jax.jacfwd(lambda th, v: restitution(th, v, diffrax.ForwardMode())))
    grad = jax.jit(jax.grad(lambda th, v: jnp.sum(restitution(th, v, diffrax.RecursiveCheckpointAdjoint()))))
    fwd = jax.jit(lambda th, v: restitution(th, v, diffrax.RecursiveCheckpointAdjoint()))
    _, first_fwd, t_fwd = _first_and_steady(fwd, theta, x)
    jac, first_jac, t_jac = _first_and_steady(jacfwd, theta, x)
    g, first_grad, t_grad = _first_and_steady(grad, theta, x)
    say(f"3. forward solve under jit: compile ≈ {first_fwd - t_fwd:.2f} s, {t_fwd:.3f} s")
    say(
        f"   jax.jacfwd, (10^4, 2) Jacobian: compile ≈ {first_jac - t_jac:.2f} s, {t_jac:.3f} s "
        f"= {t_jac / t_fwd:.2f}x the forward solve"
    )
    mismatch = float(jnp.max(jnp.abs(g - jac.sum(0))) / jnp.max(jnp.abs(g)))
    say(
        f"   jax.grad of the sum: compile ≈ {first_grad - t_grad:.2f} s, {t_grad:.3f} s "
        f"= {t_grad / t_fwd:.2f}x the forward solve; |grad - sum of jacfwd rows| / |grad| = {mismatch:.1e}"
    )

    # 4. millions, each in a fresh process (peak RSS is per process)
    measure = SETUP + textwrap.dedent(
        """
        import json, statistics, sys, time

        def rss():
            # The peak resident set size so far, GiB. (VmHWM: getrusage's ru_maxrss would include
            # the parent's, inherited across fork and exec.)
            for line in open("/proc/self/status"):
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 2**20

        kind, n, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
        jax.block_until_ready(jnp.ones(3) + 1)
        start = rss()
        if kind == "velocities":
            run = lambda v: jc.collide(model, contact, v)
            x = jnp.linspace(0.05, 3.0, n)
        else:
            mus = jnp.geomspace(1e4, 1e6, 100)
            run = lambda v: jax.lax.map(
                lambda mu: jc.collide(jc.NonNewtonianDashpot(mu, model.n), contact, v), mus
            )
            x = jnp.linspace(0.05, 3.0, n // 100)
        t = time.perf_counter()
        compiled = jax.jit(run).lower(x).compile()
        compile_time, after_compile = time.perf_counter() - t, rss()
        out = jax.block_until_ready(compiled(x))
        runs = []
        for _ in range(repeats):
            t = time.perf_counter()
            jax.block_until_ready(compiled(x * (1 + 1e-9)))
            runs.append(time.perf_counter() - t)
        print(json.dumps(dict(compile=compile_time, steady=statistics.median(runs), start=start,
                              compiled=after_compile, rss=rss(), steps=float(out.num_steps.mean()))))
        """
    )
    growth = []
    for kind, n, repeats in (
        ("velocities", 10**4, 5),
        ("velocities", 10**5, 5),
        ("velocities", 10**6, 5),
        ("grid", 10**6, 5),
    ):
        result, error = run_json(measure, kind, n, repeats)
        label = f"{n:.0e} velocities" if kind == "velocities" else "100 μ × 10^4 v0 grid"
        if result is None:
            say(f"4. {label}: failed: {error}")
            continue
        if kind == "velocities":
            growth.append((n, result["steady"]))
        say(
            f"4. {label}: compile {result['compile']:.1f} s, then {result['steady']:.2f} s (median of "
            f"{repeats}) = {result['steady'] / n * 1e6:.1f} µs per collision, "
            f"{result['steps']:.0f} steps mean; "
            f"peak RSS {result['rss']:.2f} GiB (after import {result['start']:.2f}, after compiling "
            f"{result['compiled']:.2f})"
        )
    if len(growth) == 3:
        slope = np.polyfit(np.log([g[0] for g in growth]), np.log([g[1] for g in growth]), 1)[0]
        say(f"   time ∝ N^{slope:.3f} over 10^4-10^6 (1 is linear)")

    # 6. float32, in a process without x64 (diffrax's events mix dtypes otherwise)
    code32 = """
        import json, statistics, time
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
        e = np.asarray(out.restitution, float).tolist()
        print(json.dumps(dict(steady=statistics.median(runs), e=e, steps=float(out.num_steps.mean()))))
        """
    result, error = run_json(code32)
    if result is not None:
        err32 = float(np.max(np.abs(np.array(result["e"]) - tight)))
        say(
            f"6. float32: {result['steady'] / N * 1e6:.1f} µs per collision "
            f"({steady / result['steady']:.2f}x float64's speed at the defaults); "
            f"max |e32 - e_tight| = {err32:.1e}; {result['steps']:.0f} steps mean (rtol 1e-5)"
        )
    else:
        say(f"6. float32: failed: {error}")

    # 7. two forced CPU devices
    code = SETUP + textwrap.dedent(
        """
        import json, statistics, time
        x, mesh = jnp.linspace(0.05, 3.0, 10_000), jc.batch_mesh()
        runs = {}
        for name, kw in (("one", {}), ("mesh", dict(mesh=mesh))):
            jax.block_until_ready(jc.collide(model, contact, x, **kw))
            times = []
            for _ in range(5):
                t = time.perf_counter()
                jax.block_until_ready(jc.collide(model, contact, x * (1 + 1e-9), **kw))
                times.append(time.perf_counter() - t)
            runs[name] = statistics.median(times)
        print(json.dumps(runs))
        """
    )
    result, error = run_json(code, env=TWO_CPU_DEVICES)
    if result is not None:
        say(
            f"7. mesh of 2 forced CPU devices: {result['mesh']:.3f} s for 10^4 against {result['one']:.3f} s "
            f"without the mesh in the same process (median of 5) = {result['one'] / result['mesh']:.2f}x"
        )
    else:
        say(f"7. mesh of 2 CPU devices: failed: {error}")

    log.append()


if __name__ == "__main__":
    main()
