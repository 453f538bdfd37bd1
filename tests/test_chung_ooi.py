"""Chung & Ooi's eight benchmark tests (Granular Matter 13, 2011, 643-656), with the materials,
speeds, angles and spins of LIGGGHTS-PFM's scripts of them
(examples/LIGGGHTS/PFM/tests/contact_models/chung/test01-test08): each output against its
closed form where one exists, and otherwise against an independent scipy solve of the same model
(tests/oblique_reference.py), reached through SI scalings written here afresh; test 5 also against
Maw, Barber & Fawcett's partial-slip impact (tests/mbf_reference.py).

A rigid plane is modelled as those scripts do: the sphere and the plane both at twice the
sphere's E, with its ν, which gives E* = E/(1-ν²) and G* = G/(2-ν). Their normal model is
Hertz's spring with the dashpot of LIGGGHTS's `coefficientRestitution`, Tsuji's δ^(1/4)·v (here
`Tsuji.from_restitution`); their tangential spring LAMMPS's `mindlin`. Hertz's elastic spring
is Tsuji's form with C = 0, so that the sphere-on-wall tests share one compile, and the two-sphere
tests another."""

import math

from chung_ooi_cases import (
    AL_ALLOY,
    AL_ALLOY_33,
    AL_ALLOY_140,
    ALUMINA,
    ANGLES_4,
    CAST_IRON,
    friction,
    GLASS,
    HEAVY,
    LIMESTONE,
    MG_ALLOY,
    rigid_plane,
    SPINS,
    star,
    STEEL,
    tsuji,
    VT_5,
)
import jax.numpy as jnp
from mbf_reference import chung_ooi_psi1, chung_ooi_psi2, simulate
import numpy as np
from oblique_reference import oblique_reference
import pytest

import jaxcontact as jc


def _hertz_scale(e_star, r_star, m_star, v):
    k = 4.0 / 3.0 * e_star * math.sqrt(r_star)
    length = (m_star * v**2 / k) ** 0.4
    return k, length, length / v


def _reference(a, b, damping, mu, vn, vt, spin_a, spin_b=0.0):
    """The SI outcome of one impact of Tsuji's model (C = `damping`, N s m^-5/4) with a Mindlin
    spring (k = 8·G*), by the scipy reference: (e, J in N s, vs_end in m/s, ω_a, ω_b in rad/s,
    stick and slip times in s)."""
    e_star, g_star, r_star, m_star = star(a, b)
    _, length, time = _hertz_scale(e_star, r_star, m_star, vn)
    lam = damping * length**1.25 / (m_star * vn)
    kappa = 8 * g_star * math.sqrt(r_star) * length**2.5 / (m_star * vn**2)
    mass_a = a.density * 4.0 / 3.0 * math.pi * a.radius**3
    if b is None:
        roll, inverse_masses, gain_b = a.radius * spin_a, 1 / mass_a, 0.0
    else:
        mass_b = b.density * 4.0 / 3.0 * math.pi * b.radius**3
        roll = a.radius * spin_a + b.radius * spin_b
        inverse_masses, gain_b = 1 / mass_a + 1 / mass_b, 1 / (0.4 * mass_b * b.radius)
    chi = 1 + m_star * inverse_masses / 0.4
    ref = oblique_reference(1.5, 0.25, lam, mu, kappa, 0.0, (vt + roll) / vn, chi, "mindlin")
    assert ref.restitution > 0, "the reference did not separate"
    impulse = m_star * vn * ref.impulse
    return {
        "restitution": ref.restitution,
        "impulse_tangential": impulse,
        "slip_velocity": vn * ref.slip_end,
        "spin": spin_a + impulse / (0.4 * mass_a * a.radius),
        "spin_b": spin_b + gain_b * impulse,
        "stick_time": time * ref.stick_time,
        "slip_time": time * ref.slip_time,
        "transitions": ref.transitions,
        "momentum": m_star * vn,
    }


