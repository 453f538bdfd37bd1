"""Time `jc.calibrate` on a 12-point fit (SS on the SS plate, restitution generated from Table 3 with
noise σ = 0.005: not measurements), per method: the first call (compile + fit), then the median of 5
fits of fresh noise draws, from `jc.starting_model`. Then all eleven Table 3 materials in one
`jc.calibrate_batch` call, and last single fits from the far start mu = 1e4, n = 1. Prints its figures.

Run: `.venv/bin/python benchmarks/calibration_timing.py`.
"""

import platform
import statistics
import time

import jax

jax.config.update("jax_enable_x64", True)
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402


def _report_failure(what, exc):
    # Known bug (issue 6): a trial point can make the event-time JVP non-finite, and lineax then
    # raises from inside jit. Print it rather than hide it.
    print(f"{what}: FAILED with {type(exc).__name__}: {str(exc).splitlines()[0]}")


def main():
    mats = jc.materials()
    params = jc.particle_wall_parameters()
    v0 = np.linspace(0.8, 2.6, 12)
    contacts = {a: jc.Contact.sphere_wall(s, mats["SS"]) for a, s in mats.items()}
    clean = {a: np.asarray(jc.collide(params[a].model(), contacts[a], v0).restitution) for a in mats}
    rng = np.random.default_rng(0)
    noisy = lambda a: np.clip(clean[a] + 0.005 * rng.standard_normal(12), 0, 1)  # noqa: E731
    sigma = np.full(12, 0.005)
    # The data-driven start that `jaxcontact fit` uses; the far start (1e4, 1) is tried at the end.
    start = jc.starting_model(jc.NonNewtonianDashpot, contacts["SS"], v0, clean["SS"])
    print(f"machine: {platform.processor() or platform.machine()}, {jax.devices()[0].platform}, float64")
    for method in ("lm", "optax"):
        try:
            _single(method, start, contacts, v0, noisy, sigma)
        except Exception as exc:  # noqa: BLE001
            _report_failure(f"{method} one 12-point fit", exc)
    abbrs = list(mats)
    for method in ("lm", "optax"):
        try:
            _batch(method, start, contacts, abbrs, v0, noisy, sigma)
        except Exception as exc:  # noqa: BLE001
            _report_failure(f"{method} 11-material batch", exc)
    far = jc.NonNewtonianDashpot(1e4, 1.0)
    for method in ("lm", "optax"):
        try:
            cal = jc.calibrate(far, contacts["SS"], v0, noisy("SS"), sigma=sigma, method=method)
            print(f"{method:5s} from mu = 1e4, n = 1: converged {bool(cal.converged)}")
        except Exception as exc:  # noqa: BLE001
            _report_failure(f"{method} from mu = 1e4, n = 1", exc)


def _single(method, start, contacts, v0, noisy, sigma):
    if True:
        t = time.perf_counter()
        cal = jc.calibrate(start, contacts["SS"], v0, noisy("SS"), sigma=sigma, method=method)
        jax.block_until_ready(cal.params)
        first = time.perf_counter() - t
        runs, iters = [], []
        for _ in range(5):
            t = time.perf_counter()
            cal = jc.calibrate(start, contacts["SS"], v0, noisy("SS"), sigma=sigma, method=method)
            jax.block_until_ready(cal.params)
            runs.append(time.perf_counter() - t)
            iters.append(int(cal.num_steps))
        fit = statistics.median(runs)
        print(
            f"{method:5s} one 12-point fit: first call {first:.1f} s (compile ~ {first - fit:.1f} s), "
            f"then median {fit * 1e3:.0f} ms over 5 fits ({statistics.median(iters)} iterations), "
            f"converged {bool(cal.converged)}"
        )


def _batch(method, start, contacts, abbrs, v0, noisy, sigma):
    if True:
        args = ([contacts[a] for a in abbrs], [v0] * len(abbrs))
        t = time.perf_counter()
        cal = jc.calibrate_batch(start, *args, [noisy(a) for a in abbrs], sigma=[sigma] * 11, method=method)
        jax.block_until_ready(cal.params)
        first = time.perf_counter() - t
        runs = []
        for _ in range(5):
            t = time.perf_counter()
            cal = jc.calibrate_batch(
                start, *args, [noisy(a) for a in abbrs], sigma=[sigma] * 11, method=method
            )
            jax.block_until_ready(cal.params)
            runs.append(time.perf_counter() - t)
        print(
            f"{method:5s} all 11 materials in one batched call: first {first:.1f} s, then median "
            f"{statistics.median(runs):.2f} s; converged {int(np.sum(cal.converged))}/11"
        )


if __name__ == "__main__":
    main()
