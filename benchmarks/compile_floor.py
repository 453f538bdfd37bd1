"""Compile time against diffrax's floor (issue 33, item 1): for each row, the seconds spent
tracing, lowering (to StableHLO) and compiling (XLA), the recursive jaxpr equation count and the
StableHLO size, each row in a fresh Python process with jaxcontact's executable cache turned off
(`JAXCONTACT_CACHE_DIR=""`), so that every row compiles from nothing.

Rows:

- the floor: the dimensionless ODE of the non-Newtonian dashpot, ξ'' = -(ξ^1.5 + Λ·ξ·sign(u)|u|^n),
  written naively as one diffrax solve (Tsit5, a `PIDController` at rtol 1e-8, one `Event` at
  ξ = 0 found by `optimistix.Newton`, `adjoint=ForwardMode()`), `vmap`ped over 128 values of Λ,
  forward and `jax.jacfwd` in (Λ, n) (the same as `../shared/tools/compile_floor_naive.py`; it is
  not accurate at the ends or the turn, it is the cost of "a diffrax vector field with an event");
- `jc.collide` under `jax.jit`, 128 velocities (LCS on SS, Table 3's sphere and plate), forward and
  `jax.jacfwd` in the traced parameters: the non-Newtonian dashpot in (ln μ, n), Kuwabara-Kono in
  ln C;
- each fit's executable, as `jc.calibrate` compiles it on the bundled example (12 points
  generated from Table 3): `method="lm"`, `"optax"`, `"master"`;
- the posterior's (`jc.posterior`, the master path, 4 chains × 100 draws after 100 warm-up steps:
  the sizes do not change the graph): its warm-up and draws executables.

The fits' and the posterior's stages are timed where jaxcontact compiles them (its executable
cache's `_compile`, wrapped here, in this script only). Prints the table and the ratios of each
row to the floor's (forward rows to the forward floor, derivative rows and fits to the `jacfwd`
floor), and appends them, with the machine, to `benchmarks/RESULTS.md`.

Run: `.venv/bin/python benchmarks/compile_floor.py` (or `make bench`). Each row's totals vary by
about 20 % from run to run on a 2-core machine: compare rows of one run.
"""

import json
import os
import re
import subprocess
import sys
import time

EXAMPLE = "data/example_LCS_on_SS_generated_from_table3.csv"
ROWS = (
    "naive forward",
    "naive jacfwd",
    "collide NN forward",
    "collide NN jacfwd",
    "collide KK forward",
    "collide KK jacfwd",
    "calibrate lm",
    "calibrate optax",
    "calibrate master",
    "posterior",
)


def count(jaxpr):
    """Equations of a jaxpr, counting those of every sub-jaxpr (loops, conds, custom rules)."""
    total = 0
    for eqn in jaxpr.eqns:
        total += 1
        for param in eqn.params.values():
            for sub in param if isinstance(param, (tuple, list)) else (param,):
                inner = getattr(sub, "jaxpr", None)
                if inner is not None:
                    total += count(inner if hasattr(inner, "eqns") else inner.jaxpr)
    return total


def stages(fn, *args):
    """([trace, lower, compile seconds, equations, StableHLO MB], the compiled function, the
    StableHLO text)."""
    import jax

    t0 = time.perf_counter()
    traced = jax.jit(fn).trace(*args)
    t1 = time.perf_counter()
    lowered = traced.lower()
    t2 = time.perf_counter()
    executable = lowered.compile()
    t3 = time.perf_counter()
    text = lowered.as_text()
    return [t1 - t0, t2 - t1, t3 - t2, count(traced.jaxpr.jaxpr), len(text) / 1e6], executable, text


def _naive(jacobian):
    import diffrax
    import jax
    import jax.numpy as jnp
    import optimistix as optx

    def field(t, y, args):
        xi, u = y
        lam, n = args
        x = jnp.maximum(xi, 0.0)
        return jnp.stack([u, -(x**1.5 + lam * x * jnp.sign(u) * jnp.abs(u) ** n)])

    def touch(t, y, args, **kwargs):
        return jnp.where(t > 1e-3, y[0], 1.0)

    def one(lam, n):
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(field),
            diffrax.Tsit5(),
            0.0,
            50.0,
            1e-2,
            jnp.array([0.0, 1.0]),
            args=(lam, n),
            stepsize_controller=diffrax.PIDController(rtol=1e-8, atol=1e-10),
            event=diffrax.Event(touch, root_finder=optx.Newton(1e-10, 1e-10)),
            max_steps=4096,
            adjoint=diffrax.ForwardMode(),
        )
        return -sol.ys[-1, 1]

    lams = jnp.linspace(0.01, 0.3, 128)
    naive = lambda lam, n: jax.vmap(one, (0, None))(lams * lam, n)  # noqa: E731
    fn = jax.jacfwd(naive, argnums=(0, 1)) if jacobian else naive
    return stages(fn, jnp.asarray(1.0), jnp.asarray(1.48))[0]