def _against_reference(out, a, b, damping, mu, vn, vt, spin_a, spin_b=0.0):
    """Every row of `out` against `_reference`: the number of changes between stick and slip
    (to one); e, the slip velocity (in vn) and the spins (in vn/R_a) to 1e-7; the impulse to 1e-7
    of μ·m*·vn (Coulomb's scale); the times to 1e-6 of the contact time. Returns the references."""
    vns, vt, spin_a, spin_b = np.broadcast_arrays(vn, vt, spin_a, spin_b)
    refs = []
    for i in range(vt.size):
        vn = float(vns.flat[i])
        want = _reference(
            a, b, damping, mu, vn, float(vt.flat[i]), float(spin_a.flat[i]), float(spin_b.flat[i])
        )
        refs.append(want)
        row = lambda x, i=i: float(np.ravel(x)[i])  # noqa: E731
        # Where μ|Fn| falls to 0 (at separation, and where a dashpot turns the force attractive),
        # a change of mode can come within rounding of that instant, and count once more or less
        # (its segment lasts ~0: the values and times below hold it to their tolerance).
        slack = 1
        assert abs(row(out.transitions) - want["transitions"]) <= slack, ("transitions", i)
        t_c = want["stick_time"] + want["slip_time"]
        scales = {
            "restitution": 1.0,
            "impulse_tangential": mu * want["momentum"],
            "slip_velocity": vn,
            "spin": vn / a.radius,
            "spin_b": vn / a.radius,
            "stick_time": t_c,
            "slip_time": t_c,
        }
        for name, scale in scales.items():
            got = row(out.normal.restitution if name == "restitution" else getattr(out, name))
            tol = 1e-6 if name.endswith("_time") else 1e-7
            assert abs(got - want[name]) <= tol * scale, (name, i, got, want[name])
    return refs


# Tests 1-3: normal impacts.


def _hertz_elastic(e_star, r_star, m_star, v):
    """Hertz's closed forms: δ_max = (15·m*·v²/(16·E*·√R*))^(2/5), F_max = K·δ_max^(3/2), and the
    contact time 4/5·B(2/5, 1/2)·δ_max/v (= 2.9432·δ_max/v)."""
    k = 4.0 / 3.0 * e_star * math.sqrt(r_star)
    delta = (15 * m_star * v**2 / (16 * e_star * math.sqrt(r_star))) ** 0.4
    beta = math.exp(math.lgamma(0.4) + math.lgamma(0.5) - math.lgamma(0.9))
    return delta, k * delta**1.5, 0.8 * beta * delta / v


@pytest.mark.parametrize(
    "case",
    [
        ("test 1", GLASS, 20.0),
        ("test 1", LIMESTONE, 20.0),
        ("test 2", AL_ALLOY, 0.2),
        ("test 2", MG_ALLOY, 0.2),
    ],
    ids=["1-glass", "1-limestone", "2-Al-alloy", "2-Mg-alloy"],
)
def test_1_and_2_elastic_normal_impacts(case):
    """Test 1: two identical spheres at ±10 m/s; test 2: a sphere on a rigid plane at 0.2 m/s.
    Hertz's δ_max, F_max and contact time, to 1e-8."""
    test, sphere, v = case
    if test == "test 1":
        contact, eff = jc.Contact.sphere_sphere(sphere, sphere), star(sphere, sphere)
    else:
        contact, eff = jc.Contact.sphere_wall(*rigid_plane(sphere)), star(rigid_plane(sphere)[0])
    out = jc.collide(tsuji(), contact, v, rtol=1e-12, atol=1e-14)
    delta, force, t_c = _hertz_elastic(eff[0], eff[2], eff[3], v)
    np.testing.assert_allclose(float(out.max_overlap), delta, rtol=1e-8)
    np.testing.assert_allclose(float(out.max_force), force, rtol=1e-8)
    np.testing.assert_allclose(float(out.contact_time), t_c, rtol=1e-8)
    np.testing.assert_allclose(float(out.restitution), 1.0, rtol=1e-9)


