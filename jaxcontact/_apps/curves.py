"""The restitution curves of every Table 1 sphere on the stainless steel plate, from the paper's
Table 3 parameters (what `jaxcontact demo` writes and plots)."""

from collections.abc import Callable, Sequence
import time

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float
import numpy as np

from .._collide import collide
from .._physics.contact import Contact
from .._physics.materials import materials
from .._physics.paper import particle_wall_parameters


class Table3Curves(eqx.Module):
    """Restitution against impact velocity of each Table 1 sphere on the SS 304 plate, computed
    with [`NonNewtonianDashpot`][jaxcontact.NonNewtonianDashpot] and the sphere's Table 3 (μ, n).
    Generated from the paper's fitted parameters, not measured.

    **Fields:**

    - `names`: the spheres' Table 1 abbreviations, in the table's order.
    - `mu`, `n`: their Table 3 parameters (μ in N m⁻¹ (m/s)^-n; n dimensionless), shape `(spheres,)`.
    - `v0`: the impact velocities of the curves, m/s, shape `(points,)`.
    - `restitution`, `contact_time`, `repulsive_time`, `separated`: at each sphere and velocity,
        shape `(spheres, points)`: restitution (dimensionless), the time until the overlap is back
        at 0 and until the force first turns attractive (s), and whether the collision separated.
    - `report_at`: a few further velocities, m/s, shape `(k,)`; `reported`: the restitution there,
        shape `(spheres, k)`.
    """

    names: tuple[str, ...] = eqx.field(static=True)
    mu: Float[np.ndarray, " spheres"]
    n: Float[np.ndarray, " spheres"]
    v0: Float[Array, " points"]
    restitution: Float[Array, "spheres points"]
    contact_time: Float[Array, "spheres points"]
    repulsive_time: Float[Array, "spheres points"]
    separated: Bool[Array, "spheres points"]
    report_at: Float[Array, " k"]
    reported: Float[Array, "spheres k"]


def table3_curves(
    points: int = 200,
    *,
    v_min: float = 0.05,
    v_max: float = 3.0,
    report_at: Sequence[float] = (0.8, 1.6, 2.6),
    log: Callable[[str], None] | None = None,
) -> Table3Curves:
    """The Table 3 restitution curves of every Table 1 sphere on the SS 304 plate.

    One [`collide`][jaxcontact.collide] per sphere, each at the same velocities, so that all
    share one compilation; they run in JAX's default float dtype (enable float64 for the paper's
    precision).

    **Arguments:**

    - `points`: the velocities per curve, evenly spaced from `v_min` to `v_max` (m/s).
    - `report_at`: further velocities (m/s) at which to report the restitution.
    - `log`: called with one line per sphere (its parameters and the seconds it took), or `None`.

    **Returns:**

    A `Table3Curves`.
    """
    if isinstance(points, bool) or not isinstance(points, int) or points < 2:
        raise ValueError(f"`points` must be an integer >= 2, got {points!r}")
    spheres, params = materials(), particle_wall_parameters()
    wall = spheres["SS"]
    v0 = jnp.concatenate([jnp.linspace(v_min, v_max, points), jnp.asarray(report_at, float)])
    results = []
    for i, (abbr, sphere) in enumerate(spheres.items(), 1):
        p = params[abbr]
        start = time.perf_counter()
        results.append(jax.block_until_ready(collide(p.model(), Contact.sphere_wall(sphere, wall), v0)))
        if log is not None:
            log(
                f"  [{i:2d}/{len(spheres)}] {abbr:4s} mu={p.mu:.3g} n={p.n:.2f}  "
                f"({time.perf_counter() - start:.1f} s)"
            )
    stack = lambda field: jnp.stack([getattr(r, field)[:points] for r in results])  # noqa: E731
    return Table3Curves(
        names=tuple(spheres),
        mu=np.array([params[k].mu for k in spheres]),
        n=np.array([params[k].n for k in spheres]),
        v0=v0[:points],
        restitution=stack("restitution"),
        contact_time=stack("contact_time"),
        repulsive_time=stack("repulsive_time"),
        separated=stack("separated"),
        report_at=v0[points:],
        reported=jnp.stack([r.restitution[points:] for r in results]),
    )
