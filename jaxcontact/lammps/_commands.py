"""The LAMMPS commands that reproduce a jaxcontact force model: `pair_style granular` or
`fix wall/gran` with explicit coefficients where a built-in style has the model's form, else the
plugin's `jc/powerlaw` pair style and `jc/wall/powerlaw` fix. Everything in SI units (`units si`)."""

import dataclasses
import math
import os

import numpy as np

from .._physics.contact import Contact
from .._physics.friction import Friction
from .._physics.materials import Material
from .._physics.models import AbstractForceModel, PowerLaw
from .._util.validation import is_concrete
from ._friction import check_plugin_friction, friction_words
from ._plugin import plugin_path
from ._soften import soften, softened

PLANES = ("xplane", "yplane", "zplane")
FRICTIONLESS = "tangential linear_nohistory 0 0"
# (α, β, γ) -> (normal model, damping model) of pair_style granular, for the models whose K and C
# the built-in styles take explicitly (Hertz-based ones only with Hertz's K = 4/3·E*·√R*).
BUILTIN = {
    (1.0, 0.0, 1.0): ("hooke", "velocity"),
    (1.5, 0.0, 1.0): ("hertz", "velocity"),
    (1.5, 0.5, 1.0): ("hertz", "viscoelastic"),
}


@dataclasses.dataclass(frozen=True)
class Route:
    """One contact (a type pair, or a sphere and a wall) in LAMMPS's terms."""

    plugin: bool
    """Whether it needs the jaxcontact plugin (`jc/powerlaw`, `jc/wall/powerlaw`)."""
    words: str
    """The coefficients as LAMMPS reads them: `hertz k damp damping viscoelastic tangential ...`
    for `pair_style granular` / `fix wall/gran granular`, or `K alpha C beta gamma` for the plugin."""
    note: str
    """How they were computed, for a comment line."""


def number(value) -> str:
    """A float as LAMMPS reads it, to the last bit (`repr`)."""
    return repr(float(value))


def scalar(name: str, value) -> float:
    """`value` as one concrete finite float, or `ValueError` (one line)."""
    if not is_concrete(value):
        raise ValueError(f"`{name}` is traced (under jit/vmap/grad); LAMMPS takes concrete numbers")
    arr = np.asarray(value, dtype=float)
    if arr.size != 1:
        raise ValueError(
            f"`{name}` holds {arr.size} values (shape {arr.shape}); LAMMPS takes one model: index it"
        )
    x = float(arr.reshape(()))
    if not math.isfinite(x):
        raise ValueError(f"`{name}` must be finite, got {x!r}")
    return x


def power_law(model: AbstractForceModel, contact: Contact) -> tuple[float, float, float, float, float]:
    """(K, α, C, β, γ) of `model` for `contact` as Python floats (K in N m^-α, C in
    N m^-β (m/s)^-γ), checked against what the plugin supports: α > 0, β ≥ 0, γ > 0, K > 0,
    C ≥ 0, all finite. `ValueError` (one line) otherwise."""
    alpha, beta, gamma = (
        scalar(f"model exponent {n}", x) for n, x in zip("αβγ", model.exponents(), strict=True)
    )
    k = scalar("model stiffness K", model.stiffness(contact))
    c = scalar("model damping C", model.damping_coefficient(contact))
    if not (alpha > 0 and beta >= 0 and gamma > 0):
        raise ValueError(
            f"the LAMMPS plugin supports exponents α > 0, β ≥ 0, γ > 0; {type(model).__name__} has "
            f"α={alpha!r}, β={beta!r}, γ={gamma!r}"
        )
    if not (k > 0 and c >= 0):
        raise ValueError(f"LAMMPS needs K > 0 and C ≥ 0; {type(model).__name__} has K={k!r}, C={c!r}")
    return k, alpha, c, beta, gamma


