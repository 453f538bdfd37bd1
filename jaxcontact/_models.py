"""Normal contact force models: the family F = -K δ^α - C δ^β sign(v)|v|^γ (eq. 3) and its cases.

Every model is an `eqx.Module`, so a PyTree: `jax.vmap` and `jax.grad` work over its fields. The
force acts on the overlap coordinate δ (m), whose rate is v = dδ/dt (m/s): F < 0 pushes the bodies
apart (repulsive), F > 0 pulls them together (attractive). The dashpot opposes the motion.
"""

import abc
import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike

from ._contact import Contact
from ._validation import check_positive, check_range, is_concrete


def power(x, p):
    """`x**p` for `x ≥ 0`, with `0**0 = 1`, exact fast paths for the exponents the models use, and
    derivatives that stay finite at `x = 0` (the double-`where` trick)."""
    static = isinstance(p, (int, float))
    if static and p == 0:
        return jnp.ones_like(x)
    if static and p == 1:
        return x
    positive = x > 0
    safe = jnp.where(positive, x, 1.0)
    if static:
        fast = {0.25: lambda s: jnp.sqrt(jnp.sqrt(s)), 0.5: jnp.sqrt, 1.5: lambda s: s * jnp.sqrt(s)}
        value = fast.get(p, lambda s: s**p)(safe)
        return jnp.where(positive, value, 0.0)
    value = jnp.exp(p * jnp.log(safe))
    return jnp.where(positive, value, jnp.where(p == 0, 1.0, 0.0))


def signed_power(v, p):
    """`sign(v)·|v|**p`, differentiable at `v = 0` for any `p > 0`."""
    if isinstance(p, (int, float)) and p == 1:
        return v
    return jnp.sign(v) * power(jnp.abs(v), p)


class AbstractForceModel(eqx.Module):
    """A normal force F(δ, v) = -K·max(δ,0)^α - C·δ^β·sign(v)|v|^γ, in N.

    Subclasses say what α, β, γ, K and C are. The elastic term is clamped at δ = 0 (no tension in
    the spring); with β = 0 the dashpot term does not vanish at δ = 0.
    """

    @abc.abstractmethod
    def exponents(self) -> tuple:
        """(α, β, γ), dimensionless. Python floats where the model fixes them."""

    @abc.abstractmethod
    def stiffness(self, contact: Contact) -> Array:
        """K, in N m^-α."""

    @abc.abstractmethod
    def damping_coefficient(self, contact: Contact) -> Array:
        """C, in N m^-β (m/s)^-γ."""

    def force(self, overlap: ArrayLike, velocity: ArrayLike, contact: Contact) -> Array:
        """The normal force F, in N, at overlap δ (m) and overlap rate v (m/s). Negative is repulsive."""
        alpha, beta, gamma = self.exponents()
        clamped = jnp.maximum(overlap, 0.0)
        elastic = self.stiffness(contact) * power(clamped, alpha)
        dashpot = self.damping_coefficient(contact) * power(clamped, beta) * signed_power(velocity, gamma)
        return -(elastic + dashpot)


class PowerLaw(AbstractForceModel):
    """The general family of eq. 3, F = -K δ^α - C δ^β sign(v)|v|^γ, of which all the other models
    are cases. All five numbers are PyTree leaves (so they can be traced and differentiated)."""

    alpha: ArrayLike
    beta: ArrayLike
    gamma: ArrayLike
    damping: ArrayLike
    stiffness_: ArrayLike | None

    def __init__(self, alpha, beta, gamma, damping, stiffness=None):
        """**Arguments:**

        - `alpha`, `beta`, `gamma`: the exponents α > 0, β ≥ 0, γ > 0, dimensionless.
        - `damping`: C ≥ 0, in N m^-β (m/s)^-γ.
        - `stiffness`: K > 0, in N m^-α. If `None`, Hertz's 4/3·E*·√R* (N m^-3/2), which needs α = 3/2.
        """
        self.alpha = alpha
        self.beta = beta
        self.gamma = gamma
        self.damping = damping
        self.stiffness_ = stiffness

    def __check_init__(self):
        check_positive("alpha", self.alpha)
        check_positive("beta", self.beta, allow_zero=True)
        check_positive("gamma", self.gamma)
        check_positive("damping", self.damping, allow_zero=True)
        check_positive("stiffness", self.stiffness_)
        if self.stiffness_ is None and is_concrete(self.alpha) and float(self.alpha) != 1.5:
            raise ValueError(f"`stiffness` is needed when alpha != 3/2 (got alpha={float(self.alpha)!r})")

    def exponents(self):
        return self.alpha, self.beta, self.gamma

    def stiffness(self, contact):
        return contact.hertz_stiffness if self.stiffness_ is None else jnp.asarray(self.stiffness_)

    def damping_coefficient(self, contact):
        return jnp.asarray(self.damping)


