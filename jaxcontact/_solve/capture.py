"""When a collision is certainly captured: a bound that ends the solve of an over-damped rebound
long before its time budget, so that no step budget decides the outcome.

On the way out (u = -v ≤ 0, v ≥ 0) the dimensionless motion is

    ξ' = -v,   v' = ξ^α - Λ·ξ^β·v^γ,

and the force vanishes on the creep curve v = u_c(ξ) = (ξ^(α-β)/Λ)^(1/γ), which falls as ξ does
(α > β for every model). Three facts bound what is left of the collision:

1. **Energy.** E = v²/2 + ξ^(1+α)/(1+α) never grows (E' = -Λ·ξ^β·v^(1+γ)), so the rebound speed at
   separation is at most √(2E).
2. **A speed bound.** v falls wherever it exceeds u_c(ξ), so it stays below B = max(v, u_c(ξ)), and
   the overlap needs at least ξ/B more time to reach 0.
3. **An invariant region.** For c > 1, on the curve v = c·u_c(ξ),
   d(v - c·u_c)/dt = ξ^α·(1 - c^γ) + c²·r·u_c²/ξ with r = (α-β)/γ, which is ≤ 0 where
   K(ξ) = u_c(ξ)²/ξ^(1+α) ≤ φ = (c^γ - 1)/(r·c²). There the region v ≤ c·u_c(ξ) is never left,
   and the overlap falls no faster than c·u_c(ξ). K = ξ^k·Λ^(-2/γ), k = 2r - (1+α):
   - k ≥ 0 (the creep deepens as ξ → 0: the linear spring-dashpot, Lee-Herrmann, Tsuji, the
     non-Newtonian dashpot with n ≤ 0.4): once in the region with K ≤ φ, the overlap never returns
     faster than c·u_c(0) = 0. This is exact over-damping: for the linear spring-dashpot, with
     c = 2, K = Λ^-2 ≤ 1/4 is Λ ≥ 2; for Tsuji's model, Λ ≥ √5.
   - k < 0 (inertia wins near ξ = 0: Kuwabara-Kono, the non-Newtonian dashpot with n > 0.4): the
     region holds down to ξ_k where K = φ. Reaching it takes at least
     τ = ∫ dξ/(c·u_c) from ξ_k to ξ, and at it E ≤ (c·u_c(ξ_k))²/2 + ξ_k^(1+α)/(1+α).

The collision is certainly captured (it cannot return to δ = 0 within the time budget at a rebound
speed the solve resolves) when √(2E) ≤ floor, when t + ξ/B ≥ budget, or, in the region, for k ≥ 0,
and for k < 0 when t + τ ≥ budget or the energy bound at ξ_k is below the floor. c is the one that
makes φ largest, c^γ = 2/(2-γ) (2 for γ ≥ 2).
"""

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from .problem import Scaled


class CaptureBound(eqx.Module):
    """Whether a collision on the way out is certainly captured (see the module docstring): it
    cannot bring the overlap back to 0 before the time `budget` (in T) at a rebound speed above
    `floor` (in v0). Never for Λ = 0, nor on the way in. Dimensionless.

    What does not depend on the state is worked out once, so that the test at each step (`__call__`)
    is a few exponentials.
    """

    problem: Scaled
    budget: Float[Array, ""]
    floor: Float[Array, ""]
    log_scale: Float[Array, ""]  # log Λ^(1/γ): u_c(ξ) = exp(r·log ξ - log_scale)
    r: Float[Array, ""]
    k: Float[Array, ""]
    c: Float[Array, ""]
    log_phi: Float[Array, ""]
    log_xi_k: Float[Array, ""]  # log ξ_k (k < 0)
    at_k: Float[Array, "3"]  # ξ_k^(1-r), u_c(ξ_k), ξ_k^(1+α)

    def __init__(self, problem: Scaled, budget, floor):
        """**Arguments:** the `problem`, the time `budget` (in T) and the `floor` of resolved
        rebound speeds (in v0)."""
        alpha, beta, gamma = problem.alpha, problem.beta, problem.gamma
        self.problem, self.budget, self.floor = problem, budget, floor
        self.log_scale = jnp.log(jnp.where(problem.lam > 0, problem.lam, 1.0)) / gamma
        self.r = (alpha - beta) / gamma
        self.k = 2.0 * self.r - (1.0 + alpha)
        # The invariant region, with the c that makes φ largest.
        self.c = jnp.where(gamma < 2.0, (2.0 / (2.0 - jnp.minimum(gamma, 1.9))) ** (1.0 / gamma), 2.0)
        self.log_phi = jnp.log((self.c**gamma - 1.0) / (self.r * self.c**2))
        # k < 0: the region holds down to ξ_k, where K(ξ_k) = φ.
        self.log_xi_k = (self.log_phi + 2.0 * self.log_scale) / jnp.where(self.k < 0, self.k, -1.0)
        self.at_k = self._powers(jnp.minimum(self.log_xi_k, 10.0))  # (used where ξ > ξ_k)

    def _powers(self, log_xi):
        """ξ^(1-r), u_c(ξ) and ξ^(1+α) at log ξ."""
        exponents = jnp.stack([1.0 - self.r, self.r, 1.0 + jnp.asarray(self.problem.alpha, log_xi.dtype)])
        return jnp.exp(exponents * log_xi - jnp.stack([0.0, self.log_scale, 0.0]))

    def __call__(self, t, w, z):
        """Whether the collision at the state (t, w, z) is certainly captured."""
        problem, r, alpha, c = self.problem, self.r, self.problem.alpha, self.c
        v = jnp.maximum(-problem.rate(z)[0], 0.0)
        xi = jnp.maximum(problem.overlap(w), 1e-300)
        log_xi = jnp.log(xi)
        powers = self._powers(log_xi)
        creep = powers[1]  # u_c(ξ)
        energy = 0.5 * v**2 + powers[2] / (1.0 + alpha)
        low_energy = 2.0 * energy <= self.floor**2
        slow = xi >= (self.budget - t) * jnp.maximum(v, creep)
        inside = (v <= c * creep) & (self.k * log_xi - 2.0 * self.log_scale <= self.log_phi)
        # k < 0: the time to reach ξ_k (0 below it), and the energy left there (ξ_k = ξ below it).
        below = log_xi <= self.log_xi_k
        at_k = jnp.where(below, powers, self.at_k)
        linear = jnp.abs(1.0 - r) <= 1e-12
        one_minus_r = jnp.where(linear, 1.0, 1.0 - r)
        integral = jnp.where(linear, log_xi - self.log_xi_k, (powers[0] - at_k[0]) / one_minus_r)
        tau = jnp.where(below, 0.0, jnp.exp(self.log_scale) / c * integral)
        energy_k = 0.5 * (c * at_k[1]) ** 2 + at_k[2] / (1.0 + alpha)
        escapes_late = (t + tau >= self.budget) | (2.0 * jnp.minimum(energy_k, energy) <= self.floor**2)
        region = inside & jnp.where(self.k >= 0, True, escapes_late)
        return (problem.lam > 0) & (z <= 0) & (low_energy | slow | region)
