"""Friction: the tangential force beside the normal one (a spring on the tangential displacement
since first touch, a dashpot, Coulomb's limit) and rolling resistance, as LAMMPS's granular
styles model them. The force law of [`collide_oblique`][jaxcontact.collide_oblique], and what
[`jaxcontact.lammps`][] exports."""

import equinox as eqx
from jaxtyping import ArrayLike

from .._util.validation import check_positive
from .materials import Material

# LAMMPS's tangential models with history, by their keywords. The four Mindlin variants differ in
# what the history holds (the displacement, or the force by increments: `/force`) and in whether
# it is scaled with the contact radius as the contact unloads (`_rescale`, Thornton's consistent
# unloading); see docs/oblique.md.
TANGENTIAL = ("mindlin", "mindlin/force", "mindlin_rescale", "mindlin_rescale/force", "linear_history")


def mindlin_stiffness(a: Material, b: Material) -> float:
    """Mindlin's tangential stiffness coefficient 8·G* in Pa, with
    1/G* = (2 − ν_a)/G_a + (2 − ν_b)/G_b and G = E/(2(1 + ν)) (LAMMPS's `mindlin NULL` for two
    materials): the tangential stiffness of a contact is 8·G*·a, a = √(R*·δ) its radius (m)."""
    shear = [float(m.youngs_modulus) / (2.0 * (1.0 + float(m.poisson_ratio))) for m in (a, b)]
    inverse = sum((2.0 - float(m.poisson_ratio)) / g for m, g in zip((a, b), shear, strict=True))
    return 8.0 / inverse


class Friction(eqx.Module):
    """Sliding friction and rolling resistance beside the normal force, as LAMMPS models them.

    The tangential force is a spring on the tangential displacement of the contact point since
    first touch, with a dashpot, limited by Coulomb's law |Ft| ≤ μ·|Fn|, Fn the whole normal force
    (spring and dashpot), as in LAMMPS's granular styles; where the limit is reached the contact
    slips and the spring keeps the force that carries the limit. The dashpot is `damping` times
    the normal one's law applied to the slip velocity vs: xt·C·δ^β·sign(vs)|vs|^γ (for a linear
    dashpot, γ = 1, LAMMPS's `xt`). The rolling resistance (LAMMPS's `sds`) is a spring and
    dashpot on the rolling displacement, Fr = −kr·ξr − γr·vr with vr = R*·(ω_b − ω_a), limited
    to μr·|Fn| in the same way, with the torque R*·n×Fr; [`collide_oblique`][jaxcontact.collide_oblique]
    simulates it and the LAMMPS export writes it (docs/oblique.md).

    A PyTree: `jax.grad` and `jax.vmap` work over `mu`, `stiffness`, `damping` and the rolling
    resistance's three.

    **Arguments:**

    - `mu`: the sliding friction coefficient μ (dimensionless, ≥ 0).
    - `tangential`: the tangential spring, one of `TANGENTIAL`: `"mindlin"` (default; stiffness
        `stiffness`·a, a = √(R*·δ) the Hertz contact radius, on the displacement),
        `"mindlin/force"` (the same stiffness on the force, incremented), `"mindlin_rescale"` and
        `"mindlin_rescale/force"` (the same, the history scaled with a as the contact unloads),
        or `"linear_history"` (constant stiffness).
    - `stiffness`: for the Mindlin variants the coefficient in Pa (8·G*; default `None`: from the
        two materials, [`mindlin_stiffness`][jaxcontact.mindlin_stiffness], which the LAMMPS
        export knows and `collide_oblique` does not: give it there); for `"linear_history"` the
        spring in N/m (required).
    - `damping`: the tangential damping ratio xt (dimensionless, ≥ 0; default 0).
    - `rolling_mu`: the rolling friction coefficient μr (dimensionless; default `None`: no
        rolling resistance).
    - `rolling_stiffness`: the rolling spring kr, N/m (needed with `rolling_mu`).
    - `rolling_damping`: the rolling dashpot γr, N·s/m (default 0).
    """

    mu: ArrayLike
    tangential: str = eqx.field(default="mindlin", static=True)
    stiffness: ArrayLike | None = None
    damping: ArrayLike = 0.0
    rolling_mu: ArrayLike | None = None
    rolling_stiffness: ArrayLike | None = None
    rolling_damping: ArrayLike = 0.0

    def __check_init__(self):
        check_positive("mu", self.mu, allow_zero=True)
        check_positive("damping", self.damping, allow_zero=True)
        if self.tangential not in TANGENTIAL:
            raise ValueError(f"`tangential` must be one of {', '.join(TANGENTIAL)}, got {self.tangential!r}")
        if self.stiffness is not None:
            check_positive("stiffness", self.stiffness)
        elif self.tangential == "linear_history":
            raise ValueError("`tangential='linear_history'` needs `stiffness`, the spring in N/m")
        if self.rolling_mu is not None:
            check_positive("rolling_mu", self.rolling_mu, allow_zero=True)
            if self.rolling_stiffness is None:
                raise ValueError("rolling resistance (`rolling_mu`) needs `rolling_stiffness`, N/m")
            check_positive("rolling_stiffness", self.rolling_stiffness)
            check_positive("rolling_damping", self.rolling_damping, allow_zero=True)
        elif self.rolling_stiffness is not None:
            raise ValueError("`rolling_stiffness` is only used with `rolling_mu`")

    @property
    def mindlin(self) -> bool:
        """Whether the stiffness scales with the contact radius (the Mindlin variants)."""
        return self.tangential != "linear_history"

    def describe(self) -> str:
        """One line for a comment: what acts beside the normal force."""
        text = f"{self.tangential} friction mu = {float(self.mu):g}"
        if self.rolling_mu is not None:
            text += f", rolling resistance mu_r = {float(self.rolling_mu):g}"
        return text
