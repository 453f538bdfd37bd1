"""How well restitution data pin down (μ, n): the Gauss-Newton information of a velocity range.

With restitution measured at velocities v_i with standard error σ, the least-squares estimate of
θ = (ln μ, n) has covariance (JᵀJ/σ²)⁻¹, J_ik = ∂e(v_i)/∂θ_k, to first order. J comes from the
master curve (`method="master"`), so a whole map of velocity ranges costs milliseconds.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float
import numpy as np

from .._collide import collide
from .._physics.contact import Contact
from .._physics.models import NonNewtonianDashpot


class Identifiability(eqx.Module):
    """What restitution data at given velocities determine about θ = (ln μ, n).

    **Fields:**

    - `information`: JᵀJ/σ², shape (..., 2, 2).
    - `covariance`: its inverse, the Gauss-Newton covariance of (ln μ, n).
    - `standard_errors`: √diag(covariance): of ln μ (so, relative, of μ) and of n.
    - `correlation`: the correlation of the ln μ and n estimates, in [-1, 1].
    - `condition_number`: of JᵀJ: large means a valley along which (μ, n) trade off.

    Where JᵀJ is singular (e.g. every measurement at one velocity: n is not identifiable), the
    covariance, the standard errors and the condition number are inf and the correlation NaN.
    """

    information: Float[Array, "*batch 2 2"]
    covariance: Float[Array, "*batch 2 2"]
    standard_errors: Float[Array, "*batch 2"]
    correlation: Float[Array, "*batch"]
    condition_number: Float[Array, "*batch"]


def identifiability(model: NonNewtonianDashpot, contact: Contact, v0, sigma=0.01) -> Identifiability:
    """The Gauss-Newton information about (ln μ, n) in restitution measured at `v0`.

    **Arguments:**

    - `model`: the [`NonNewtonianDashpot`][] at which to linearise (μ in N m^-1 (m/s)^-n).
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `v0`: the measurement velocities, m/s, shape (..., N): a batch of designs at once.
    - `sigma`: the standard error of each restitution measurement (dimensionless).

    **Returns:**

    An [`Identifiability`][] with a batch shape of `v0`'s leading axes.
    """
    if not isinstance(model, NonNewtonianDashpot):
        raise TypeError(f"`model` must be a NonNewtonianDashpot, got {type(model).__name__}")
    v0 = jnp.asarray(v0, float)
    theta = jnp.stack([jnp.log(model.mu), jnp.asarray(model.n, v0.dtype)])

    def restitution(theta, v):
        m = NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
        return collide(m, contact, v, method="master").restitution

    def one(v):
        j = jax.jacfwd(restitution)(theta, v)  # (N, 2)
        info = j.T @ j / sigma**2
        eig = jnp.linalg.eigvalsh(j.T @ j)
        # As in `calibrate`: JᵀJ is singular (not identifiable) below 1e3·eps of its largest
        # eigenvalue; then the condition number and the errors are infinite.
        singular = eig[0] <= 1e3 * jnp.finfo(eig.dtype).eps * eig[-1]
        cov = jnp.where(singular, jnp.inf, jnp.linalg.inv(jnp.where(singular, jnp.eye(2), info)))
        se = jnp.sqrt(jnp.diagonal(cov))
        corr = jnp.where(singular, jnp.nan, cov[0, 1] / (se[0] * se[1]))
        return info, cov, se, corr, jnp.where(singular, jnp.inf, eig[-1] / jnp.where(singular, 1.0, eig[0]))

    flat = v0.reshape(-1, v0.shape[-1])
    info, cov, se, corr, cond = jax.vmap(one)(flat)
    batch = v0.shape[:-1]
    return Identifiability(
        information=info.reshape(*batch, 2, 2),
        covariance=cov.reshape(*batch, 2, 2),
        standard_errors=se.reshape(*batch, 2),
        correlation=corr.reshape(batch),
        condition_number=cond.reshape(batch),
    )


class DesignGrid(eqx.Module):
    """A square grid of measurement designs over (lowest, highest) velocity, for mapping
    [`identifiability`][jaxcontact.identifiability] (numpy arrays, velocities in m/s).

    **Fields:**

    - `velocities`: the grid, `size` velocities log-spaced from `v_min` to `v_max`, shape `(size,)`;
        both the lowest (first axis) and the highest (second axis) velocity of a design run over it.
    - `designs`: shape `(size, size, points)`: `designs[i, j]` holds `points` velocities log-spaced
        from `velocities[i]` to `velocities[j]`, or, where that is not above `velocities[i]`, to
        1.0001·`velocities[i]`, so that every design is valid input.
    - `valid`: shape `(size, size)`: whether design `(i, j)` spans a range, `velocities[j]` >
        1.01·`velocities[i]`; mask the others (below the diagonal and on it) in a map.
    """

    velocities: Float[np.ndarray, " size"]
    designs: Float[np.ndarray, "size size points"]
    valid: Bool[np.ndarray, "size size"]


def design_grid(v_min: float, v_max: float, points: int, size: int = 25) -> DesignGrid:
    """Every design of `points` log-spaced measurement velocities whose lowest and highest
    velocity lie on a log-spaced grid from `v_min` to `v_max`: pass `designs` to
    [`identifiability`][jaxcontact.identifiability] to map its standard errors over both.

    **Arguments:**

    - `v_min`, `v_max`: the grid's lowest and highest velocity, m/s, 0 < `v_min` < `v_max`.
    - `points`: the measurements per design, ≥ 2.
    - `size`: the grid's velocities per axis, ≥ 2.

    **Returns:**

    A [`DesignGrid`][jaxcontact.DesignGrid].
    """
    if not (np.isfinite(v_min) and np.isfinite(v_max) and 0 < v_min < v_max):
        raise ValueError(f"need finite velocities 0 < v_min < v_max (m/s), got {v_min!r} and {v_max!r}")
    for name, value in (("points", points), ("size", size)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 2:
            raise ValueError(f"`{name}` must be an integer >= 2, got {value!r}")
    velocities = np.geomspace(v_min, v_max, size)
    low, high = np.meshgrid(velocities, velocities, indexing="ij")
    designs = np.geomspace(low, np.maximum(high, low * 1.0001), points, axis=-1)
    return DesignGrid(velocities=velocities, designs=designs, valid=high > low * 1.01)
