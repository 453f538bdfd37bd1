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

import jax.numpy as jnp

from .problem import Scaled


def certainly_captured(problem: Scaled, t, w, z, budget, floor):
    """Whether the collision at the state (t, w, z) on the way out is certainly captured (see the
    module docstring): it cannot bring the overlap back to 0 before the time `budget` (in T) at a
    rebound speed above `floor` (in v0). Dimensionless; never for Λ = 0, nor on the way in."""
    alpha, beta, gamma = problem.alpha, problem.beta, problem.gamma
    lam = jnp.where(problem.lam > 0, problem.lam, 1.0)
    v = jnp.maximum(-problem.rate(z)[0], 0.0)
    xi = jnp.maximum(problem.overlap(w), 1e-300)
    log_xi, log_lam = jnp.log(xi), jnp.log(lam)
    r = (alpha - beta) / gamma
    creep = jnp.exp(r * log_xi - log_lam / gamma)  # u_c(ξ)
    energy = 0.5 * v**2 + xi ** (1.0 + alpha) / (1.0 + alpha)
    low_energy = 2.0 * energy <= floor**2
    slow = xi >= (budget - t) * jnp.maximum(v, creep)
    # The invariant region, with the c that makes φ largest.
    c = jnp.where(gamma < 2.0, (2.0 / (2.0 - jnp.minimum(gamma, 1.9))) ** (1.0 / gamma), 2.0)
    log_phi = jnp.log((c**gamma - 1.0) / (r * c**2))
    k = 2.0 * r - (1.0 + alpha)
    log_k_now = k * log_xi - 2.0 * log_lam / gamma  # log K(ξ)
    inside = (v <= c * creep) & (log_k_now <= log_phi)
    # k < 0: the region holds down to ξ_k (K(ξ_k) = φ); the time to get there, and the energy left.
    safe_k = jnp.where(k < 0, k, -1.0)
    log_xi_k = (log_phi + 2.0 * log_lam / gamma) / safe_k
    xi_k = jnp.exp(jnp.minimum(log_xi_k, log_xi))
    one_minus_r = jnp.where(jnp.abs(1.0 - r) > 1e-12, 1.0 - r, 1.0)
    integral = jnp.where(
        jnp.abs(1.0 - r) > 1e-12,
        (xi**one_minus_r - xi_k**one_minus_r) / one_minus_r,
        log_xi - jnp.log(xi_k),
    )
    tau = jnp.exp(log_lam / gamma) / c * integral
    creep_k = jnp.exp(r * jnp.log(xi_k) - log_lam / gamma)
    energy_k = jnp.minimum(0.5 * (c * creep_k) ** 2 + xi_k ** (1.0 + alpha) / (1.0 + alpha), energy)
    escapes_late = (t + tau >= budget) | (2.0 * energy_k <= floor**2)
    region = inside & jnp.where(k >= 0, True, escapes_late)
    out = problem.rate(z)[0] <= 0
    return (problem.lam > 0) & out & (low_energy | slow | region)
