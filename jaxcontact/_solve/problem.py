"""The dimensionless problem of one collision (docs/equations.md, "Scaling"), in the variables of
the solve with smooth ends (see `phases.py`), and its dimensionless outcome."""

import math

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from .._util.powers import power, signed_power


def ends_power(alpha, beta, radius: bool = False) -> int:
    """The q of the overlap variable w = ξ^(1/q): the smallest of 1, 2, 4 for which q·α and q·β
    are whole numbers (so every power of ξ is a polynomial in w), and 4 for exponents that are
    arrays or that no such q makes whole. With `radius`, q·1/2 is whole too (the contact radius
    √ξ of a Mindlin spring is then a polynomial in w)."""
    if isinstance(alpha, (int, float)) and isinstance(beta, (int, float)):
        for q in (2, 4) if radius else (1, 2, 4):
            if float(q * alpha).is_integer() and float(q * beta).is_integer():
                return q
    return 4


def overlap_power(w, exponent):
    """ξ^(m/q) = w^m, for m = `exponent`: an integer power when m is a whole number known now
    (smooth across w = 0, where the last step may overshoot separation), else max(w, 0)^m."""
    if isinstance(exponent, (int, float)) and float(exponent).is_integer():
        return w ** int(exponent)
    return power(jnp.maximum(w, 0.0), exponent)


# The largest p (see `rate_power`).
_MAX_RATE_POWER = 127.0
_SMOOTH = 2.0  # the least p·γ (see `rate_power`)


def rate_power(gamma):
    """The p of the rate variable z, u = sign(z)·|z|^p = z·(z²)^((p-1)/2) (see `Scaled`).

    1 where sign(u)|u|^γ is smooth enough at the turn u = 0: γ an odd whole number (the named
    models' γ = 1), or γ ≥ 2. Otherwise the smallest odd whole number with p·γ ≥ 2 (at most 127,
    which covers γ ≥ 0.016): then u and du/dz are polynomials in z, and the damping
    sign(z)|z|^(p·γ) and its derivative in γ, p·ln|z|·sign(z)|z|^(p·γ), have bounded, continuous
    second derivatives in z across the turn, where those of sign(u)|u|^γ, γ|u|^(γ-1) and
    |u|^γ·ln|u|, diverge or are not continuous. (With p·γ = 3/2 the solve's error estimate misses
    the turn's unbounded second derivative: derivatives of the contact times off by up to 6e-6 at
    the defaults.) A constant of the solve (a Python float where γ is one), never differentiated:
    the outcome does not depend on it.
    """
    if isinstance(gamma, (int, float)):
        if gamma >= _SMOOTH or (float(gamma).is_integer() and int(gamma) % 2 == 1):
            return 1.0
        return float(min(2 * math.ceil((_SMOOTH / gamma - 1.0) / 2.0) + 1, _MAX_RATE_POWER))
    gamma = jax.lax.stop_gradient(gamma)
    odd = 2.0 * jnp.ceil((_SMOOTH / gamma - 1.0) / 2.0) + 1.0
    return jnp.where(gamma >= _SMOOTH, 1.0, jnp.minimum(odd, _MAX_RATE_POWER))


