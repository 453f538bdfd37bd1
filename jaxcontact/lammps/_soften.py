"""Softened stiffness that keeps the restitution: a model's damping re-calibrated at a lower
Young's modulus, so that the restitution curve e(v0) the user calibrated survives the softening
DEM users apply to afford a longer time step."""

import math

import equinox as eqx
import numpy as np

from .._collide import collide
from .._inference.calibrate import calibrate, starting_model
from .._physics.contact import Contact
from .._physics.materials import Material
from .._physics.models import AbstractForceModel, LinearSpringDashpot, PowerLaw

TOLERANCE = 1e-3
"""The largest change of e over the velocity range that softening may cause (dimensionless)."""
FIT_POINTS = 16  # (the size `jaxcontact warmup` compiles the fits for)
CHECK_POINTS = 97


class SofteningRefused(ValueError):
    """No damping of the model's form keeps e(v0) within the tolerance at the softened modulus, or
    the model's stiffness does not come from Young's modulus; the message says which, with figures."""


class Softening(eqx.Module):
    """A model re-calibrated at a softened Young's modulus, and what the softening changed.

    - `model`: the re-calibrated model (its damping, and index n where it has one, refitted at the
        softened contact), SI units.
    - `original`: the model as calibrated, at the true modulus.
    - `contact`, `original_contact`: the softened and the true [`Contact`][jaxcontact.Contact].
    - `youngs_modulus`: the softened E, in Pa (every material's, spheres and wall).
    - `velocities`: the impact velocities (m/s) at which e was compared, spanning the range asked.
    - `restitution`, `softened_restitution`: e of `original` at the true contact and of `model` at
        the softened one, at `velocities` (`restitution_no_attraction` where `limit_damping`).
    - `max_change`: max |Δe| over `velocities`.
    - `contact_time_ratio`: the softened contact's duration over the true one's, at the highest
        velocity (the factor by which the time step can grow).
    - `max_overlap`: the softened max overlap over R*, at the highest velocity (Hertz's law
        assumes it small).
    """

    model: AbstractForceModel
    original: AbstractForceModel
    contact: Contact
    original_contact: Contact
    youngs_modulus: float
    velocities: np.ndarray
    restitution: np.ndarray
    softened_restitution: np.ndarray
    max_change: float
    contact_time_ratio: float
    max_overlap: float

    def comment(self) -> str:
        """One line for the LAMMPS commands: what was softened and what was kept."""
        lo, hi = float(self.velocities[0]), float(self.velocities[-1])
        e_true, e_soft = (float(c.modulus) for c in (self.original_contact, self.contact))
        return (
            f"softened: E = {self.youngs_modulus:.4g} Pa for every material (E* {e_true:.4g} -> "
            f"{e_soft:.4g} Pa), damping re-calibrated ({_parameters(self.original)} -> "
            f"{_parameters(self.model)}); kept: e(v0) over {lo:g}-{hi:g} m/s within "
            f"{self.max_change:.2g}; contact time x{self.contact_time_ratio:.3g}, max overlap "
            f"{100 * self.max_overlap:.3g}% of R* at {hi:g} m/s"
        )


def _parameters(model) -> str:
    names = [n for n in ("mu", "n", "damping") if hasattr(model, n)]
    return ", ".join(f"{n} {float(np.asarray(getattr(model, n))):.6g}" for n in names)


def softened(material: Material, youngs_modulus: float) -> Material:
    """`material` with Young's modulus `youngs_modulus` (Pa); everything else kept."""
    return eqx.tree_at(lambda m: m.youngs_modulus, material, float(youngs_modulus))


def _check(model, youngs_modulus, velocity_range):
    own_stiffness = isinstance(model, PowerLaw) and model.stiffness_ is not None
    if isinstance(model, LinearSpringDashpot) or own_stiffness:
        raise SofteningRefused(
            f"{type(model).__name__}'s stiffness K is its own parameter, not Hertz's 4/3 E* sqrt(R*): "
            "softening Young's modulus does not change it (change K instead)"
        )
    number = isinstance(youngs_modulus, (int, float)) and not isinstance(youngs_modulus, bool)
    if not (number and math.isfinite(youngs_modulus) and youngs_modulus > 0):
        raise ValueError(f"`youngs_modulus` must be a finite number > 0 (Pa), got {youngs_modulus!r}")
    try:
        lo, hi = (float(v) for v in velocity_range)
    except (TypeError, ValueError):
        raise ValueError(
            f"`velocity_range` must be (lowest, highest) impact velocity in m/s, got {velocity_range!r}"
        ) from None
    if not (0 < lo < hi and math.isfinite(hi)):
        raise ValueError(f"`velocity_range` must satisfy 0 < lowest < highest (m/s), got {velocity_range!r}")
    return lo, hi