def route(model, contact: Contact, limit_damping: bool, friction: str = "") -> Route:
    """How `model` at `contact` is expressed in LAMMPS (see the table in the docs):

    - α, β, γ = 1, 0, 1 (linear spring-dashpot): `hooke k damp damping velocity`, k = K (N/m),
      damp = C (N s/m); LAMMPS's force is k·δ + damp·v.
    - 3/2, 0, 1 with Hertz's K (Hertz, Lee-Herrmann): `hertz k damp damping velocity`,
      k = 4/3·E* (Pa), damp = C (N s/m); LAMMPS's Hertz force is k·a·δ with a = √(R*·δ), so
      k·√R* = K.
    - 3/2, 1/2, 1 with Hertz's K (Kuwabara-Kono): `hertz k η0 damping viscoelastic`,
      η0 = C/(m*·√R*) (1/(m s)); LAMMPS's viscoelastic damping is η0·m*·a·v = C·δ^{1/2}·v.
    - anything else, and every `PowerLaw`: the plugin. With Hertz's spring (the non-Newtonian
      dashpot, Tsuji, a `PowerLaw` without its own K) as `hertz E* C β γ`, from which the plugin
      computes K = 4/3·E*·√R* for each contact's own radii; otherwise `K α C β γ` as they are.

    Each followed by the `friction` keywords (`tangential ... rolling ...`, see
    [`Friction`][jaxcontact.Friction]; where empty, the built-in route's frictionless
    `tangential linear_nohistory 0 0`), and `limit_damping` when asked for.
    """
    if not isinstance(model, AbstractForceModel):
        raise ValueError(f"`model` must be a jaxcontact force model, got {type(model).__name__}")
    k, alpha, c, beta, gamma = power_law(model, contact)
    modulus, radius, mass = (scalar(n, getattr(contact, n)) for n in ("modulus", "radius", "mass"))
    hertz_k = 4.0 / 3.0 * modulus
    builtin = None if isinstance(model, PowerLaw) else BUILTIN.get((alpha, beta, gamma))
    if builtin is not None and builtin[0] == "hertz" and not math.isclose(k, hertz_k * math.sqrt(radius)):
        builtin = None  # a Hertz-like spring that is not Hertz's
    limit = " limit_damping" if limit_damping else ""
    if builtin is None:
        tail = (f" {friction}" if friction else "") + limit
        damping = f"C = {c:.6g} N m^-{beta:g} (m/s)^-{gamma:g}"
        own = isinstance(model, PowerLaw) and model.stiffness_ is not None
        if not own and alpha == 1.5 and math.isclose(k, hertz_k * math.sqrt(radius)):
            # Hertz's K of each contact from its own radii: spheres of any size share a type.
            return Route(
                True,
                f"hertz {number(modulus)} {number(c)} {number(beta)} {number(gamma)}{tail}",
                f"K = 4/3 E* sqrt(R*) per contact, E* = {modulus:.6g} Pa (K = {k:.6g} N m^-1.5 at "
                f"these radii), {damping}",
            )
        return Route(
            True,
            f"{number(k)} {number(alpha)} {number(c)} {number(beta)} {number(gamma)}{tail}",
            f"K = {k:.6g} N m^-{alpha:g}, {damping}",
        )
    normal, damping = builtin
    if normal == "hooke":
        spring, damp, note = k, c, f"k = K = {k:.6g} N/m, damp = C = {c:.6g} N s/m"
    elif damping == "velocity":
        spring, damp = hertz_k, c
        note = f"k = 4/3 E* = {hertz_k:.6g} Pa, damp = C = {c:.6g} N s/m"
    else:
        spring, damp = hertz_k, c / (mass * math.sqrt(radius))
        note = f"k = 4/3 E* = {hertz_k:.6g} Pa, damp = C/(m* sqrt(R*)) = {damp:.6g} 1/(m s)"
    words = f"{normal} {number(spring)} {number(damp)} damping {damping} {friction or FRICTIONLESS}{limit}"
    return Route(False, words, note)


def _material(name: str, value) -> Material:
    if not isinstance(value, Material):
        raise ValueError(f"`{name}` must be a jaxcontact.Material, got {type(value).__name__}")
    for field in ("youngs_modulus", "poisson_ratio", "density", "radius"):
        scalar(f"{name}.{field}", getattr(value, field))
    return value


def _label(material: Material) -> str:
    radius, density = scalar("radius", material.radius), scalar("density", material.density)
    return f"{material.name or 'sphere'} (R = {radius:g} m, rho = {density:g} kg/m^3)"


def _pairs(sphere_a: Material, sphere_b: Material | None, ta: int, tb: int):
    """(type i, type j, contact, its two materials) of every type pair: `* *` for one material."""
    if sphere_b is None:
        return [("*", "*", Contact.sphere_sphere(sphere_a, sphere_a), (sphere_a, sphere_a))]
    return [
        (ta, ta, Contact.sphere_sphere(sphere_a, sphere_a), (sphere_a, sphere_a)),
        (tb, tb, Contact.sphere_sphere(sphere_b, sphere_b), (sphere_b, sphere_b)),
        (min(ta, tb), max(ta, tb), Contact.sphere_sphere(sphere_a, sphere_b), (sphere_a, sphere_b)),
    ]


