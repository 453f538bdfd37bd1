"""The dimensionless problem of one collision (docs/equations.md, "Scaling"), in the variables of
the solve with smooth ends (see `phases.py`), and its dimensionless outcome."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from .._util.powers import power, signed_power


def ends_power(alpha, beta) -> int:
    """The q of the overlap variable w = ξ^(1/q): the smallest of 1, 2, 4 for which q·α and q·β
    are whole numbers (so every power of ξ is a polynomial in w), and 4 for exponents that are
    arrays or that no such q makes whole."""
    if isinstance(alpha, (int, float)) and isinstance(beta, (int, float)):
        for q in (1, 2, 4):
            if float(q * alpha).is_integer() and float(q * beta).is_integer():
                return q
    return 4


def _polynomial(w, exponent):
    """ξ^(m/q) = w^m: an integer power when m = q·(exponent) is a whole number known now (smooth
    across w = 0, where the last step may overshoot separation), else max(w, 0)^m."""
    if isinstance(exponent, (int, float)) and float(exponent).is_integer():
        return w ** int(exponent)
    return power(jnp.maximum(w, 0.0), exponent)


class Scaled(eqx.Module):
    """The dimensionless problem: the exponents α, β, γ and the group Λ (all dimensionless)."""

    alpha: ArrayLike
    beta: ArrayLike
    gamma: ArrayLike
    lam: Array

    @property
    def q(self) -> int:
        return ends_power(self.alpha, self.beta)

    def force(self, w, u):
        """The dimensionless force f = -ξ'' (positive = repulsive) at w = ξ^(1/q) and rate u."""
        q = self.q
        elastic = _polynomial(w, q * self.alpha)
        return elastic + self.lam * _polynomial(w, q * self.beta) * signed_power(u, self.gamma)

    def force_at_overlap(self, xi, u):
        """The same force at the overlap ξ (clamped at 0)."""
        xi = jnp.maximum(xi, 0.0)
        return power(xi, self.alpha) + self.lam * power(xi, self.beta) * signed_power(u, self.gamma)

    def overlap(self, w):
        """ξ = w^q."""
        return w**self.q

    def field(self, s, y):
        """d(t, w, u)/ds, with s the arc length in the (t, w) plane: dt/ds = a/ρ, dw/ds = u/ρ,
        du/ds = -f·a/ρ, a = dξ/dw = q·w^(q-1), ρ = √(u² + a²)."""
        _, w, u = y
        a = self.q * w ** (self.q - 1)
        inverse = jax.lax.rsqrt(u**2 + a**2)
        dt = a * inverse
        return jnp.stack([dt, u * inverse, -dt * self.force(w, u)])

    def force_rate(self, w, u):
        """ρ·df/ds = ∂f/∂w·u - ∂f/∂u·f·a: the sign of df/dt where w > 0, and finite at first touch.
        Zero at a peak of the repulsive force."""
        a = self.q * w ** (self.q - 1)
        f = self.force(w, u)
        _, rate = jax.jvp(self.force, (w, u), (u, -f * a))
        return rate

    def attraction_margin(self, w, u):
        """Positive while the force is repulsive on the way out, zero when it turns attractive.

        With β < α the force -ξ^β·(ξ^(α-β) - Λ|u|^γ) on the way out turns attractive when
        ξ = (Λ|u|^γ)^(1/(α-β)), always before ξ reaches 0 when Λ > 0. Written this way the
        condition is smooth, where the force itself is steep near separation. Held at 1 (never
        firing) when Λ = 0.
        """
        threshold = power(self.lam, 1.0 / (self.alpha - self.beta))
        rebound = jnp.maximum(-u, 0.0)
        margin = self.overlap(w) - threshold * power(rebound, self.gamma / (self.alpha - self.beta))
        return jnp.where(self.lam > 0, margin, 1.0)


class ScaledCollision(eqx.Module):
    """The dimensionless outcome of [`solve_scaled`][jaxcontact.solve_scaled]: times in T, the
    overlap in D, the force in m*·v0²/D, impulses in m*·v0 (see [`Collision`][jaxcontact.Collision]
    for the meaning of each field)."""

    restitution: Float[Array, ""]
    restitution_no_attraction: Float[Array, ""]
    contact_time: Float[Array, ""]
    repulsive_time: Float[Array, ""]
    max_overlap: Float[Array, ""]
    max_force: Float[Array, ""]
    impulse_repulsive: Float[Array, ""]
    impulse_attractive: Float[Array, ""]
    separated: Bool[Array, ""]
    num_steps: Int[Array, ""]
