"""Contact geometry: the effective mass, radius and modulus of a sphere/sphere or sphere/wall pair
(`Contact`), and the two bodies' own radii and masses for the tangential motion (`Bodies`)."""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import ArrayLike

from .._util.validation import check_positive
from .materials import Material


class Contact(eqx.Module):
    """The effective quantities of a normal contact (Alizadeh et al. 2013, eq. 7 and its text).

    1/R* = 1/Rᵢ + 1/Rⱼ, 1/E* = (1-νᵢ²)/Eᵢ + (1-νⱼ²)/Eⱼ, 1/m* = 1/mᵢ + 1/mⱼ. A flat wall has
    infinite radius and mass, so R* and m* are the sphere's; the wall's E and ν still enter E*.

    A PyTree: `jax.vmap` and `jax.grad` work over its fields.
    """

    mass: ArrayLike
    radius: ArrayLike
    modulus: ArrayLike

    def __check_init__(self):
        check_positive("mass", self.mass)
        check_positive("radius", self.radius)
        check_positive("modulus", self.modulus)

    @classmethod
    def sphere_sphere(cls, a: Material, b: Material) -> "Contact":
        """Two spheres, possibly of different materials and sizes.

        **Arguments:**

        - `a`, `b`: the two [`Material`][]s (E in Pa, ρ in kg/m³, R in m).

        **Returns:**

        A `Contact` with m* in kg, R* in m and E* in Pa.
        """
        ma, mb = a.mass, b.mass
        return cls(
            mass=ma * mb / (ma + mb),
            radius=a.radius * b.radius / (a.radius + b.radius),
            modulus=_effective_modulus(a, b),
        )

    @classmethod
    def sphere_wall(cls, sphere: Material, wall: Material) -> "Contact":
        """A sphere hitting a flat wall of infinite mass and radius.

        **Arguments:**

        - `sphere`: the sphere's [`Material`][] (E in Pa, ρ in kg/m³, R in m).
        - `wall`: the wall's [`Material`][]; only its E and ν are used.

        **Returns:**

        A `Contact` with m* = the sphere's mass (kg), R* = its radius (m), and E* (Pa) from both.
        """
        return cls(mass=sphere.mass, radius=sphere.radius, modulus=_effective_modulus(sphere, wall))

    @property
    def hertz_stiffness(self):
        """Hertz's stiffness K = 4/3·E*·√R*, in N m^-3/2."""
        return (4.0 / 3.0) * self.modulus * jnp.sqrt(self.radius)

    def characteristic_time(self, density):
        """The paper's eq. 22, τc = R*·√(8πρ/(3E*)), in s, for a sphere of density ρ (kg/m³)."""
        return self.radius * jnp.sqrt(8.0 * math.pi * density / (3.0 * self.modulus))


Contact.__init__.__doc__ = """**Arguments:**

- `mass`: the effective mass m*, in kg.
- `radius`: the effective radius R*, in m.
- `modulus`: the effective Young's modulus E*, in Pa.

Usually built with [`Contact.sphere_sphere`][] or [`Contact.sphere_wall`][].
"""


def _effective_modulus(a: Material, b: Material):
    return 1.0 / ((1 - a.poisson_ratio**2) / a.youngs_modulus + (1 - b.poisson_ratio**2) / b.youngs_modulus)


# A solid sphere's moment of inertia about its centre, in units of m·R².
SOLID_SPHERE_INERTIA = 2.0 / 5.0


