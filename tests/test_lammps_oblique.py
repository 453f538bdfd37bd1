"""Chung & Ooi's benchmark cases (tests/chung_ooi_cases.py) through the LAMMPS export, against
`collide_oblique` and `collide`: LAMMPS's own granular styles (`hertz/material`-like `hertz`
with `damping velocity`, every tangential variant) for Hertz's elastic spring, and the plugin
(`jc/powerlaw`, `jc/wall/powerlaw`) for Tsuji's dashpot at the scripts' e. They agree to the
LAMMPS time step's error: 1e-3 of the restitution, of vn for the velocities and of vn/R for the
spins (observed: 1e-9 elastic, 3e-4 damped, where LAMMPS's damping at the half-step velocity
is first order in dt, and two spheres' line of centres turns during the contact)."""

import math

from chung_ooi_cases import (
    AL_ALLOY_33,
    AL_ALLOY_140,
    ALUMINA,
    friction,
    GLASS,
    HEAVY,
    rigid_plane,
    star,
    STEEL,
    tsuji,
)
import numpy as np
import pytest

import jaxcontact as jc
from jaxcontact._physics.friction import TANGENTIAL
import jaxcontact.lammps as jl

pytestmark = pytest.mark.slow
TOL = 1e-3


def _agree(core, i, lammps, vn, radius):
    row = lambda x: float(np.ravel(x)[i])  # noqa: E731
    assert abs(lammps.restitution - row(core.normal.restitution)) < TOL
    assert abs(lammps.tangential_velocity - row(core.tangential_velocity)) < TOL * vn
    assert abs(lammps.spin - row(core.spin)) < TOL * vn / radius
    assert abs(lammps.spin_b - row(core.spin_b)) < TOL * vn / radius


@pytest.mark.parametrize("tangential", TANGENTIAL)
def test_4_every_variant_through_lammps_granular(tangential):
    """Test 4 (alumina on a rigid plane, 3.9 m/s, μ = 0.092) at 5°, 20° and 45° (stick, stick
    then slip, slip), elastic Hertz: each tangential variant in LAMMPS's `fix wall/gran
    granular` against `collide_oblique` (for `linear_history`, a spring of Mindlin's stiffness at
    a contact radius of 0.1 mm)."""
    ball, plane = rigid_plane(ALUMINA)
    _, g_star, _, _ = star(ball)
    stiffness = 8 * g_star * (1e-4 if tangential == "linear_history" else 1.0)
    fr = jc.Friction(mu=0.092, stiffness=stiffness, tangential=tangential)
    theta = np.radians([5.0, 20.0, 45.0])
    vn, vt = 3.9 * np.cos(theta), 3.9 * np.sin(theta)
    core = jc.collide_oblique(tsuji(), fr, jc.Contact.sphere_wall(ball, plane), vn, vt, rtol=1e-10)
    words = jl.wall_commands(jc.Hertz(), ball, plane, friction=fr)
    assert "wall/gran granular" in words and f"tangential {tangential} " in words
    for i in range(theta.size):
        lammps = jl.oblique_collision(jc.Hertz(), ball, wall=plane, v0=vn[i], vt0=vt[i], friction=fr)
        _agree(core, i, lammps, vn[i], ALUMINA.radius)


@pytest.mark.parametrize("route", ["builtin", "plugin"])
def test_5_and_6_on_a_rigid_plane(route):
    """Test 5 (steel, vn = 5 m/s, vt = 0.3-21 m/s, μ = 0.3, elastic) and test 6 (aluminium
    alloy spinning at 0.3-21 rad/s onto the plane at 0.2 m/s, μ = 0.4; e = 1 through LAMMPS's
    granular route, e = 0.5 through the plugin)."""
    for sphere, mu, vn, vt, spin, e in (
        (STEEL, 0.3, 5.0, np.array([0.3, 1.5, 4.5, 12.0, 21.0]), 0.0, 1.0),
        (AL_ALLOY_33, 0.4, 0.2, 0.0, np.array([0.3, 2.0, 6.0, 21.0]), 1.0 if route == "builtin" else 0.5),
    ):
        ball, plane = rigid_plane(sphere)
        contact = jc.Contact.sphere_wall(ball, plane)
        damping = 0.0 if e == 1.0 else float(jc.Tsuji.from_restitution(e, contact).damping)
        lammps_model = jc.Hertz() if route == "builtin" else jc.PowerLaw(1.5, 0.25, 1.0, damping)
        fr = friction(mu, star(ball)[1])
        core = jc.collide_oblique(tsuji(damping), fr, contact, vn, vt, spin, rtol=1e-10)
        vts, spins = np.broadcast_arrays(vt, spin)
        for i in range(vts.size):
            lammps = jl.oblique_collision(
                lammps_model, ball, wall=plane, v0=vn, vt0=vts[i], spin=spins[i], friction=fr
            )
            _agree(core, i, lammps, vn, sphere.radius)