def _softener(model, youngs_modulus, velocity_range, limit_damping, wall: bool = False):
    """(contact, its two materials) ↦ its `Softening` at `youngs_modulus` (every material's E), or
    ↦ `None` where no softening is asked for. `wall`: the second material is a wall."""
    if youngs_modulus is None:
        if velocity_range is not None:
            raise ValueError("`velocity_range` is only used with `youngs_modulus` (softening)")
        return lambda contact, materials: None
    if velocity_range is None:
        raise ValueError(
            "softening needs `velocity_range`: the (lowest, highest) impact velocity, m/s, over which "
            "to keep e(v0) (the calibration data's range)"
        )
    modulus = scalar("youngs_modulus", youngs_modulus)

    def one(contact: Contact, materials):
        a, b = (softened(m, modulus) for m in materials)
        return soften(
            model,
            contact,
            Contact.sphere_wall(a, b) if wall else Contact.sphere_sphere(a, b),
            velocity_range,
            youngs_modulus=modulus,
            limit_damping=limit_damping,
        )

    return one


def _friction(friction) -> Friction | None:
    if friction is not None and not isinstance(friction, Friction):
        raise ValueError(f"`friction` must be a jaxcontact.Friction or None, got {type(friction).__name__}")
    return friction


def _friction_words(friction: Friction | None, materials, youngs_modulus) -> str:
    """The friction keywords of a contact of `materials` (softened to `youngs_modulus` if given)."""
    if friction is None:
        return ""
    if youngs_modulus is not None:
        materials = [softened(m, scalar("youngs_modulus", youngs_modulus)) for m in materials]
    return friction_words(friction, *materials)


def _kind(friction: Friction | None) -> str:
    return "frictionless normal contact" if friction is None else f"normal contact with {friction.describe()}"


def _plugin_line(plugin) -> str:
    path = plugin_path() if plugin is None else os.fspath(plugin)
    return f"plugin load {path}"


