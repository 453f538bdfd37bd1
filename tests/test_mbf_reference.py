"""The MDR reference for Maw, Barber & Fawcett's oblique impact (tests/mbf_reference.py) against
closed forms: Hertz's force and contact time, Cattaneo-Mindlin's force-displacement curve, the
gross-sliding limits and MBF's gross-sliding threshold, its convergence in the step and the spring
spacing, and the no-slip limit against an independent scipy solve of the no-slip bed's equation
(derived below). numpy and scipy only: it does not need jaxcontact."""

import math

from mbf_reference import (
    bed_normal_force,
    chung_ooi_psi1,
    chung_ooi_psi2,
    mbf_chi,
    mbf_factor,
    quasi_static_tangential_force,
    simulate,
)
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

# A generic case: a 1 cm sphere, ρ = 2500 kg/m³, E = 70 GPa, ν = 0.25, on a plane of the same
# material (E* = E/(2(1-ν²)), G* = G/(2(2-ν))), μ = 0.3, vn = 1 m/s.
E, NU, RHO, R = 7.0e10, 0.25, 2500.0, 0.01
MASS = RHO * 4.0 / 3.0 * math.pi * R**3
MU, VN, K2 = 0.3, 1.0, 0.4


def moduli(e, nu):
    """(E*, G*) for two bodies of one material."""
    g = e / (2.0 * (1.0 + nu))
    return e / (2.0 * (1.0 - nu**2)), g / (2.0 * (2.0 - nu))


E_STAR, G_STAR = moduli(E, NU)


def hertz_max_overlap(mass, radius, e_star, vn):
    """From ½·m·vn² = 8/15·E*·√R·d_max^(5/2)."""
    return (0.5 * mass * vn**2 / (8.0 / 15.0 * e_star * math.sqrt(radius))) ** 0.4


def hertz_contact_constant():
    """2·∫₀¹ dx/√(1 - x^(5/2)), the integrable singularity at 1 taken by quad's algebraic weight."""

    def smooth(x):  # √((1-x)/(1-x^(5/2))), → √(2/5) at 1
        return math.sqrt((1.0 - x) / (1.0 - x**2.5)) if x < 1 else math.sqrt(0.4)

    value, _ = quad(smooth, 0.0, 1.0, weight="alg", wvar=(0.0, -0.5), epsabs=1e-15, epsrel=1e-14)
    return 2.0 * value


def test_normal_force_and_contact_time():
    d_max = hertz_max_overlap(MASS, R, E_STAR, VN)
    d = d_max * np.array([0.01, 0.1, 0.37, 0.8, 1.0])
    hertz = 4.0 / 3.0 * E_STAR * math.sqrt(R) * d**1.5
    errors = []
    for n in (250, 500, 1000, 2000):
        error = np.max(np.abs(bed_normal_force(d, R, E_STAR, n_springs=n) / hertz - 1))
        # The midpoint rule of a kinked integrand: within 2·(Δx/a)².
        assert error < 2.0 * (1.01 / n) ** 2
        errors.append(error)
    assert errors[-1] < 1e-6 and all(b < a / 3 for a, b in zip(errors, errors[1:], strict=False))

    constant = hertz_contact_constant()
    np.testing.assert_allclose(constant, 2.943275, atol=1e-6)
    vn = np.array([0.1, 1.0, 5.0])
    out = simulate(R, MASS, E_STAR, G_STAR, MU, vn, 0.5 * vn, n_steps=500, n_springs=200)
    d_max = hertz_max_overlap(MASS, R, E_STAR, vn)
    np.testing.assert_allclose(out.max_overlap, d_max, rtol=1e-13)
    np.testing.assert_allclose(out.contact_time, constant * d_max / vn, rtol=1e-10)


def test_cattaneo_mindlin():
    """At constant d: every spring carries min(u, μ·E*·(d - x²/R)/(4·G*)); the centre one slides
    first, at u* = μ·E*·d/(4·G*), and the stick zone x < c has c² = a²·(1 - u/u*), which gives
    F = μ·F_N·[1 - (1 - u/u*)^(3/2)]."""
    d = 2.0e-6
    f_n = 4.0 / 3.0 * E_STAR * math.sqrt(R) * d**1.5
    u_star = MU * E_STAR * d / (4.0 * G_STAR)
    u = u_star * np.linspace(0.0, 1.5, 301)
    exact = MU * f_n * (1.0 - np.clip(1.0 - u / u_star, 0.0, None) ** 1.5)
    errors = []
    for n in (500, 1000, 2000, 4000):
        force = quasi_static_tangential_force(u, d, R, E_STAR, G_STAR, MU, n_springs=n)
        errors.append(np.max(np.abs(force - exact)) / (MU * f_n))
    assert errors[-1] < 1e-6 and errors[1] < 1e-4
    assert all(b < a / 3 for a, b in zip(errors, errors[1:], strict=False))