def test_7_and_8_two_spheres_through_the_plugin():
    """Test 7 (two aluminium-alloy spheres at 0.4 m/s, their surfaces rubbing; and the script's
    opposite spins, rolling them like gears) and test 8 (a sphere spinning onto a large heavy
    one at 0.2 m/s), e = 0.5, μ = 0.4, through `pair_style jc/powerlaw`."""
    spins = np.array([0.3, 2.0, 6.0, 21.0])
    for a, b, vn, sign_b in (
        (AL_ALLOY_33, AL_ALLOY_33, 0.4, 1.0),
        (AL_ALLOY_33, AL_ALLOY_33, 0.4, -1.0),
        (AL_ALLOY_140, HEAVY, 0.2, 0.0),
    ):
        contact, bodies = jc.Contact.sphere_sphere(a, b), jc.Bodies.spheres(a, b)
        damping = float(jc.Tsuji.from_restitution(0.5, contact).damping)
        fr = friction(0.4, star(a, b)[1])
        core = jc.collide_oblique(
            tsuji(damping), fr, contact, vn, 0.0, spins, sign_b * spins, bodies=bodies, rtol=1e-10
        )
        for i, w in enumerate(spins):
            lammps = jl.oblique_collision(
                jc.PowerLaw(1.5, 0.25, 1.0, damping), a, b, v0=vn, spin=w, spin_b=sign_b * w, friction=fr
            )
            _agree(core, i, lammps, vn, a.radius)


def _hertz_contact_time(a, b, v0):
    """Hertz's 4/5·B(2/5, 1/2)·δ_max/v0 for spheres `a`, `b` (b None: `a` on a plane of its own
    material, as `rigid_plane` makes one)."""
    e_star, _, r_star, m_star = star(a, b)
    delta = (15 * m_star * v0**2 / (16 * e_star * math.sqrt(r_star))) ** 0.4
    return 0.8 * math.exp(math.lgamma(0.4) + math.lgamma(0.5) - math.lgamma(0.9)) * delta / v0


@pytest.mark.parametrize("route", ["builtin", "plugin"])
def test_1_to_3_normal_impacts(route):
    """Tests 1-3 through `collision`, against their closed forms (which `collide` meets to 1e-8,
    tests/test_chung_ooi.py), to 1e-3: Hertz's contact time for two glass spheres at 20 m/s and
    an aluminium-alloy sphere on a rigid plane at 0.2 m/s; e = 0.5 for alumina at 3.9 m/s, by
    Tsuji's dashpot from e through the plugin, and by the linear spring-dashpot's closed form
    (e = exp(-πζ/√(1-ζ²)), c = 2ζ·√(k·m*)) through LAMMPS's `hooke`."""
    elastic = jc.Hertz() if route == "builtin" else jc.PowerLaw(1.5, 0.25, 1.0, 0.0)
    al, al_plane = rigid_plane(AL_ALLOY_33)
    for a, b, wall, v0 in ((GLASS, GLASS, None, 20.0), (al, None, al_plane, 0.2)):
        lammps = jl.collision(elastic, a, b, wall=wall, v0=v0, steps_per_contact=20_000)
        assert abs(lammps.restitution - 1.0) < TOL
        assert abs(lammps.contact_time / _hertz_contact_time(a, b, v0) - 1) < TOL
    ball, plane = rigid_plane(ALUMINA)
    contact = jc.Contact.sphere_wall(ball, plane)
    if route == "plugin":
        damped = jc.PowerLaw(1.5, 0.25, 1.0, float(jc.Tsuji.from_restitution(0.5, contact).damping))
    else:
        zeta = math.log(2.0) / math.hypot(math.pi, math.log(2.0))  # e = 0.5
        k = 1e6  # N/m
        damped = jc.LinearSpringDashpot(k, 2 * zeta * math.sqrt(k * float(contact.mass)))
    lammps = jl.collision(damped, ball, wall=plane, v0=3.9, steps_per_contact=20_000)
    assert abs(lammps.restitution - 0.5) < TOL


