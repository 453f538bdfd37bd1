"""Normal contact force models: the family F = -K δ^α - C δ^β sign(v)|v|^γ (eq. 3) and its cases.

Every model is an `eqx.Module`, so a PyTree: `jax.vmap` and `jax.grad` work over its fields. The
force acts on the overlap coordinate δ (m), whose rate is v = dδ/dt (m/s): F < 0 pushes the bodies
apart (repulsive), F > 0 pulls them together (attractive). The dashpot opposes the motion.

`NonNewtonianDashpot.from_restitution` and `KuwabaraKono.from_restitution` invert the master curves
(`_master.inverse`), which are built from these models: that function-local import is the package's
one import against the layers, and `tests/test_layers.py` allows it and no other.
"""

import abc
import math
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike

from .._util.powers import power, signed_power
from .._util.validation import check_positive, check_range, is_concrete
from .contact import Contact


class AbstractForceModel(eqx.Module):
    """A normal force F(δ, v) = -K·max(δ,0)^α - C·δ^β·sign(v)|v|^γ, in N.

    Subclasses say what α, β, γ, K and C are. The elastic term is clamped at δ = 0 (no tension in
    the spring); with β = 0 the dashpot term does not vanish at δ = 0.

    Each class also says what [`calibrate`][jaxcontact.calibrate] fits (`free_parameters`), how
    to rebuild itself with a new damping ([`with_damping`][jaxcontact.AbstractForceModel.with_damping],
    [`from_damping`][jaxcontact.AbstractForceModel.from_damping]), its
    [`PowerLaw`][jaxcontact.PowerLaw] form, and which master table serves it
    ([`master_key`][jaxcontact.AbstractForceModel.master_key]).
    """

    free_parameters: ClassVar[tuple[str, ...]] = ()
    """The parameters [`calibrate`][jaxcontact.calibrate] fits, in order: `"log_damping"` (the
    natural log of the damping parameter in SI units), `"log_mu"`, `"n"` or `"gamma"`."""
    damping_unit: ClassVar[float] = 1.0
    """C per unit of the class's damping parameter: 4π for the non-Newtonian dashpot's μ, else 1."""
    gamma_max: ClassVar[float] = math.inf
    """The largest valid velocity exponent γ, where γ is a free parameter."""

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

    def as_power_law(self, contact: Contact) -> "PowerLaw":
        """This model as the general family, `PowerLaw(α, β, γ, C, K)` (C and K in SI units for
        `contact`): the same force at every δ and v."""
        alpha, beta, gamma = self.exponents()
        return PowerLaw(alpha, beta, gamma, self.damping_coefficient(contact), self.stiffness(contact))

    def with_damping(self, damping, gamma=None) -> "AbstractForceModel":
        """This model with damping coefficient C = `damping` (N m^-β (m/s)^-γ) and, where γ is a free
        parameter of the class, velocity exponent `gamma` (default: unchanged)."""
        raise ValueError(
            f"{type(self).__name__} has no damping parameters to calibrate; pass a NonNewtonianDashpot, "
            "KuwabaraKono, Tsuji, LeeHerrmann, LinearSpringDashpot or PowerLaw"
        )

    @classmethod
    def from_damping(cls, damping, gamma=None, stiffness=None) -> "AbstractForceModel":
        """The model of this class with damping coefficient C = `damping` (N m^-β (m/s)^-γ), the
        velocity exponent `gamma` where the class has it free (the non-Newtonian dashpot's n), and
        the spring `stiffness` where the class has one of its own (N m^-α)."""
        raise ValueError(f"{cls.__name__} cannot be built from a damping coefficient alone")

    def master_key(self) -> tuple[float, float, float | None]:
        """(α, β, γ) as Python floats, γ `None` if it is traced: the exponents by which the master
        tables ([`load_tables`][jaxcontact.load_tables]) are found. A table with γ as an axis serves
        every γ in its range; one with a fixed γ serves that γ only. `ValueError` if α or β is
        traced."""
        alpha, beta, gamma = self.exponents()
        if not is_concrete((alpha, beta)):
            raise ValueError("method='master' needs the model's α and β as concrete values, not traced")
        return float(alpha), float(beta), float(gamma) if is_concrete(gamma) else None