class NonNewtonianDashpot(AbstractForceModel):
    """Alizadeh, Bertrand & Chaouki (2013), eq. 21: a Hertz spring and a dashpot filled with a
    power-law liquid, F = -4/3·E*·√R*·δ^{3/2} - 4πμ·δ·sign(v)|v|^n (α = 3/2, β = 1, γ = n, C = 4πμ).
    """

    mu: ArrayLike
    n: ArrayLike

    def __init__(self, mu, n):
        """**Arguments:**

        - `mu`: μ > 0, the lumped consistency of the dashpot's liquid, in N m⁻¹ (m/s)^-n.
        - `n`: the liquid's power-law index n_l in (0, 5], dimensionless: > 1 shear-thickening
            (hard materials), < 1 shear-thinning (soft ones).
        """
        self.mu = mu
        self.n = n

    def __check_init__(self):
        check_positive("mu", self.mu)
        check_range("n", self.n, 0.0, 5.0, closed_high=True)

    @classmethod
    def from_restitution(cls, restitution, v0, n, contact: Contact) -> "NonNewtonianDashpot":
        """The dashpot of index `n` whose restitution at impact velocity `v0` is `restitution`: μ
        from the inverse of the master curve e = f(Λ, n), which is strictly decreasing in Λ (see
        [`damping_for_restitution`][]). Milliseconds, no ODE solve.

        **Arguments:**

        - `restitution`: e in (0, 1), dimensionless, inside the master table's range.
        - `v0`: the impact velocity, m/s.
        - `n`: the power-law index (dimensionless).
        - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).

        **Returns:**

        `NonNewtonianDashpot(mu, n)`, μ in N m^-1 (m/s)^-n.
        """
        from ._master import damping_for_restitution

        return damping_for_restitution(cls, restitution, v0, contact, n=n)

    def exponents(self):
        return 1.5, 1.0, self.n

    def stiffness(self, contact):
        return contact.hertz_stiffness

    def damping_coefficient(self, contact):
        return 4.0 * math.pi * jnp.asarray(self.mu)


class Hertz(AbstractForceModel):
    """The elastic Hertz contact, F = -4/3·E*·√R*·δ^{3/2}: no dissipation, restitution 1."""

    def exponents(self):
        return 1.5, 0.0, 1.0

    def stiffness(self, contact):
        return contact.hertz_stiffness

    def damping_coefficient(self, contact):
        return jnp.zeros_like(contact.hertz_stiffness)


class _AbstractHertzDashpot(AbstractForceModel):
    """A Hertz spring and a dashpot with one adjustable coefficient C, in SI units."""

    damping: ArrayLike

    def __init__(self, damping):
        """**Arguments:**

        - `damping`: C > 0, in N m^-β (m/s)^-1 (see the class docstring for β).
        """
        self.damping = damping

    def __check_init__(self):
        check_positive("damping", self.damping)

    def stiffness(self, contact):
        return contact.hertz_stiffness

    def damping_coefficient(self, contact):
        return jnp.asarray(self.damping)


class LeeHerrmann(_AbstractHertzDashpot):
    """Lee & Herrmann: a Hertz spring and a linear dashpot, F = -4/3·E*·√R*·δ^{3/2} - C·v.
    `damping` C is in N s/m."""

    def exponents(self):
        return 1.5, 0.0, 1.0