@pytest.mark.parametrize("sphere", [ALUMINA, CAST_IRON], ids=["Al-oxide", "cast-iron"])
def test_3_the_restitution_is_the_input(sphere):
    """Test 3: a 2.5 mm sphere on a rigid plane at 3.9 m/s, e from 0.2 to 1 (Tsuji's dashpot
    from e; Hertz's spring alone at e = 1): the restitution is the input, to 1e-8."""
    contact = jc.Contact.sphere_wall(*rigid_plane(sphere))
    for e in (0.2, 0.4, 0.6, 0.8, 1.0):
        model = tsuji(float(jc.Tsuji.from_restitution(e, contact).damping) if e < 1 else 0.0)
        out = jc.collide(model, contact, 3.9, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(float(out.restitution), e, rtol=1e-8, err_msg=f"e = {e}")


# Tests 4-8: oblique impacts.


def _slid(refs):
    """The rows the reference slid through from touch to separation, one way (it never stuck,
    and its slip never reversed)."""
    return np.array([r["stick_time"] == 0.0 and r["transitions"] == 0 for r in refs])


def _check_sliding(out, slid, vs0, vn, chi, mu):
    """Where the impact slid throughout, with an elastic normal force (no attraction): the slip
    after is vs0 - χ·μ·(1+e)·vn, and so is the tangential impulse -μ·(1+e)·m*·vn; at least
    three rows of the sweep slid (the check cannot pass empty)."""
    assert np.sum(slid) >= 3
    e = np.asarray(out.normal.restitution)
    want = vs0 - chi * mu * (1 + e) * vn
    np.testing.assert_allclose(
        np.asarray(out.slip_velocity)[slid], np.broadcast_to(want, e.shape)[slid], rtol=1e-6
    )


@pytest.mark.parametrize("e", [0.98, 1.0])
def test_4_all_angles_against_scipy(e):
    """Test 4: a 5 mm alumina sphere on a rigid plane at 3.9 m/s, Θ = 5° to 85°, μ = 0.092,
    e = 0.98 (the script's) and 1: every angle, in stick and in slip, against the scipy solve.
    Elastic, where it slid throughout, the slip after is vs0 - χ·μ·(1+e)·vn (the other sliding
    limits at Θ ≥ 40° are in test_oblique.py): from 30° here, below the 32.8° of
    tan Θ = χ·μ·(1+e), where that slip reverses, because LAMMPS's spring stays at the Coulomb
    limit, its sign kept, while μ|Fn| falls faster than the spring unloads. Up to 20° it
    sticks."""
    ball, plane = rigid_plane(ALUMINA)
    _, g_star, _, _ = star(ball)
    contact = jc.Contact.sphere_wall(ball, plane)
    damping = float(jc.Tsuji.from_restitution(e, contact).damping) if e < 1 else 0.0
    vn, vt = 3.9 * np.cos(ANGLES_4), 3.9 * np.sin(ANGLES_4)
    out = jc.collide_oblique(tsuji(damping), friction(0.092, g_star), contact, vn, vt, rtol=1e-12)
    refs = _against_reference(out, ball, None, damping, 0.092, vn, vt, 0.0)
    if e == 1.0:
        slid = _slid(refs)
        assert slid[ANGLES_4 >= np.radians(30.0)].all() and not slid[ANGLES_4 <= np.radians(20.0)].any()
        _check_sliding(out, slid, vt, vn, 3.5, 0.092)


def test_5_normalised_angles():
    """Test 5: a 10 µm steel sphere on a rigid plane at vn = 5 m/s, vt from 0.1 to 21 m/s,
    μ = 0.3, elastic. Against scipy, and in the sliding regime Maw, Barber & Fawcett's limits in
    Chung & Ooi's normalised angles: Ψ₂ = (vs_end/(e·vn))/μ = (Ψ₁ - χ(1+e))/e (Ψ₁ - 7 at e = 1)
    with Ψ₁ = vt/(μ·vn), and -R·ω/(μ·vn) = (χ - 1)(1+e) (5)."""
    sphere, plane = rigid_plane(STEEL)
    _, g_star, _, _ = star(sphere)
    vn, mu = 5.0, 0.3
    out = jc.collide_oblique(
        tsuji(), friction(mu, g_star), jc.Contact.sphere_wall(sphere, plane), vn, VT_5, rtol=1e-12
    )
    refs = _against_reference(out, sphere, None, 0.0, mu, vn, VT_5, 0.0)
    slid = _slid(refs)
    e = np.asarray(out.normal.restitution)
    psi_1 = VT_5 / (mu * vn)
    psi_2 = np.asarray(out.slip_velocity) / (e * vn) / mu
    np.testing.assert_allclose(psi_2[slid], ((psi_1 - 3.5 * (1 + e)) / e)[slid], rtol=1e-6, atol=1e-9)
    spin = -STEEL.radius * np.asarray(out.spin) / (mu * vn)
    np.testing.assert_allclose(spin[slid], (2.5 * (1 + e))[slid], rtol=1e-6)
    assert np.sum(slid) >= 3


@pytest.mark.parametrize("variant", ["mindlin", "mindlin_rescale/force"])
def test_5_against_maw_barber_fawcett(variant):
    """Test 5 against Maw, Barber & Fawcett's elastic impact with the Cattaneo-Mindlin traction's
    partial slip (tests/mbf_reference.py: an independent MDR solve, itself checked against
    closed forms in tests/test_mbf_reference.py), for the scripts' `mindlin` spring and Thornton's
    consistent unloading. They are different models of the contact, a spring on its mean
    displacement against a traction that slips from the rim inwards, and agree only where both
    slide throughout: there to 1e-6 in Ψ₂ and the spin. In partial slip MBF's features hold:
    Ψ₂ > 0 at small Ψ₁ (here ≤ 0.6), the contact point's slip reversed (Ψ₂ < 0) where MBF's
    Ψ₂ < -0.6, and the deepest reversal at Ψ₁ from 3.5 to 5.5 (MBF's at 4). The gap between
    them is a result, on the Benchmarks page (docs/contact-benchmarks.md)."""
    sphere, plane = rigid_plane(STEEL)
    e_star, g_star, _, m_star = star(sphere)
    vn, mu = 5.0, 0.3
    fr = jc.Friction(mu=jnp.asarray(mu), stiffness=jnp.asarray(8 * g_star), tangential=variant)
    out = jc.collide_oblique(tsuji(), fr, jc.Contact.sphere_wall(sphere, plane), vn, VT_5, rtol=1e-12)
    mbf = simulate(STEEL.radius, m_star, e_star, g_star, mu, vn, VT_5)
    psi_1 = chung_ooi_psi1(VT_5, vn, mu)
    ours = np.asarray(out.slip_velocity) / (np.asarray(out.normal.restitution) * vn) / mu
    theirs = chung_ooi_psi2(mbf.slip_velocity, vn, mu)
    both = (mbf.gross_slip_fraction == 1) & (np.asarray(out.stick_time) == 0)
    assert np.sum(both) >= 4
    np.testing.assert_allclose(ours[both], theirs[both], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(out.spin)[both], mbf.omega[both], rtol=1e-6)
    assert np.all(ours[psi_1 <= 0.6] > 0) and np.all(theirs[psi_1 <= 0.6] > 0)
    reversed_ = theirs < -0.6
    assert np.sum(reversed_) >= 5 and np.all(ours[reversed_] < 0)
    for psi_2 in (ours, theirs):
        assert 3.5 <= psi_1[np.argmin(psi_2)] <= 5.5


@pytest.mark.parametrize("e", [0.5, 1.0])
def test_6_spin_on_a_rigid_plane(e):
    """Test 6: a 0.1 m aluminium-alloy sphere spinning at 0.175-21 rad/s lands on a rigid
    plane at 0.2 m/s with no tangential velocity, μ = 0.4, e = 0.5 (the script's) and 1.
    Against scipy; at e = 1 where it slid throughout, the contact point's tangential
    restitution β = -vs_end/vs0 is Chung & Ooi's limit 7/2·μ(1+e)·vn/(R·ω0) - 1."""
    sphere, plane = rigid_plane(AL_ALLOY_33)
    _, g_star, _, _ = star(sphere)
    contact = jc.Contact.sphere_wall(sphere, plane)
    damping = float(jc.Tsuji.from_restitution(e, contact).damping) if e < 1 else 0.0
    vn, mu = 0.2, 0.4
    out = jc.collide_oblique(tsuji(damping), friction(mu, g_star), contact, vn, 0.0, SPINS, rtol=1e-12)
    refs = _against_reference(out, sphere, None, damping, mu, vn, 0.0, SPINS)
    if e == 1.0:
        vs0 = sphere.radius * SPINS
        _check_sliding(out, _slid(refs), vs0, vn, 3.5, mu)
        beta = -np.asarray(out.slip_velocity) / vs0
        limit = 3.5 * mu * (1 + np.asarray(out.normal.restitution)) * vn / vs0 - 1
        np.testing.assert_allclose(beta[_slid(refs)], limit[_slid(refs)], rtol=1e-6)


def test_7_two_spheres_spinning():
    """Test 7: two identical 0.1 m aluminium-alloy spheres at a relative 0.4 m/s, e = 0.5,
    μ = 0.4. The script's spins, ω and -ω about one axis, roll the surfaces on each other like
    meshing gears: no slip, so nothing tangential changes (to rounding). Spins of one sign rub them:
    against scipy, and elastic, where they slid throughout, the limit."""
    a = AL_ALLOY_33
    contact, bodies = jc.Contact.sphere_sphere(a, a), jc.Bodies.spheres(a, a)
    _, g_star, _, m_star = star(a, a)
    damping = float(jc.Tsuji.from_restitution(0.5, contact).damping)
    vn, mu, fr = 0.4, 0.4, friction(0.4, g_star)
    model = tsuji(damping)
    gears = jc.collide_oblique(model, fr, contact, vn, 0.0, SPINS, -SPINS, bodies=bodies, rtol=1e-12)
    np.testing.assert_allclose(gears.impulse_tangential, 0.0, atol=1e-12 * mu * m_star * vn)
    np.testing.assert_allclose(gears.spin, SPINS, rtol=1e-12)
    np.testing.assert_allclose(gears.spin_b, -SPINS, rtol=1e-12)
    np.testing.assert_allclose(gears.tangential_velocity, 0.0, atol=1e-12 * vn)
    rub = jc.collide_oblique(model, fr, contact, vn, 0.0, SPINS, SPINS, bodies=bodies, rtol=1e-12)
    _against_reference(rub, a, a, damping, mu, vn, 0.0, SPINS, SPINS)
    elastic = jc.collide_oblique(tsuji(), fr, contact, vn, 0.0, SPINS, SPINS, bodies=bodies, rtol=1e-12)
    refs = _against_reference(elastic, a, a, 0.0, mu, vn, 0.0, SPINS, SPINS)
    _check_sliding(elastic, _slid(refs), 2 * a.radius * SPINS, vn, 3.5, mu)
    # Each sphere's centre moves off at J/m (a's relative to b's at J/m*), both spins by J·R/I.
    slid = _slid(refs)
    j = np.asarray(elastic.impulse_tangential)
    np.testing.assert_allclose(np.asarray(elastic.tangential_velocity), j / m_star, rtol=1e-12)
    e = np.asarray(elastic.normal.restitution)
    np.testing.assert_allclose(j[slid], (-mu * (1 + e) * m_star * vn)[slid], rtol=1e-6)


def test_8_a_sphere_on_a_large_heavy_sphere():
    """Test 8 (its case B): a 0.1 m sphere spinning at 0.175-21 rad/s lands at 0.2 m/s on a
    0.5 m sphere 1000 times as dense, at rest, e = 0.5, μ = 0.4. Against scipy; elastic, where it
    slid throughout, β = χ·μ(1+e)·vn/(R_a·ω0) - 1, where χ = 1 + 5/2·m*·(1/m_a + 1/m_b) is 7/2
    for any two solid spheres, and the large sphere's spin changes by J·R_b/I_b."""
    a, b = AL_ALLOY_140, HEAVY
    contact, bodies = jc.Contact.sphere_sphere(a, b), jc.Bodies.spheres(a, b)
    _, g_star, _, m_star = star(a, b)
    damping = float(jc.Tsuji.from_restitution(0.5, contact).damping)
    vn, mu, fr = 0.2, 0.4, friction(0.4, g_star)
    out = jc.collide_oblique(tsuji(damping), fr, contact, vn, 0.0, SPINS, bodies=bodies, rtol=1e-12)
    _against_reference(out, a, b, damping, mu, vn, 0.0, SPINS)
    elastic = jc.collide_oblique(tsuji(), fr, contact, vn, 0.0, SPINS, bodies=bodies, rtol=1e-12)
    refs = _against_reference(elastic, a, b, 0.0, mu, vn, 0.0, SPINS)
    vs0 = a.radius * SPINS
    _check_sliding(elastic, _slid(refs), vs0, vn, 3.5, mu)
    mass_b = b.density * 4.0 / 3.0 * math.pi * b.radius**3
    j = np.asarray(elastic.impulse_tangential)
    np.testing.assert_allclose(np.asarray(elastic.spin_b), j / (0.4 * mass_b * b.radius), rtol=1e-12)