def pair_commands(
    model: AbstractForceModel,
    sphere_a: Material,
    sphere_b: Material | None = None,
    *,
    limit_damping: bool = False,
    types: tuple[int, int] = (1, 2),
    plugin: str | os.PathLike | None = None,
    youngs_modulus: float | None = None,
    velocity_range: tuple[float, float] | None = None,
    friction: Friction | None = None,
) -> str:
    """The LAMMPS commands under which spheres collide as [`collide`][jaxcontact.collide] says.

    Spheres of type 1 (material `sphere_a`) and type 2 (`sphere_b`) then collide head-on as
    `jc.collide(model, jc.Contact.sphere_sphere(sphere_a, sphere_b), v0)` does, and two spheres of
    type 1 as `Contact.sphere_sphere(sphere_a, sphere_a)` (likewise for type 2). Linear
    spring-dashpot, Hertz, Lee-Herrmann and Kuwabara-Kono models go through `pair_style granular`
    with explicit coefficients; Tsuji, the non-Newtonian dashpot, `PowerLaw` and any other model
    through the jaxcontact plugin's `pair_style jc/powerlaw` (see
    [`plugin_path`][jaxcontact.lammps.plugin_path]), never through LAMMPS's restitution-based
    inputs. The contact is frictionless (`tangential linear_nohistory 0 0` on the built-in route;
    no tangential force in the plugin) unless `friction` is given.

    Polydisperse beds: on the plugin's route, Hertz's K = 4/3·E*·√R* is computed by the plugin
    for each contact's own radii and C is constant, as in jaxcontact's models, so spheres of any
    size share a type. On the built-in route LAMMPS scales Hertz's spring the same way
    (k·√(R*δ)·δ), but Kuwabara-Kono's η0 is computed for the materials' radii and masses and
    LAMMPS scales the damping as η0·m*·√(R*δ)·v, which for other sizes is not jaxcontact's
    constant C: give such spheres their own type.

    **Arguments:**

    - `model`: one force model with concrete parameters in SI units (not a batch).
    - `sphere_a`, `sphere_b`: the [`Material`][jaxcontact.Material]s of the two types (E in Pa,
        ρ in kg/m³, R in m). Without `sphere_b` every type is `sphere_a` (`pair_coeff * *`).
    - `limit_damping`: clip the normal force at 0 where it would attract (LAMMPS's
        `limit_damping`). LAMMPS's restitution is then jaxcontact's `restitution_no_attraction`;
        without it, `restitution`.
    - `types`: the two atom types (default 1 and 2).
    - `plugin`: the plugin library to name in `plugin load` (default:
        [`plugin_path`][jaxcontact.lammps.plugin_path]`()`, built on first use). Only used by
        plugin routes.
    - `youngs_modulus`: a softened Young's modulus E (Pa) for every material, to afford a longer
        time step. The damping is then re-calibrated at the softened contacts, each pair on its
        own, so that e(v0) over `velocity_range` is kept (see
        [`soften`][jaxcontact.lammps.soften]); a comment line per pair says what was softened and
        what was kept. `None` (default): the materials' own moduli.
    - `velocity_range`: (lowest, highest) impact velocity in m/s over which softening keeps e:
        the calibration data's range. Needed with `youngs_modulus`.
    - `friction`: a [`Friction`][jaxcontact.Friction] (sliding friction, a tangential
        spring, rolling resistance) for every pair; Mindlin's stiffness, where not given, from
        each pair's two (softened) materials. `None` (default): frictionless.

    **Returns:**

    The commands, one per line, with `#` comments saying what was converted how: `comm_modify
    vel yes` (both styles need the ghost atoms' velocities), `newton off on` where the plugin
    keeps friction histories (each rank its own atoms'), `plugin load` where needed,
    `pair_style` and the `pair_coeff` lines. Use them under `units si` with `atom_style sphere`,
    after `create_box`, e.g. through `include`.

    **Raises:** `ValueError` (one line) for a batched or traced model, exponents outside α > 0,
    β ≥ 0, γ > 0, or a non-material; `SofteningRefused` (a `ValueError`) where softening cannot
    keep e within 1e-3; `LammpsNotInstalled` (an `ImportError`) when the plugin is needed and
    LAMMPS is not installed.
    """
    sphere_a = _material("sphere_a", sphere_a)
    one = sphere_b is None
    sphere_b = sphere_a if one else _material("sphere_b", sphere_b)
    ta, tb = types
    if one:
        lines = [f"# every atom type: {_label(sphere_a)}"]
    else:
        if not (isinstance(ta, int) and isinstance(tb, int) and ta > 0 and tb > 0 and ta != tb):
            raise ValueError(f"`types` must be two different positive integers, got {types!r}")
        lines = [f"# type {ta}: {_label(sphere_a)}; type {tb}: {_label(sphere_b)}"]
    friction = _friction(friction)
    pairs = _pairs(sphere_a, None if one else sphere_b, ta, tb)
    soft = _softener(model, youngs_modulus, velocity_range, limit_damping)
    softenings = [soft(contact, materials) for *_, contact, materials in pairs]
    routes = [
        (
            i,
            j,
            route(
                model if f is None else f.model,
                contact if f is None else f.contact,
                limit_damping,
                _friction_words(friction, materials, youngs_modulus),
            ),
        )
        for (i, j, contact, materials), f in zip(pairs, softenings, strict=True)
    ]
    uses_plugin = routes[0][2].plugin
    if uses_plugin:
        check_plugin_friction(friction)
    lines.insert(0, f"# jaxcontact {type(model).__name__}, units si, {_kind(friction)}")
    lines += [f"#   {i} {j} {f.comment()}" for (i, j, *_), f in zip(pairs, softenings, strict=True) if f]
    lines.append("comm_modify vel yes  # contact forces need the ghost atoms' velocities")
    if uses_plugin and friction is not None:
        lines.append("newton off on  # jc/powerlaw's friction: each rank keeps its own atoms' histories")
    if uses_plugin:
        lines += [_plugin_line(plugin), "pair_style jc/powerlaw"]
    else:
        lines.append("pair_style granular")
    for i, j, r in routes:
        lines += [f"#   {i} {j}: {r.note}", f"pair_coeff {i} {j} {r.words}"]
    return "\n".join(lines) + "\n"