class Scaled(eqx.Module):
    """The dimensionless problem: the exponents α, β, γ and the group Λ (all dimensionless).

    The solve carries the state (t, w, z): the time, the overlap as w = ξ^(1/q) (`q`, smooth at
    touch and separation) and the rate as z, u = sign(z)·|z|^p (`p`, smooth at maximum
    compression, where |u|^γ with γ < 1 is not).
    """

    alpha: ArrayLike
    beta: ArrayLike
    gamma: ArrayLike
    lam: Array
    p: ArrayLike
    radius: bool = eqx.field(static=True)

    def __init__(self, alpha, beta, gamma, lam, p=None, radius=False):
        """**Arguments:** the exponents `alpha`, `beta`, `gamma` and the group `lam` (Λ), the
        rate variable's power `p` (default: `rate_power(gamma)`, worked out once here), and
        `radius`: whether the contact radius √ξ must be smooth in w too (`ends_power`)."""
        self.alpha, self.beta, self.gamma, self.lam = alpha, beta, gamma, lam
        self.p = rate_power(gamma) if p is None else p
        self.radius = radius

    @property
    def q(self) -> int:
        return ends_power(self.alpha, self.beta, self.radius)

    def _rate_terms(self, z):
        """(u, du/dz, sign(u)|u|^γ) at the rate variable z: u = sign(z)·|z|^p, and the damping's
        sign(z)|z|^(p·γ). Where p is traced, from one log|z| (clamped at the smallest normal
        number, where its derivative is 0, as those of |z|^(p-1) and |z|^(p·γ) are at z = 0 for
        p·γ ≥ 2, which a traced p always gives)."""
        p = self.p
        if isinstance(p, float):
            if p == 1.0:
                u, slope = z, jnp.ones_like(z)
            else:
                even = (z * z) ** int((p - 1.0) / 2.0)  # |z|^(p-1), p odd
                u, slope = z * even, p * even
            return u, slope, signed_power(z, p * self.gamma)
        log_abs = 0.5 * jnp.log(jnp.maximum(z * z, jnp.finfo(z.dtype).tiny))
        even = jnp.exp((p - 1.0) * log_abs)
        return z * even, p * even, jnp.sign(z) * jnp.exp(p * self.gamma * log_abs)

    def rate(self, z):
        """(u, du/dz) at the rate variable z: u = sign(z)·|z|^p."""
        u, slope, _ = self._rate_terms(z)
        return u, slope

    def _force(self, w, damping):
        q = self.q
        return overlap_power(w, q * self.alpha) + self.lam * overlap_power(w, q * self.beta) * damping

    def force(self, w, z):
        """The dimensionless force f = -ξ'' (positive = repulsive) at w = ξ^(1/q) and z."""
        return self._force(w, self._rate_terms(z)[2])

    def force_at_overlap(self, xi, u):
        """The same force at the overlap ξ (clamped at 0) and the rate u."""
        xi = jnp.maximum(xi, 0.0)
        return power(xi, self.alpha) + self.lam * power(xi, self.beta) * signed_power(u, self.gamma)

    def overlap(self, w):
        """ξ = w^q."""
        return w**self.q

    def direction(self, w, z):
        """(dt, dw, dz) along the motion, unnormalised: the rates in t times a·du/dz, with
        a = dξ/dw = q·w^(q-1)."""
        a = self.q * w ** (self.q - 1)
        u, slope, damping = self._rate_terms(z)
        return a * slope, u * slope, -a * self._force(w, damping)

    def arc_inverse(self, dt, dw, dz):
        """1/ρ, the inverse norm of the unnormalised `direction` in the arc length's space: (t, w)
        where z is u (p = 1), (t, w, z) otherwise."""
        p = self.p
        if isinstance(p, float) and p == 1.0:
            return jax.lax.rsqrt(dt**2 + dw**2)
        return jax.lax.rsqrt(dt**2 + dw**2 + jnp.where(p == 1, 0.0, dz**2))

    def field(self, s, y):
        """d(t, w, z)/ds, with s the arc length in the plane (t, w) where z is u (p = 1), and in
        (t, w, z) otherwise, where du/dz vanishes at the turn. Smooth where the motion is (w at
        touch and separation, z at maximum compression), and s ≥ t."""
        _, w, z = y
        dt, dw, dz = self.direction(w, z)
        inverse = self.arc_inverse(dt, dw, dz)
        return jnp.stack([dt * inverse, dw * inverse, dz * inverse])

    def force_rate(self, w, z):
        """ρ·df/ds (ρ the norm of the unnormalised direction): the sign of df/dt where w > 0, and
        finite at first touch and at maximum compression. Zero at a peak of the repulsive force."""
        _, dw, dz = self.direction(w, z)
        _, rate = jax.jvp(self.force, (w, z), (dw, dz))
        return rate

    def attraction_margin(self, w, z, slack=0.0):
        """Positive while the force is repulsive on the way out, zero when it turns attractive:
        when the rebound speed v = |u| comes within `slack` (in v0) of the creep speed at which
        the force vanishes.

        With β < α the force -ξ^β·(ξ^(α-β) - Λ·v^γ) on the way out turns attractive when
        ξ = (Λ·v^γ)^(1/(α-β)), always before ξ reaches 0 when Λ > 0. Written this way the
        condition is smooth, where the force itself is steep near separation. The slack is the
        solve's resolution of v: a heavily damped rebound creeps along the curve where the force
        vanishes, closer to it than the solve resolves, and without slack the numerical
        trajectory could stay on its repulsive side for the whole budget. Since v is at its
        largest where the force vanishes, the slack changes the no-attraction restitution by at
        most `slack`, and the repulsive time by `slack` over the rate at which v closes on the
        creep speed. Held at 1 (never firing) when Λ = 0.
        """
        threshold = power(self.lam, 1.0 / (self.alpha - self.beta))
        rebound = jnp.maximum(-self.rate(z)[0], 0.0) + slack  # v + slack
        exponent = self.gamma / (self.alpha - self.beta)
        # The overlap signed as w (w·|w|^(q-1)): past separation, where the last step overshoots
        # to w < 0, the margin stays negative, so that a turn to attraction just before separation
        # is seen in the step that crosses both.
        signed = w * jnp.abs(w) ** (self.q - 1)
        margin = signed - threshold * power(rebound, exponent)
        return jnp.where(self.lam > 0, margin, 1.0)


class ScaledCollision(eqx.Module):
    """The dimensionless outcome of [`solve_scaled`][jaxcontact.solve_scaled]: times in T, the
    overlap in D, the force in m*·v0²/D, impulses in m*·v0 (see [`Collision`][jaxcontact.Collision]
    for the meaning of each field; `outcome` is an [`Outcome`][jaxcontact.Outcome] code)."""

    restitution: Float[Array, ""]
    restitution_no_attraction: Float[Array, ""]
    contact_time: Float[Array, ""]
    repulsive_time: Float[Array, ""]
    max_overlap: Float[Array, ""]
    max_force: Float[Array, ""]
    impulse_repulsive: Float[Array, ""]
    impulse_attractive: Float[Array, ""]
    separated: Bool[Array, ""]
    outcome: Int[Array, ""]
    num_steps: Int[Array, ""]