def _collide(model, jacobian):
    import jax
    import jax.numpy as jnp

    import jaxcontact as jc

    m = jc.materials()
    contact = jc.Contact.sphere_wall(m["LCS"], m["SS"])
    v0 = jnp.linspace(0.8, 2.6, 128)
    if model == "NN":
        build, theta = lambda th: jc.NonNewtonianDashpot(jnp.exp(th[0]), th[1]), [jnp.log(1.35e5), 1.72]
    else:
        build, theta = lambda th: jc.KuwabaraKono(jnp.exp(th[0])), [jnp.log(2.0e3)]

    def forward(theta):
        return jc.collide(build(theta), contact, v0).restitution

    fn = jax.jacfwd(forward) if jacobian else forward
    return stages(fn, jnp.asarray(theta))[0]


def _through_the_cache(run):
    """The stages of every executable jaxcontact compiles while `run()` runs: {name: row}."""
    from jaxcontact._util import compiled as cache

    rows, names = {}, []
    original = cache._compile
    original_compiled = cache.compiled

    def named(name, fn, args):
        names.append(name)
        return original_compiled(name, fn, args)

    def timed(fn, leaves, structure, static):
        flat, out_structure = cache.flat_function(fn, structure, static)
        row, executable, text = stages(flat, *leaves)
        rows[names[-1]] = row
        targets = tuple(sorted(set(re.findall(r"custom_call @(\w+)", text))))
        return executable, out_structure[0], targets

    cache._compile = timed
    for module in list(sys.modules.values()):
        if getattr(module, "compiled", None) is original_compiled and module is not cache:
            module.compiled = named
    try:
        run()
    finally:
        cache._compile = original
    return rows


def _example():
    """The bundled example (12 points generated from Table 3) and its contact, LCS on SS."""
    import jaxcontact as jc

    m = jc.materials()
    return jc.load_restitution(EXAMPLE), jc.Contact.sphere_wall(m["LCS"], m["SS"])


def _fit(method):
    import jaxcontact as jc

    data, contact = _example()
    start = jc.NonNewtonianDashpot(1.0e5, 1.5)
    rows = _through_the_cache(lambda: jc.calibrate(start, contact, data.v0, data.restitution, method=method))
    return rows["calibrate"]


def _posterior():
    import jaxcontact as jc

    data, contact = _example()
    start = jc.NonNewtonianDashpot(1.35e5, 1.72)
    rows = _through_the_cache(
        lambda: jc.posterior(
            start,
            contact,
            data.v0,
            data.restitution,
            sigma=data.sigma,
            method="master",
            num_samples=100,
            num_warmup=100,
            progress=False,
        )
    )
    picked = [v for k, v in rows.items() if k in ("posterior_warmup", "posterior_draws")]
    return [sum(r[i] for r in picked) for i in range(5)]


def one_row(name):
    import jax

    jax.config.update("jax_enable_x64", True)
    if name.startswith("naive"):
        return _naive(name.endswith("jacfwd"))
    if name.startswith("collide"):
        return _collide(name.split()[1], name.endswith("jacfwd"))
    if name.startswith("calibrate"):
        return _fit(name.split()[1])
    return _posterior()


def main():
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from _common import Log

    env = {**os.environ, "JAXCONTACT_CACHE_DIR": ""}
    results = {}
    for name in ROWS:
        proc = subprocess.run(
            [sys.executable, __file__, name], env=env, capture_output=True, text=True, check=False
        )
        if proc.returncode:
            print(proc.stderr[-3000:], file=sys.stderr)
            results[name] = None
            continue
        results[name] = json.loads(proc.stdout.strip().splitlines()[-1])
    log = Log(__file__)
    log.machine()
    log.say("Compile stages, each row a fresh process, jaxcontact's executable cache off (seconds):")
    head = ("trace", "lower", "XLA", "total", "eqns")
    log.say(f"  {'row':22s} " + " ".join(f"{h:>6s}" for h in head) + f" {'MB':>5s}  ratio")
    floor = {False: results.get("naive forward"), True: results.get("naive jacfwd")}
    for name, row in results.items():
        if row is None:
            log.say(f"  {name:22s} failed")
            continue
        total = sum(row[:3])
        base = floor[not name.endswith("forward")]
        ratio = f"{total / sum(base[:3]):.2f}× floor" if base else ""
        seconds = " ".join(f"{x:6.2f}" for x in (*row[:3], total))
        log.say(f"  {name:22s} {seconds} {row[3]:6d} {row[4]:5.2f}  {ratio}")
    log.say(json.dumps({k: None if v is None else round(sum(v[:3]), 2) for k, v in results.items()}))
    log.append()


if __name__ == "__main__":
    if len(sys.argv) > 1:
        os.chdir(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        print(json.dumps(one_row(" ".join(sys.argv[1:]))))
    else:
        main()
