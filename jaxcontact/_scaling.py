"""The scaling group: one collision in SI units as its dimensionless problem (docs/equations.md,
"Scaling").

With K the stiffness, C the damping coefficient and α, β, γ the exponents of a model
F = -K δ^α - C δ^β sign(v)|v|^γ, the length, time and force scales

    D = (m*·v0²/K)^(1/(1+α)),   T = D/v0,   F₀ = m*·v0²/D

turn m*·δ'' = F into ξ'' = -(ξ^α + Λ·ξ^β·sign(u)|u|^γ) with ξ = δ/D, u = ξ' = v/v0 and the one
group Λ = C·D^(1+β)·v0^(γ-2)/m*. Every collision of a batch then takes about the same number of
steps, and absolute tolerances mean the same thing for a steel bead and a nylon one. This module
is the one place these are computed: by the ODE path, the master curves, their inverse and the
calibration's starting point.
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float

from ._physics.contact import Contact
from ._physics.models import AbstractForceModel


class Scale(eqx.Module):
    """One collision's dimensionless group and scales (see the module docstring).

    **Fields:**

    - `alpha`, `beta`, `gamma`: the exponents, dimensionless (Python floats where the model fixes them).
    - `lam`: Λ, dimensionless.
    - `length`: D, in m; `time`: T = D/v0, in s; `force`: F₀ = m*·v0²/D, in N;
        `momentum`: m*·v0, in N s.
    - `valid`: False where a (traced, so unchecked) input is out of its domain: v0, m*, K or an
        exponent not finite and positive, or the damping negative. The group is then that of a
        harmless elastic problem, so that the element costs no more than any other and its
        derivatives stay finite; the results are reported as NaN.
    """

    alpha: ArrayLike
    beta: ArrayLike
    gamma: ArrayLike
    lam: Float[Array, ""]
    length: Float[Array, ""]
    time: Float[Array, ""]
    force: Float[Array, ""]
    momentum: Float[Array, ""]
    valid: Bool[Array, ""]


def scale(model: AbstractForceModel, contact: Contact, v0) -> Scale:
    """The [`Scale`][jaxcontact.Scale] of one collision.

    **Arguments:**

    - `model`: the force model (SI units).
    - `contact`: the [`Contact`][jaxcontact.Contact] (m* in kg, R* in m, E* in Pa).
    - `v0`: the impact velocity, in m/s (a scalar; `jax.vmap` for many).

    **Returns:**

    The `Scale`: Λ, D in m, T in s, F₀ in N, m*·v0 in N s, and whether the inputs were valid.
    """
    alpha, beta, gamma = model.exponents()
    stiffness = model.stiffness(contact)
    damping = model.damping_coefficient(contact)
    mass = contact.mass
    positive = lambda x: jnp.isfinite(x) & (x > 0)  # noqa: E731
    valid = positive(v0) & positive(mass) & positive(stiffness) & positive(alpha) & positive(gamma)
    valid = valid & jnp.isfinite(beta) & (beta >= 0) & jnp.isfinite(damping) & (damping >= 0)
    # Out-of-domain values are swapped out before use (not after), so that no NaN reaches a
    # derivative of the valid elements. Python-number exponents stay static (`power`'s fast paths).

    def safe(x, fill):
        return x if isinstance(x, (int, float)) else jnp.where(valid, x, fill)

    alpha, beta, gamma = safe(alpha, 1.5), safe(beta, 1.0), safe(gamma, 1.0)
    v0, mass, stiffness, damping = safe(v0, 1.0), safe(mass, 1.0), safe(stiffness, 1.0), safe(damping, 0.0)
    length = (mass * v0**2 / stiffness) ** (1.0 / (1.0 + alpha))
    lam = damping * length ** (1.0 + beta) * v0 ** (gamma - 2.0) / mass
    return Scale(alpha, beta, gamma, lam, length, length / v0, mass * v0**2 / length, mass * v0, valid)


def elastic_max_overlap(contact: Contact, v0, stiffness=None):
    """Hertz's maximum overlap (5·m*·v0²/(4K))^(2/5), in m, for v0 in m/s (K in N m^-3/2; default
    Hertz's 4/3·E*·√R*). An upper bound on the maximum overlap of every dissipative Hertz-based model."""
    stiffness = contact.hertz_stiffness if stiffness is None else stiffness
    return (5.0 * contact.mass * jnp.asarray(v0) ** 2 / (4.0 * stiffness)) ** 0.4


def scale_batch(model: AbstractForceModel, contact: Contact, v0) -> tuple[Scale, Float[Array, " n"]]:
    """The [`Scale`][jaxcontact.Scale] of one model's collisions at every impact velocity of the
    1-D `v0` (m/s), and log10 Λ of each: [`scale`][jaxcontact.scale] at v0 = 1 m/s once, carried to
    each v0 by its exact power laws, D ∝ v0^(2/(1+α)), T = D/v0, F₀ = m*·v0²/D and
    Λ ∝ v0^(γ - 2 + 2(1+β)/(1+α)). The same as `jax.vmap` of `scale` to rounding, for one
    logarithm and three exponentials per collision (the master path's cost is mostly this).
    """
    one = scale(model, contact, jnp.ones((), jnp.result_type(float)))
    v0 = jnp.asarray(v0)
    ok = jnp.isfinite(v0) & (v0 > 0)
    log_v = jnp.log(jnp.where(ok, v0, 1.0))
    p = 2.0 / (1.0 + one.alpha)
    q = one.gamma - 2.0 + (1.0 + one.beta) * p
    length = one.length * jnp.exp(p * log_v)
    time = one.time * jnp.exp((p - 1.0) * log_v)
    full = lambda x: jnp.broadcast_to(x, v0.shape)  # noqa: E731
    batch = Scale(
        alpha=one.alpha,
        beta=one.beta,
        gamma=one.gamma,
        lam=one.lam * jnp.exp(q * log_v),
        length=length,
        time=time,
        force=one.force * jnp.exp((2.0 - p) * log_v),
        momentum=one.momentum * jnp.where(ok, v0, 1.0),
        valid=full(one.valid) & ok,
    )
    return batch, jnp.log10(one.lam) + q * log_v / jnp.log(10.0)