def soften(
    model: AbstractForceModel,
    contact: Contact,
    softened_contact: Contact,
    velocity_range: tuple[float, float],
    *,
    youngs_modulus: float,
    limit_damping: bool = False,
    tolerance: float = TOLERANCE,
) -> Softening:
    """Re-calibrate `model`'s damping at a softened contact so that its restitution curve is kept.

    The target is the model's own curve: e(v0) of `model` at `contact`, at 16 velocities spread
    evenly in log v0 over `velocity_range`; [`calibrate`][jaxcontact.calibrate] then fits the
    model's free parameters (C, and n for the non-Newtonian dashpot) at `softened_contact`, starting
    from [`starting_model`][jaxcontact.starting_model]. The result is checked at 97 velocities.

    For the Hertz-based models the restitution depends on v0 only through one dimensionless group
    Λ, in which E* enters as a constant factor; rescaling C keeps Λ, hence e, at every velocity, so
    the change measured is the solver's error (about 1e-8). The check is made all the same, and
    a change above `tolerance` is refused.

    **Arguments:**

    - `model`: one calibrated model (SI units) whose stiffness is Hertz's 4/3·E*·√R*.
    - `contact`, `softened_contact`: the true and the softened [`Contact`][jaxcontact.Contact]s
        (same m* and R*, E* from the softened materials).
    - `velocity_range`: (lowest, highest) impact velocity to keep e over, m/s: the data's range.
    - `youngs_modulus`: the softened E, in Pa (for the report).
    - `limit_damping`: compare `restitution_no_attraction` (LAMMPS's restitution under
        `limit_damping`) as well as `restitution`.
    - `tolerance`: the largest |Δe| accepted (default 1e-3).

    **Returns:**

    A [`Softening`][jaxcontact.lammps.Softening].

    **Raises:** `SofteningRefused` (a `ValueError`) where the model's stiffness is not E's or the
    change exceeds `tolerance`, saying which and by how much; `ValueError` for bad arguments.
    """
    lo, hi = _check(model, youngs_modulus, velocity_range)
    fit_v = np.geomspace(lo, hi, FIT_POINTS)
    check_v = np.geomspace(lo, hi, CHECK_POINTS)
    fields = ("restitution", "restitution_no_attraction") if limit_damping else ("restitution",)
    before = collide(model, contact, check_v)
    if float(np.asarray(model.damping_coefficient(contact))) == 0.0:
        new = model  # no damping: e = 1 whatever the stiffness
    else:
        target = np.asarray(collide(model, contact, fit_v).restitution)
        start = starting_model(type(model), softened_contact, fit_v, target)
        fit = calibrate(start, softened_contact, fit_v, target)
        if not bool(fit.converged):
            raise SofteningRefused(
                f"re-calibrating {type(model).__name__} at E = {youngs_modulus:.4g} Pa did not converge "
                f"({fit.reason}): no damping of the model's form was found that keeps e(v0)"
            )
        new = fit.model
    after = collide(new, softened_contact, check_v)
    e_before = np.stack([np.asarray(getattr(before, f)) for f in fields])
    e_after = np.stack([np.asarray(getattr(after, f)) for f in fields])
    change = float(np.max(np.abs(e_after - e_before)))
    if not change <= tolerance:
        worst = int(np.argmax(np.max(np.abs(e_after - e_before), axis=0)))
        raise SofteningRefused(
            f"at E = {youngs_modulus:.4g} Pa no damping of {type(model).__name__}'s form keeps e(v0) "
            f"over {lo:g}-{hi:g} m/s within {tolerance:g}: the best re-calibration changes it by "
            f"{change:.3g} (at v0 = {check_v[worst]:.4g} m/s)"
        )
    return Softening(
        model=new,
        original=model,
        contact=softened_contact,
        original_contact=contact,
        youngs_modulus=float(youngs_modulus),
        velocities=check_v,
        restitution=e_before[0],
        softened_restitution=e_after[0],
        max_change=change,
        contact_time_ratio=float(np.asarray(after.contact_time)[-1] / np.asarray(before.contact_time)[-1]),
        max_overlap=float(np.asarray(after.max_overlap)[-1] / np.asarray(softened_contact.radius)),
    )
