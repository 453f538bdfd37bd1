"""The accuracy of `collide`'s derivatives at the default options, against n (issue 22): for the
non-Newtonian dashpot on a 4 mm steel bead (m* = 1.31 g, R* = 3.1 mm, E* = 44 GPa), n from 0.05 to
3 and four dampings each (Λ = 0.02, 0.2, 0.5 and 1.5 at each velocity: e from about 0.99 to 0.2;
Λ = 1.5 captures at n ≤ 0.3, and those rows are counted and left out), at 0.3, 1.7 and 4.6 m/s.
Every output field (restitution, both contact times, δ_max, both impulses, the peak force and the
no-attraction restitution; the last two since issue 32) is differentiated
with respect to (ln μ, n, ln v0) in forward mode (`jax.jacfwd`) and reverse mode (`jax.jacrev`),
and compared with fourth-order central differences of tight solves (Tsit5, rtol
1e-12, step 5e-4). The error is |J - J_ref| over each field's scale (the largest of |f| and
|J_ref|; the attractive impulse on the repulsive one's), the largest over fields, inputs, dampings
and velocities. The reference's own floor, the same measure between the central differences at
steps 5e-4 and 1e-3, is printed beside it.

Prints one line per n and appends them to `benchmarks/RESULTS.md`.
Run: `.venv/bin/python benchmarks/derivative_accuracy.py`.
"""

import time

import jax

jax.config.update("jax_enable_x64", True)
from _common import Log  # noqa: E402
import diffrax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

CONTACT = jc.Contact(1.31e-3, 3.1e-3, 44e9)
FIELDS = (
    "restitution",
    "contact_time",
    "repulsive_time",
    "max_overlap",
    "impulse_repulsive",
    "impulse_attractive",
    "max_force",
    "restitution_no_attraction",
)
NS = (0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0)
LAMBDAS = (0.02, 0.2, 0.5, 1.5)  # at each velocity
V = (0.3, 1.7, 4.6)  # m/s
TIGHT = dict(rtol=1e-12, atol=1e-14, solver=diffrax.Tsit5())
H = 5e-4


def fields(x, **options):
    """x = (ln μ, n, ln v0) ↦ the output fields of one collision."""
    out = jc.collide(jc.NonNewtonianDashpot(jnp.exp(x[0]), x[1]), CONTACT, jnp.exp(x[2]), **options)
    return jnp.stack([getattr(out, f) for f in FIELDS])


@jax.jit
def derivatives(xs):
    return jax.vmap(fields)(xs), jax.vmap(jax.jacfwd(fields))(xs), jax.vmap(jax.jacrev(fields))(xs)


@jax.jit
def central(xs):
    """Fourth-order central differences of tight solves at steps H and 2H."""
    f = jax.vmap(lambda x: fields(x, **TIGHT))

    def column(j, h):
        d = h * jnp.eye(3)[j]
        g = lambda a: f(xs + a * d)  # noqa: E731
        return (8 * (g(1.0) - g(-1.0)) - (g(2.0) - g(-2.0))) / (12 * h)

    return tuple(jnp.stack([column(j, h) for j in range(3)], axis=-1) for h in (H, 2 * H))


def points():
    """(ln μ, n, ln v0) for every n, damping and velocity: μ from Λ at each velocity (`jc.scale`)."""
    xs = []
    for n in NS:
        for lam in LAMBDAS:
            for v in V:
                unit = jc.scale(jc.NonNewtonianDashpot(1.0, n), CONTACT, v).lam
                xs.append((np.log(lam / float(unit)), n, np.log(v)))
    return jnp.array(xs)


def main():
    log = Log(__file__)
    log.machine()
    xs = points()
    t = time.perf_counter()
    values, forward, reverse = (np.asarray(a) for a in derivatives(xs))
    reference, coarse = (np.asarray(a) for a in central(xs))
    scale = np.maximum(np.abs(values), np.abs(reference).max(axis=2))
    scale[:, FIELDS.index("impulse_attractive")] = scale[:, FIELDS.index("impulse_repulsive")]
    log.say(f"{len(xs)} collisions, their derivatives and the references: {time.perf_counter() - t:.0f} s")
    log.say("Largest error of the derivatives of every field in (ln μ, n, ln v0), relative to its scale:")
    log.say("   n    | e range     | captured | forward | reverse | forward vs reverse | reference floor")
    per = len(LAMBDAS) * len(V)
    for i, n in enumerate(NS):
        rows = np.arange(i * per, (i + 1) * per)
        captured = values[rows, 0] == 0.0
        rows = rows[~captured]

        def worst(a, rows=rows):
            return np.max(np.abs(a[rows] - reference[rows]) / scale[rows][:, :, None])

        errors = [worst(j) for j in (forward, reverse)]
        agree = np.max(np.abs(forward[rows] - reverse[rows]) / scale[rows][:, :, None])
        e = values[rows, 0]
        log.say(
            f"  {n:5.2f} | {e.min():.3f}-{e.max():.3f} | {int(captured.sum()):8d} | {errors[0]:.1e} | "
            f"{errors[1]:.1e} | {agree:.0e}              | {worst(coarse):.0e}"
        )
    log.append()


if __name__ == "__main__":
    main()
