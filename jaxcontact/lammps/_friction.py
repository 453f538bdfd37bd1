"""Friction for the LAMMPS export: a tangential spring with Coulomb's limit and rolling
resistance, in the words LAMMPS's granular styles and the plugin both read."""

import dataclasses

from .._physics.materials import Material
from .._util.validation import check_positive

TANGENTIAL = ("mindlin", "linear_history")


def mindlin_stiffness(a: Material, b: Material) -> float:
    """Mindlin's tangential stiffness coefficient 8·G* in Pa, with
    1/G* = (2 − ν_a)/G_a + (2 − ν_b)/G_b and G = E/(2(1 + ν)) (LAMMPS's `mindlin NULL` for two
    materials): the tangential stiffness of a contact is 8·G*·a, a = √(R*·δ) its radius (m)."""
    shear = [float(m.youngs_modulus) / (2.0 * (1.0 + float(m.poisson_ratio))) for m in (a, b)]
    inverse = sum((2.0 - float(m.poisson_ratio)) / g for m, g in zip((a, b), shear, strict=True))
    return 8.0 / inverse


@dataclasses.dataclass(frozen=True)
class Friction:
    """Sliding friction and rolling resistance beside the normal force, as LAMMPS models them.

    The tangential force is a spring on the tangential displacement since first touch, with a
    dashpot, limited by Coulomb's law |Ft| ≤ μ·|Fn|; the rolling resistance (LAMMPS's `sds`) is a
    spring and dashpot on the rolling displacement, limited to μr·|Fn|, with the torque R*·n×Fr.
    On the plugin's route |Fn| is the whole power-law normal force (spring and dashpot), as in
    LAMMPS's own granular styles. The tangential dashpot is `damping` times the normal one: for a
    linear dashpot (γ = 1) LAMMPS's `xt`; the plugin applies the normal dashpot's law to the
    sliding velocity, xt·C·δ^β·|vt|^γ.

    **Arguments:**

    - `mu`: the sliding friction coefficient μ (dimensionless, ≥ 0).
    - `tangential`: `"mindlin"` (stiffness `stiffness`·a, a = √(R*·δ) the Hertz contact radius;
        default) or `"linear_history"` (constant stiffness).
    - `stiffness`: for `"mindlin"` the coefficient in Pa (8·G*; default `None`: from the two
        materials, [`mindlin_stiffness`][jaxcontact.lammps.mindlin_stiffness]); for
        `"linear_history"` the spring in N/m (required).
    - `damping`: the tangential damping ratio xt (dimensionless, ≥ 0; default 0).
    - `rolling_mu`: the rolling friction coefficient μr (dimensionless; default `None`: no
        rolling resistance).
    - `rolling_stiffness`: the rolling spring kr, N/m (needed with `rolling_mu`).
    - `rolling_damping`: the rolling dashpot γr, N·s/m (default 0).
    """

    mu: float
    tangential: str = "mindlin"
    stiffness: float | None = None
    damping: float = 0.0
    rolling_mu: float | None = None
    rolling_stiffness: float | None = None
    rolling_damping: float = 0.0

    def __post_init__(self):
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

    def words(self, a: Material, b: Material) -> str:
        """The keywords `tangential ... [rolling sds ...]` for a contact of materials `a` and `b`
        (the second may be a wall), read alike by `pair_style granular`, `fix wall/gran` and the
        plugin."""
        kt = mindlin_stiffness(a, b) if self.stiffness is None else float(self.stiffness)
        words = f"tangential {self.tangential} {kt!r} {float(self.damping)!r} {float(self.mu)!r}"
        if self.rolling_mu is not None:
            words += (
                f" rolling sds {float(self.rolling_stiffness)!r} {float(self.rolling_damping)!r}"
                f" {float(self.rolling_mu)!r}"
            )
        return words

    def describe(self) -> str:
        """One line for a comment: what acts beside the normal force."""
        text = f"{self.tangential} friction mu = {float(self.mu):g}"
        if self.rolling_mu is not None:
            text += f", rolling resistance mu_r = {float(self.rolling_mu):g}"
        return text