def wall_commands(
    model: AbstractForceModel,
    sphere: Material,
    wall: Material,
    *,
    plane: str = "zplane",
    lo: float | None = 0.0,
    hi: float | None = None,
    limit_damping: bool = False,
    group: str = "all",
    fix_id: str = "jc_wall",
    plugin: str | os.PathLike | None = None,
    youngs_modulus: float | None = None,
    velocity_range: tuple[float, float] | None = None,
    friction: Friction | None = None,
    region: str | None = None,
) -> str:
    """The LAMMPS fix of a wall against which spheres collide as [`collide`][jaxcontact.collide] says.

    A sphere of material `sphere` then hits the wall as `jc.collide(model,
    jc.Contact.sphere_wall(sphere, wall), v0)` does. Built-in routes use `fix wall/gran
    granular` with explicit coefficients, so the wall's own E and ν enter E* (LAMMPS's
    `hertz/material` would treat the wall as the sphere's material); the others the plugin's
    `fix jc/wall/powerlaw`. K and C are computed for the sphere's radius and mass (see
    [`pair_commands`][jaxcontact.lammps.pair_commands]). With `region`, the walls are a LAMMPS
    region's surface (a hopper, a funnel: `fix wall/gran/region granular` or the plugin's
    `fix jc/wall/region`) instead of flat planes.

    **Arguments:**

    - `model`: one force model with concrete parameters in SI units.
    - `sphere`, `wall`: the [`Material`][jaxcontact.Material]s (only the wall's E and ν are used).
    - `plane`: `"xplane"`, `"yplane"` or `"zplane"`: the axis the wall is normal to.
    - `lo`, `hi`: the positions (m) of a lower and an upper wall on that axis; `None` for none.
        Default: one wall at 0, below the spheres.
    - `limit_damping`: clip the force at 0 where it would attract, as in
        [`pair_commands`][jaxcontact.lammps.pair_commands].
    - `group`, `fix_id`: the fix's group and ID.
    - `plugin`: as in [`pair_commands`][jaxcontact.lammps.pair_commands].
    - `youngs_modulus`, `velocity_range`: softening, as in
        [`pair_commands`][jaxcontact.lammps.pair_commands]: the sphere's and the wall's E both
        become `youngs_modulus`, and the damping is re-calibrated for the softened sphere-wall
        contact.
    - `friction`: a [`Friction`][jaxcontact.Friction] for the sphere-wall contact
        (Mindlin's stiffness, where not given, from the sphere's and the wall's materials), or
        `None` (default): frictionless. The torques' lever arm is the sphere's radius, as in
        LAMMPS's `fix wall/gran`.
    - `region`: the ID of a LAMMPS region (defined before these commands) whose surface is the
        wall; `plane`, `lo` and `hi` are then not used. The region must not move.

    **Returns:**

    The commands (`plugin load` where needed, and the `fix` line), with `#` comments.

    **Raises:** `ValueError` (one line) as [`pair_commands`][jaxcontact.lammps.pair_commands] does, and for a
    bad `plane`, `lo`, `hi`, `region`; `LammpsNotInstalled` when the plugin is needed and LAMMPS is missing.
    """
    sphere, wall = _material("sphere", sphere), _material("wall", wall)
    friction = _friction(friction)
    geometry = _wall_geometry(plane, lo, hi, region)
    contact = Contact.sphere_wall(sphere, wall)
    soften_wall = _softener(model, youngs_modulus, velocity_range, limit_damping, wall=True)
    softening = soften_wall(contact, (sphere, wall))
    if softening is not None:
        model, contact = softening.model, softening.contact
    r = route(model, contact, False, _friction_words(friction, (sphere, wall), youngs_modulus))
    if r.plugin:
        check_plugin_friction(friction)
    wall_name = wall.name or "wall"
    lines = [
        f"# jaxcontact {type(model).__name__}, units si, {_kind(friction)}",
        f"# {_label(sphere)} on a {wall_name} wall: {r.note}",
    ]
    if softening is not None:
        lines.append(f"# {softening.comment()}")
    limit = " limit_damping" if limit_damping else ""
    if r.plugin:
        style = "jc/wall/powerlaw" if region is None else "jc/wall/region"
        lines += [_plugin_line(plugin), f"fix {fix_id} {group} {style} {r.words} {geometry}{limit}"]
    else:
        style = "wall/gran" if region is None else "wall/gran/region"
        lines.append(f"fix {fix_id} {group} {style} granular {r.words}{limit} {geometry}")
    return "\n".join(lines) + "\n"


def _wall_geometry(plane, lo, hi, region) -> str:
    """The fix's wall words: `region ID`, or `plane lo hi`; `ValueError` (one line) for bad ones."""
    if region is not None:
        if not (isinstance(region, str) and region and region.replace("_", "").isalnum()):
            raise ValueError(f"`region` must be a LAMMPS region ID (letters, digits, _), got {region!r}")
        return f"region {region}"
    if plane not in PLANES:
        raise ValueError(f"`plane` must be one of {', '.join(PLANES)}, got {plane!r}")
    if lo is None and hi is None:
        raise ValueError("give the wall's position: `lo`, `hi` or both (m)")
    ends = ["NULL" if x is None else number(scalar(n, x)) for n, x in (("lo", lo), ("hi", hi))]
    if lo is not None and hi is not None and not float(lo) < float(hi):
        raise ValueError(f"`lo` must be below `hi`, got lo={lo!r}, hi={hi!r}")
    return f"{plane} {' '.join(ends)}"
