"""Contact geometry: the effective mass, radius and modulus of a sphere/sphere or sphere/wall pair."""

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
