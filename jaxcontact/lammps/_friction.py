"""Friction for the LAMMPS export: the keywords of a [`Friction`][jaxcontact.Friction] that
LAMMPS's granular styles and the plugin both read."""

from .._physics.friction import Friction, mindlin_stiffness
from .._physics.materials import Material

# The tangential models the plugin (jc_friction.h) implements; LAMMPS's own granular styles take
# every one of `TANGENTIAL`.
PLUGIN_TANGENTIAL = ("mindlin", "linear_history")


def friction_words(friction: Friction, a: Material, b: Material) -> str:
    """The keywords `tangential ... [rolling sds ...]` for a contact of materials `a` and `b`
    (the second may be a wall), read alike by `pair_style granular`, `fix wall/gran` and the
    plugin (the stiffness from the materials where `friction.stiffness` is `None`)."""
    kt = mindlin_stiffness(a, b) if friction.stiffness is None else float(friction.stiffness)
    words = f"tangential {friction.tangential} {kt!r} {float(friction.damping)!r} {float(friction.mu)!r}"
    if friction.rolling_mu is not None:
        words += (
            f" rolling sds {float(friction.rolling_stiffness)!r} {float(friction.rolling_damping)!r}"
            f" {float(friction.rolling_mu)!r}"
        )
    return words


def check_plugin_friction(friction: Friction | None) -> None:
    """Raise `ValueError` for a tangential model the plugin does not implement."""
    if friction is not None and friction.tangential not in PLUGIN_TANGENTIAL:
        raise ValueError(
            f"the jaxcontact plugin's friction is {' or '.join(PLUGIN_TANGENTIAL)}, not "
            f"{friction.tangential!r} (LAMMPS's own granular styles, for the models they cover, take it)"
        )