class KuwabaraKono(_AbstractHertzDashpot):
    """Kuwabara & Kono (also Brilliantov et al.): F = -4/3·E*·√R*·δ^{3/2} - C·δ^{1/2}·v.
    `damping` C is in N s m^-3/2."""

    @classmethod
    def from_restitution(cls, restitution, v0, contact: Contact) -> "KuwabaraKono":
        """The Kuwabara-Kono model whose restitution at impact velocity `v0` is `restitution`,
        from the inverse of its master curve e = f(Λ) ([`damping_for_restitution`][]).

        **Arguments:**

        - `restitution`: e in (0, 1), dimensionless; `v0`: the impact velocity, m/s.
        - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).

        **Returns:**

        `KuwabaraKono(C)`, C in N s m^-3/2.
        """
        from ._master import damping_for_restitution

        return damping_for_restitution(cls, restitution, v0, contact)

    def exponents(self):
        return 1.5, 0.5, 1.0


class Tsuji(_AbstractHertzDashpot):
    """Tsuji et al.: F = -4/3·E*·√R*·δ^{3/2} - C·δ^{1/4}·v, whose restitution does not depend on v0
    when C = α_d·√(m*·K) (see [`Tsuji.from_restitution`][]). `damping` C is in N s m^-5/4."""

    @classmethod
    def from_restitution(cls, restitution, contact: Contact) -> "Tsuji":
        """The Tsuji model whose restitution is `restitution` at every impact velocity.

        **Arguments:**

        - `restitution`: the coefficient of restitution e in (0, 1), dimensionless.
        - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).

        **Returns:**

        `Tsuji(C)` with C = α_d·√(m*·K), α_d = √5·(-ln e)/√(π² + ln² e), in N s m^-5/4. This is
        exact for a contact that ends at δ = 0: Tsuji's restitution is e = exp(-πζ/√(1-ζ²)),
        ζ = α_d/√5, at every impact velocity (tested against the solve to 1e-10 at rtol 1e-12).
        """
        check_range("restitution", restitution, 0.0, 1.0, closed_high=False)
        log_e = jnp.log(restitution)
        alpha_d = math.sqrt(5.0) * (-log_e) / jnp.sqrt(math.pi**2 + log_e**2)
        return cls(alpha_d * jnp.sqrt(contact.mass * contact.hertz_stiffness))

    def exponents(self):
        return 1.5, 0.25, 1.0


class LinearSpringDashpot(AbstractForceModel):
    """The linear spring-dashpot, F = -K·δ - C·v (eqs. 4-6)."""

    stiffness_: ArrayLike
    damping: ArrayLike

    def __init__(self, stiffness, damping):
        """**Arguments:**

        - `stiffness`: K > 0, in N/m.
        - `damping`: C > 0, in N s/m.
        """
        self.stiffness_ = stiffness
        self.damping = damping

    def __check_init__(self):
        check_positive("stiffness", self.stiffness_)
        check_positive("damping", self.damping)

    @classmethod
    def from_restitution(cls, restitution, stiffness, contact: Contact) -> "LinearSpringDashpot":
        """The linear spring-dashpot of stiffness K whose restitution is `restitution`.

        **Arguments:**

        - `restitution`: e in (0, 1), dimensionless.
        - `stiffness`: K > 0, in N/m.
        - `contact`: the [`Contact`][] (only m*, in kg, is used).

        **Returns:**

        `LinearSpringDashpot(K, C)` with C = 2ξ√(m*K), ξ = -ln e/√(π² + ln² e), in N s/m.
        """
        check_range("restitution", restitution, 0.0, 1.0, closed_high=False)
        check_positive("stiffness", stiffness)
        log_e = jnp.log(restitution)
        zeta = -log_e / jnp.sqrt(math.pi**2 + log_e**2)
        return cls(stiffness, 2.0 * zeta * jnp.sqrt(contact.mass * stiffness))

    def exponents(self):
        return 1.0, 0.0, 1.0

    def stiffness(self, contact):
        return jnp.asarray(self.stiffness_)

    def damping_coefficient(self, contact):
        return jnp.asarray(self.damping)
