"""The cost of friction (issue 34, item 5): `collide_oblique` against `collide` on the same normal
impacts, batched, in one run: compile seconds and the steady median µs per collision, forward
and `jax.jacfwd` in (μ, the incidence angle), and the ratio (target ≤ 2×); and the forward
solve with SDS rolling resistance.

Kuwabara-Kono on Chung & Ooi's alumina (E = 380 GPa, ν = 0.23, ρ = 4000 kg/m³, R = 2.5 mm),
3.9 m/s, 1024 incidence angles from 2° to 89°, μ = 0.092, Mindlin's spring.

Prints its figures and appends them, with the machine, to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/oblique_timing.py` (or `make bench`).
"""

import os
import time

os.environ.setdefault("JAXCONTACT_CACHE_DIR", "")  # compile here, not from jaxcontact's cache
import jax

jax.config.update("jax_enable_x64", True)
from _common import Log, median_time  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

N = 1024
V = 3.9


def main() -> None:
    log = Log(__file__)
    log.machine()
    alumina = jc.Material(
        name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0, radius=2.5e-3
    )
    contact = jc.Contact.sphere_wall(alumina, alumina)
    model = jc.KuwabaraKono(1e4)
    stiffness = jc.mindlin_stiffness(alumina, alumina)
    theta = jnp.asarray(np.radians(np.linspace(2.0, 89.0, N)))

    normal = jax.jit(lambda th: jc.collide(model, contact, V * jnp.cos(th)).restitution)

    def oblique_of(th, mu):
        friction = jc.Friction(mu=mu, stiffness=stiffness)
        return jc.collide_oblique(model, friction, contact, V * jnp.cos(th), V * jnp.sin(th)).rebound_angle

    oblique = jax.jit(lambda th: oblique_of(th, jnp.asarray(0.092)))
    # The same with SDS rolling resistance (μr = 0.05, kr = 1e4 N/m, no rolling dashpot).
    rolling_friction = jc.Friction(mu=0.092, stiffness=stiffness, rolling_mu=0.05, rolling_stiffness=1e4)
    rolling = jax.jit(
        lambda th: (
            jc.collide_oblique(
                model, rolling_friction, contact, V * jnp.cos(th), V * jnp.sin(th)
            ).rebound_angle
        )
    )
    normal_jac = jax.jit(
        jax.vmap(
            jax.jacfwd(
                lambda th, c: jc.collide(model, contact, V * jnp.cos(th) * c).restitution, argnums=(0, 1)
            ),
            in_axes=(0, None),
        )
    )
    oblique_jac = jax.jit(
        jax.vmap(jax.jacfwd(lambda th, mu: oblique_of(th, mu), argnums=(0, 1)), in_axes=(0, None))
    )
    rows = []
    for name, fn, args in (
        ("collide, forward", normal, (theta,)),
        ("collide_oblique, forward", oblique, (theta,)),
        ("collide, jacfwd (angle, speed)", normal_jac, (theta, jnp.asarray(1.0))),
        ("collide_oblique, jacfwd (angle, mu)", oblique_jac, (theta, jnp.asarray(0.092))),
        ("collide_oblique with rolling resistance, forward", rolling, (theta,)),
    ):
        start = time.perf_counter()
        jax.block_until_ready(fn(*args))
        compile_s = time.perf_counter() - start
        steady = median_time(lambda fn=fn, args=args: fn(*args), repeats=5)
        rows.append((name, compile_s, 1e6 * steady / N))
        per = 1e6 * steady / N
        log.say(f"{name}: first call (compile) {compile_s:.1f} s, steady median {per:.1f} µs per collision")
    log.say(
        f"ratio oblique/normal, forward: {rows[1][2] / rows[0][2]:.2f}x steady, "
        f"{rows[1][1] / rows[0][1]:.2f}x compile; jacfwd: {rows[3][2] / rows[2][2]:.2f}x steady, "
        f"{rows[3][1] / rows[2][1]:.2f}x compile"
    )
    log.say(
        f"rolling resistance: {rows[4][2] / rows[1][2]:.2f}x the oblique forward steady, "
        f"{rows[4][2] / rows[0][2]:.2f}x the normal; {rows[4][1] / rows[1][1]:.2f}x the oblique compile"
    )
    log.append()


if __name__ == "__main__":
    main()