def test_gross_sliding_limits():
    """Sliding throughout: F_x = -μ·F_N, so J = -μ·(1+e)·m·vn (e = 1) and the rigid-body limits;
    and MBF's threshold for it, ψ₁ ≥ 4χ - 1 (ψ = 4·G*/E*·Ψ)."""
    psi_1 = np.array([6.5, 10.0, 30.0])
    vt = psi_1 * MU * VN
    out = simulate(R, MASS, E_STAR, G_STAR, MU, VN, vt, k2=K2)
    np.testing.assert_array_equal(out.gross_slip_fraction, 1.0)
    jt = -MU * 2.0 * MASS * VN
    np.testing.assert_allclose(out.impulse, jt, rtol=1e-6)
    np.testing.assert_allclose(out.vt, vt - 2.0 * MU * VN, rtol=1e-6)
    np.testing.assert_allclose(out.omega, -MU * 2.0 * VN / (K2 * R), rtol=1e-6)
    np.testing.assert_allclose(out.slip_velocity, vt - (1.0 + 1.0 / K2) * MU * 2.0 * VN, rtol=1e-6)
    psi_2 = chung_ooi_psi2(out.slip_velocity, VN, MU)
    np.testing.assert_allclose(psi_2, psi_1 - 7.0, rtol=1e-6)

    f, chi = mbf_factor(G_STAR, E_STAR), mbf_chi(G_STAR, E_STAR, K2)
    np.testing.assert_allclose([f, chi], [2 * (1 - NU) / (2 - NU), (1 - NU) / (2 - NU) * (1 + 1 / K2)])
    psi_1 = (4.0 * chi - 1.0 + np.array([-0.02, 0.02])) / f
    out = simulate(R, MASS, E_STAR, G_STAR, MU, VN, psi_1 * MU * VN, k2=K2)
    assert out.gross_slip_fraction[0] < 0.99 and out.gross_slip_fraction[1] == 1.0
    np.testing.assert_allclose(chung_ooi_psi1(psi_1 * MU * VN, VN, MU), psi_1)


def test_convergence():
    """Ψ₂ in the stick and partial-slip regime as Δt and Δx halve together: the changes shrink at
    about second order."""
    psi_1 = np.array([1.0, 3.0])
    levels = [(1000, 250), (2000, 500), (4000, 1000), (8000, 2000)]
    runs = [
        simulate(R, MASS, E_STAR, G_STAR, MU, VN, psi_1 * MU * VN, n_steps=n, n_springs=s) for n, s in levels
    ]
    psi_2 = [chung_ooi_psi2(out.slip_velocity, VN, MU) for out in runs]
    changes = np.abs(np.diff(psi_2, axis=0))  # (level, Ψ₁)
    assert np.all(changes[-1] < 1e-6)
    assert np.all(changes[-1] < changes[0] / 16)
    order = -np.polyfit(np.arange(len(changes)), np.log2(changes), 1)[0]
    assert np.all(order > 1.5)


def no_slip_reference(e_star, g_star, k2, vs0, forget=True, mass=MASS, radius=R, vn=VN):
    """The final slip velocity (m/s) of the no-slip bed, by scipy.

    Under no slip a spring at x that entered at t_e(x) (d(t_e) = x²/R) carries u(t) - u(t_e) while in
    contact, and every spring in contact entered on loading; the contact radius on unloading at t is
    the one on loading at S = t_c - t (Hertz's elastic d(t) is symmetric). With x = a(s):
    F = -8·G*·∫₀^S (u(t) - u(s))·a'(s) ds = -8·G*·[a(t)·(u(t) - u(S)) + H(S)], H(s) = ∫₀^s a·u̇,
    S = min(t, t_c - t); on loading that is Mindlin's dF = -8·G*·a·du, and on unloading
    Ḟ = -8·G*·[a·u̇ + ȧ·(u(t) - u(S))], the springs that leave taking their force with them. Loading
    is solved with H in the state, unloading with the loading's dense output. `forget=False` keeps
    dF = -8·G*·a·du on unloading too (springs that leave keep their force: not the bed)."""
    m_t = mass * k2 / (1.0 + k2)
    k_n = 4.0 / 3.0 * e_star * math.sqrt(radius)

    def a(d):
        return math.sqrt(radius * max(d, 0.0))

    def loading(_, y):
        d, dd, _u, w, h = y
        return [dd, -k_n * max(d, 0.0) ** 1.5 / mass, w, -8.0 * g_star * h / m_t, a(d) * w]

    def turn(_, y):
        return y[1]

    turn.terminal, turn.direction = True, -1
    tight = dict(method="DOP853", rtol=1e-10, atol=1e-20)
    one = solve_ivp(loading, (0.0, 1.0), [0.0, vn, 0.0, vs0, 0.0], events=turn, dense_output=True, **tight)
    t_m = one.t_events[0][0]
    t_c = 2.0 * t_m
    if not forget:
        return solve_ivp(loading, (t_m, t_c), one.y_events[0][0], **tight).y[3, -1]

    def unloading(t, y):
        d, dd, u, w = y
        _, _, u_s, _, h_s = one.sol(t_c - t)
        force = -8.0 * g_star * (a(d) * (u - u_s) + h_s)
        return [dd, -k_n * max(d, 0.0) ** 1.5 / mass, w, force / m_t]

    return solve_ivp(unloading, (t_m, t_c), one.y_events[0][0][:4], **tight).y[3, -1]


@pytest.mark.parametrize("k2", [0.4, 0.5])
def test_no_slip_limit(k2):
    """μ = ∞ (Ψ₁ = 0): the bed against `no_slip_reference`, for three Poisson's ratios; and far from
    the same spring that does not forget on unloading."""
    nus = np.array([0.0, 0.25, 0.45])
    e_star, g_star = moduli(E, nus)
    vs0 = 0.2
    out = simulate(R, MASS, e_star, g_star, np.inf, VN, vs0, k2=k2)
    np.testing.assert_array_equal(out.stick_fraction, 1.0)
    np.testing.assert_array_equal(out.gross_slip_fraction, 0.0)
    pairs = list(zip(e_star, g_star, strict=True))
    expected = np.array([no_slip_reference(es, gs, k2, vs0) for es, gs in pairs])
    np.testing.assert_allclose(out.slip_velocity / vs0, expected / vs0, rtol=0, atol=2e-5)
    keeps = np.array([no_slip_reference(es, gs, k2, vs0, forget=False) for es, gs in pairs])
    assert np.all(np.abs(out.slip_velocity - keeps) > 0.05 * vs0)