class Bodies(eqx.Module):
    """The two bodies of an oblique contact, as its tangential motion needs them: each one's
    radius (the lever arm of the friction force about its centre) and mass. Both are solid
    spheres (I = 2/5·m·R²), or body b is a fixed wall (`radius_b` and `mass_b` None).

    Spins are about one axis normal to the impact plane, each signed so that the contact point
    slips at vs = vt + R_a·ω_a + R_b·ω_b, with vt the tangential velocity of a's centre relative
    to b's (so equal signs are the spins of two spheres whose surfaces rub against each other at
    the contact, and opposite signs, for equal R·ω, roll on each other like meshing gears).

    A PyTree: `jax.vmap` and `jax.grad` work over its fields.
    """

    radius_a: ArrayLike
    mass_a: ArrayLike
    radius_b: ArrayLike | None = None
    mass_b: ArrayLike | None = None

    def __check_init__(self):
        if (self.radius_b is None) != (self.mass_b is None):
            raise ValueError("give both `radius_b` and `mass_b` (two spheres) or neither (a wall)")
        for name in ("radius_a", "mass_a", "radius_b", "mass_b"):
            check_positive(name, getattr(self, name))

    @classmethod
    def spheres(cls, a: Material, b: Material) -> "Bodies":
        """Two spheres (as [`Contact.sphere_sphere`][jaxcontact.Contact.sphere_sphere]).

        **Arguments:**

        - `a`, `b`: the two [`Material`][]s (R in m, ρ in kg/m³).

        **Returns:**

        `Bodies` with each sphere's radius (m) and mass (kg).
        """
        return cls(radius_a=a.radius, mass_a=a.mass, radius_b=b.radius, mass_b=b.mass)

    @classmethod
    def wall(cls, sphere: Material) -> "Bodies":
        """A sphere and a fixed wall (as [`Contact.sphere_wall`][jaxcontact.Contact.sphere_wall]).

        **Arguments:**

        - `sphere`: the sphere's [`Material`][] (R in m, ρ in kg/m³).

        **Returns:**

        `Bodies` with the sphere's radius (m) and mass (kg), and no body b.
        """
        return cls(radius_a=sphere.radius, mass_a=sphere.mass)

    def rolling_slip(self, spin_a, spin_b):
        """R_a·ω_a + R_b·ω_b: what the spins add to the contact point's slip velocity, m/s
        (spins in rad/s; a wall's spin is 0)."""
        if self.radius_b is None:
            return self.radius_a * spin_a
        return self.radius_a * spin_a + self.radius_b * spin_b

    def spin_gain(self):
        """(dω_a/dJ, dω_b/dJ): each body's change of spin per unit tangential impulse J on a, in
        rad s^-1 per N s (R/I = 1/(2/5·m·R)); 0 for a wall."""
        gain = lambda m, r: 1.0 / (SOLID_SPHERE_INERTIA * m * r)  # noqa: E731
        b = 0.0 if self.radius_b is None else gain(self.mass_b, self.radius_b)
        return gain(self.mass_a, self.radius_a), b

    def rolling_velocity(self, spin_a, spin_b, radius):
        """R*·(ω_b - ω_a): the rolling velocity of the contact, m/s, for the effective radius
        R* = `radius` (m) and the spins in rad/s (signed as for `rolling_slip`: the rolling
        resistance resists their difference; a wall's spin is 0)."""
        return radius * ((0.0 if self.radius_b is None else spin_b) - spin_a)

    def rolling_factors(self, mass, radius):
        """(χsr, χrr): how the contact point's slip velocity and the rolling velocity change with
        the rolling resistance's force impulse Jr, in units of Jr/m* (and the rolling velocity with
        the tangential impulse J, by χsr): χsr = -m*·R*·(R_a/I_a - R_b/I_b) and
        χrr = m*·R*²·(1/I_a + 1/I_b), for m* = `mass` (kg) and R* = `radius` (m); dimensionless
        (-5/2 and 5/2 for a sphere on a wall, 0 and 5/8 for two equal spheres)."""
        gain_a, gain_b = self.spin_gain()  # R/I
        b_radius = 1.0 if self.radius_b is None else self.radius_b
        coupling = -mass * radius * (gain_a - gain_b)
        rolling = mass * radius**2 * (gain_a / self.radius_a + gain_b / b_radius)
        return coupling, rolling

    def rolling_spin_gain(self, radius):
        """(dω_a/dJr, dω_b/dJr): each body's change of spin per unit impulse Jr of the rolling
        resistance's force, in rad s^-1 per N s (∓R*/I, R* = `radius` in m); 0 for a wall."""
        gain_a, gain_b = self.spin_gain()
        b = 0.0 if self.radius_b is None else radius * gain_b / self.radius_b
        return -radius * gain_a / self.radius_a, b

    def slip_factor(self, mass):
        """χ = 1 + m*·(R_a²/I_a + R_b²/I_b): how much faster the contact point's slip changes than
        the centres' relative tangential velocity, for the effective mass m* = `mass` (kg);
        dimensionless (7/2 for any two solid spheres, or a sphere on a wall)."""
        inverse = 1.0 / self.mass_a if self.mass_b is None else 1.0 / self.mass_a + 1.0 / self.mass_b
        return 1.0 + mass * inverse / SOLID_SPHERE_INERTIA


Bodies.__init__.__doc__ = """**Arguments:**

- `radius_a`, `mass_a`: body a's radius (m) and mass (kg).
- `radius_b`, `mass_b`: body b's, or both None (the default) for a fixed wall.

Usually built with [`Bodies.spheres`][] or [`Bodies.wall`][].
"""