class PowerLaw(AbstractForceModel):
    """The general family of eq. 3, F = -K δ^α - C δ^β sign(v)|v|^γ, of which all the other models
    are cases. All five numbers are PyTree leaves (so they can be traced and differentiated)."""

    free_parameters: ClassVar[tuple[str, ...]] = ("log_damping", "gamma")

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

    def with_damping(self, damping, gamma=None):
        gamma = self.gamma if gamma is None else gamma
        return PowerLaw(self.alpha, self.beta, gamma, damping, self.stiffness_)


class NonNewtonianDashpot(AbstractForceModel):
    """Alizadeh, Bertrand & Chaouki (2013), eq. 21: a Hertz spring and a dashpot filled with a
    power-law liquid, F = -4/3·E*·√R*·δ^{3/2} - 4πμ·δ·sign(v)|v|^n (α = 3/2, β = 1, γ = n, C = 4πμ).
    """

    free_parameters: ClassVar[tuple[str, ...]] = ("log_mu", "n")
    damping_unit: ClassVar[float] = 4.0 * math.pi
    gamma_max: ClassVar[float] = 5.0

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
        # The one import that closes a cycle (the master curves are built from these models).
        from .._master.inverse import damping_for_restitution

        return damping_for_restitution(cls, restitution, v0, contact, n=n)

    def exponents(self):
        return 1.5, 1.0, self.n

    def stiffness(self, contact):
        return contact.hertz_stiffness

    def damping_coefficient(self, contact):
        return self.damping_unit * jnp.asarray(self.mu)

    def with_damping(self, damping, gamma=None):
        return NonNewtonianDashpot(damping / self.damping_unit, self.n if gamma is None else gamma)

    @classmethod
    def from_damping(cls, damping, gamma=None, stiffness=None):
        if gamma is None:
            raise ValueError("NonNewtonianDashpot.from_damping needs `gamma`, the index n")
        return cls(damping / cls.damping_unit, gamma)


class Hertz(AbstractForceModel):
    """The elastic Hertz contact, F = -4/3·E*·√R*·δ^{3/2}: no dissipation, restitution 1."""

    def exponents(self):
        return 1.5, 0.0, 1.0

    def stiffness(self, contact):
        return contact.hertz_stiffness

    def damping_coefficient(self, contact):
        return jnp.zeros_like(contact.hertz_stiffness)


class AbstractHertzDashpot(AbstractForceModel):
    """A Hertz spring and a dashpot with one adjustable coefficient C, in SI units."""

    free_parameters: ClassVar[tuple[str, ...]] = ("log_damping",)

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

    def with_damping(self, damping, gamma=None):
        return type(self)(damping)

    @classmethod
    def from_damping(cls, damping, gamma=None, stiffness=None):
        return cls(damping)


class LeeHerrmann(AbstractHertzDashpot):
    """Lee & Herrmann: a Hertz spring and a linear dashpot, F = -4/3·E*·√R*·δ^{3/2} - C·v.
    `damping` C is in N s/m."""

    def exponents(self):
        return 1.5, 0.0, 1.0


class KuwabaraKono(AbstractHertzDashpot):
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
        from .._master.inverse import damping_for_restitution

        return damping_for_restitution(cls, restitution, v0, contact)

    def exponents(self):
        return 1.5, 0.5, 1.0


class Tsuji(AbstractHertzDashpot):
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

    free_parameters: ClassVar[tuple[str, ...]] = ("log_damping",)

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

    def with_damping(self, damping, gamma=None):
        return LinearSpringDashpot(self.stiffness_, damping)

    @classmethod
    def from_damping(cls, damping, gamma=None, stiffness=None):
        if stiffness is None:
            raise ValueError("LinearSpringDashpot.from_damping needs its `stiffness` K (N/m)")
        return cls(stiffness, damping)