def _rolling(mu, g_star, damping):
    """Friction with SDS rolling resistance: μr = 0.05, kr = 1e6 N/m and the dashpot γr
    (N s/m), which for these spheres sticks, then slips (spins 0.3-6 rad/s) or slips throughout
    (21 rad/s)."""
    return jc.Friction(
        mu=mu, stiffness=8 * g_star, rolling_mu=0.05, rolling_stiffness=1e6, rolling_damping=damping
    )


@pytest.mark.parametrize("route", ["builtin", "plugin"])
def test_rolling_resistance_through_lammps(route):
    """Test 6's aluminium-alloy sphere spinning onto the rigid plane at 0.2 m/s, μ = 0.4, with
    rolling resistance (e = 1 through LAMMPS's granular route, e = 0.5 through the plugin), and,
    through the plugin, test 8's sphere spinning onto a large heavy one: `collide_oblique`
    against LAMMPS's `rolling sds`, spins to 1e-3 of vn/R.

    The rolling dashpot (γr = 30 N s/m) only on the elastic route: beside Tsuji's δ^(1/4)
    dashpot its force γr·vr0 is above the limit μr·|Fn| = 0 at touch, and the limit grows faster
    than the spring can follow, so that the exact solution sticks from touch with the spring
    holding the dashpot's force (`ScaledOblique`). A time step resolves that only as the limit
    at its first step, like dt^(1/4): at 20,000 steps per contact LAMMPS's first step sticks
    with the dashpot's whole force, and its spin after the impact differs from the core's by
    1e-3 of vn/R (docs/oblique.md)."""
    spins = np.array([0.3, 2.0, 6.0, 21.0])
    ball, plane = rigid_plane(AL_ALLOY_33)
    contact = jc.Contact.sphere_wall(ball, plane)
    e = 1.0 if route == "builtin" else 0.5
    damping = 0.0 if e == 1.0 else float(jc.Tsuji.from_restitution(e, contact).damping)
    lammps_model = jc.Hertz() if route == "builtin" else jc.PowerLaw(1.5, 0.25, 1.0, damping)
    fr = _rolling(0.4, star(ball)[1], 30.0 if route == "builtin" else 0.0)
    core = jc.collide_oblique(tsuji(damping), fr, contact, 0.2, 0.0, spins, rtol=1e-10)
    assert np.all(np.abs(np.asarray(core.impulse_rolling)) > 0)
    for i, w in enumerate(spins):
        lammps = jl.oblique_collision(lammps_model, ball, wall=plane, v0=0.2, spin=w, friction=fr)
        _agree(core, i, lammps, 0.2, AL_ALLOY_33.radius)
    if route == "builtin":
        return
    a, b = AL_ALLOY_140, HEAVY
    contact, bodies = jc.Contact.sphere_sphere(a, b), jc.Bodies.spheres(a, b)
    damping = float(jc.Tsuji.from_restitution(0.5, contact).damping)
    fr = _rolling(0.4, star(a, b)[1], 0.0)
    core = jc.collide_oblique(tsuji(damping), fr, contact, 0.2, 0.0, spins, bodies=bodies, rtol=1e-10)
    for i, w in enumerate(spins):
        lammps = jl.oblique_collision(jc.PowerLaw(1.5, 0.25, 1.0, damping), a, b, v0=0.2, spin=w, friction=fr)
        _agree(core, i, lammps, 0.2, a.radius)
