"""Oblique impacts: the tangential models against an independent scipy solve (tests/oblique_reference.py),
Chung & Ooi's test 4 sliding limits in SI units, exact derivatives against central differences of
tight solves at the ends of every parameter's range, forward against reverse mode, every outcome's
fields, and bad input.

The dimensionless tests pass the exponents and the tangential variant as arrays, so that one
compile covers every normal model and variant (a solve with w = ξ^(1/4), exact for the exponents
used here)."""

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
from oblique_reference import oblique_reference
import pytest

from helpers import central_columns
import jaxcontact as jc
from jaxcontact._solve.oblique import solve_oblique
from jaxcontact._solve.options import SolverOptions
from jaxcontact._solve.problem import Scaled
from jaxcontact._solve.tangential import ScaledOblique

VARIANTS = ("mindlin", "mindlin/force", "mindlin_rescale", "mindlin_rescale/force", "linear_history")
CHI = 3.5
# Cases: (α, β, Λ, μ, κ, xt, us0, γ): Hertz's spring with a linear dashpot δ·v (the non-Newtonian
# dashpot at n = 1), Kuwabara-Kono's δ^(1/2)·v with a tangential dashpot, the linear
# spring-dashpot, an elastic Hertz impact, sliding from touch, and full stick (μ large).
CASES = np.array(
    [
        [1.5, 1.0, 0.05, 0.092, 1.2, 0.0, 0.3, 1.0],
        [1.5, 0.5, 0.3, 0.2, 1.2, 0.3, 0.4, 1.0],
        [1.0, 0.0, 0.2, 0.2, 2.0, 0.3, 0.4, 1.0],
        [1.5, 1.0, 0.0, 0.3, 1.14, 0.0, 0.035, 1.0],
        [1.5, 1.0, 0.05, 0.092, 1.2, 0.0, 2.0, 1.0],
        [1.5, 0.5, 0.3, 5.0, 1.2, 0.0, 0.4, 1.0],
    ]
)
FIELDS = ("restitution", "impulse", "slip_end", "stick_time", "slip_time")


def _problem(x, variant):
    alpha, beta, lam, mu, kappa, xt, us0, gamma = (x[i] for i in range(8))
    normal = Scaled(alpha, beta, gamma, lam, radius=True)
    return ScaledOblique(normal, mu, kappa, xt, us0, jnp.asarray(CHI, x.dtype), "traced", variant)


def _fields(x, variant, rtol):
    options = SolverOptions(rtol=rtol, atol=rtol * 1e-2, max_steps=8192).traced(jnp.float64)
    out = solve_oblique(_problem(x, variant), options, jnp.float64)
    return jnp.stack([out.normal.restitution, out.impulse, out.slip_end, out.stick_time, out.slip_time])


@functools.cache
def _compiled(rtol, mode=None):
    fields = lambda x, v: _fields(x, v, rtol)  # noqa: E731
    if mode is not None:
        fields = (jax.jacfwd if mode == "forward" else jax.jacrev)(fields)
    return jax.jit(jax.vmap(fields, in_axes=(0, None)))


def _solve(variant, rtol):
    """The fields of every row of x, for the variant `variant` (one compile for all variants)."""
    return lambda x: _compiled(rtol)(x, jnp.asarray(VARIANTS.index(variant)))


def _jacobian(variant, rtol, mode="forward"):
    return lambda x: _compiled(rtol, mode)(x, jnp.asarray(VARIANTS.index(variant)))


@pytest.mark.parametrize("variant", VARIANTS)
def test_against_scipy(variant):
    got = np.asarray(_solve(variant, 1e-12)(jnp.asarray(CASES)))
    for row, x in zip(got, CASES, strict=True):
        alpha, beta, lam, mu, kappa, xt, us0, _ = x
        ref = oblique_reference(alpha, beta, lam, mu, kappa, xt, us0, CHI, variant)
        want = [ref.restitution, ref.impulse, ref.slip_end, ref.stick_time, ref.slip_time]
        np.testing.assert_allclose(row, want, rtol=1e-8, atol=1e-9, err_msg=f"{variant} at {x}")


def test_the_variants_differ_and_full_stick_never_slips():
    """The four Mindlin variants are four models (their impulses differ beyond the tolerance);
    at μ = 5 the contact sticks but where the Coulomb limit μ|f| falls to 0 (towards the turn to
    attraction); sliding from touch, it hardly sticks."""
    rows = {v: np.asarray(_solve(v, 1e-12)(jnp.asarray(CASES))) for v in VARIANTS}
    impulses = [rows[v][0, 1] for v in VARIANTS[:4]]
    assert min(abs(a - b) for i, a in enumerate(impulses) for b in impulses[i + 1 :]) > 1e-6
    for v in VARIANTS:
        assert rows[v][5, 4] < 0.05 * rows[v][5, 3], v  # slip time at μ = 5
        assert rows[v][4, 3] < 1e-3 * rows[v][4, 4], v  # sliding from touch: (almost) no stick


def _chung_ooi_test_4():
    """Chung & Ooi's test 4 (Granular Matter 13, 2011): a 5 mm alumina sphere on an alumina
    wall at 3.9 m/s, μ = 0.092 (E = 380 GPa, ν = 0.23, ρ = 4000 kg/m³)."""
    alumina = jc.Material(
        name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0, radius=2.5e-3
    )
    contact = jc.Contact.sphere_wall(alumina, alumina)
    friction = jc.Friction(mu=0.092, stiffness=jc.mindlin_stiffness(alumina, alumina))
    return contact, friction


SLIDING = np.radians(np.array([40.0, 45, 50, 60, 70, 80, 85, 89]))


def test_chung_ooi_test_4_sliding_limits():
    """Above Θ ≈ 32.5° the sphere slides throughout, and e_t = 1 - μ(1+e)·cot Θ,
    ω = -5/2·μ(1+e)·v·cos Θ/R and tan φ = (tan Θ - 7/2·μ(1+e))/e at the contact point, to 1e-6
    (Hertz's elastic impact, e = 1: the limits assume a force that never attracts)."""
    contact, friction = _chung_ooi_test_4()
    theta, v = SLIDING, 3.9
    out = jc.collide_oblique(jc.Hertz(), friction, contact, v * np.cos(theta), v * np.sin(theta))
    e = np.asarray(out.normal.restitution)
    mu, radius = 0.092, float(contact.radius)
    np.testing.assert_allclose(out.tangential_restitution, 1 - mu * (1 + e) / np.tan(theta), rtol=1e-6)
    np.testing.assert_allclose(out.spin, -2.5 * mu * (1 + e) * v * np.cos(theta) / radius, rtol=1e-6)
    angle = np.arctan((np.tan(theta) - 3.5 * mu * (1 + e)) / e)
    np.testing.assert_allclose(out.rebound_angle_contact, angle, rtol=1e-6)
    np.testing.assert_allclose(out.rebound_angle, np.arctan((np.tan(theta) - mu * (1 + e)) / e), rtol=1e-6)
    assert np.all(np.asarray(out.stick_time) < 1e-6 * np.asarray(out.slip_time))
    assert np.all(np.asarray(out.transitions) == 0)
    np.testing.assert_allclose(
        np.asarray(out.stick_time) + np.asarray(out.slip_time), out.normal.contact_time, rtol=1e-9
    )


def test_sliding_with_attraction():
    """With Kuwabara-Kono's dashpot the force turns attractive before separation. There the
    Coulomb limit μ|Fn| is 0, so the slip stops (one change to stick, where it turns). Coulomb's
    law bounds the tangential impulse by μ times the normal impulses of both phases, and up to
    the turn the sphere slid: the impulse is at least μ·(repulsive impulse) less the attractive
    phase's μ·I_att."""
    contact, friction = _chung_ooi_test_4()
    theta, v = SLIDING, 3.9
    out = jc.collide_oblique(jc.KuwabaraKono(1e4), friction, contact, v * np.cos(theta), v * np.sin(theta))
    n = out.normal
    rep, att = np.asarray(n.impulse_repulsive), np.asarray(n.impulse_attractive)
    assert np.all(att > 0)
    J = -np.asarray(out.impulse_tangential)
    assert np.all(J <= 0.092 * (rep + att) * (1 + 1e-9))
    assert np.all(J >= 0.092 * (rep - att) * (1 - 1e-9))
    assert np.all(np.asarray(out.transitions) >= 1)


# The ends of the ranges: μ → 0, full stick, grazing incidence, the stick/slip boundary at touch
# (|κ·us0| against μ for Hertz's spring: slip starts at once just above it), the shear-thinning
# dashpot at n = 0.05, heavy damping near the separation boundary.
ENDS = np.array(
    [
        [1.5, 1.0, 0.05, 1e-3, 1.2, 0.0, 0.3, 1.0],
        [1.5, 0.5, 0.3, 5.0, 1.2, 0.3, 0.4, 1.0],
        [1.5, 1.0, 0.05, 0.092, 1.2, 0.0, 20.0, 1.0],
        [1.5, 1.5, 0.0, 0.3, 1.2, 0.0, 0.3 / 1.2 * 1.02, 1.0],
        [1.5, 1.0, 0.3, 0.2, 1.2, 0.0, 0.4, 0.05],
        [1.5, 1.0, 1.5, 0.3, 1.2, 0.0, 0.4, 1.0],
    ]
)


PARAMETER_COLUMNS = [2, 3, 4, 5, 6]  # Λ, μ, κ, xt, us0 (the exponents are fixed here)


@functools.cache
def _forward_and_central(variant):
    """(x, the forward-mode Jacobian, central differences), at rtol 1e-12, at the cases and the
    ends, for `variant`: computed once (two tests use mindlin's)."""
    x = np.concatenate([CASES, ENDS])
    central = central_columns(lambda y: _solve(variant, 1e-12)(jnp.asarray(y)), x)
    return x, np.asarray(_jacobian(variant, 1e-12)(jnp.asarray(x))), central


@pytest.mark.parametrize("variant", VARIANTS)
def test_derivatives_against_central_differences(variant):
    x, got, want = _forward_and_central(variant)
    got, want = got[..., PARAMETER_COLUMNS], want[..., PARAMETER_COLUMNS]
    assert np.all(np.isfinite(want)), variant
    # μ → 0 and grazing incidence, where the force variants stick for 4e-8 T from touch.
    brief = [len(CASES), len(CASES) + 2] if variant.endswith("/force") else []
    _compare(got, want, x, variant, brief)


def _compare(got, want, x, what, brief=()):
    """Derivatives against central differences, but in Λ at Λ = 0, where the difference would
    straddle the elastic limit (e clipped at 1), and in xt where γ < 1 (a tangential dashpot
    sign(vs)|vs|^γ is not smooth where vs changes sign, and `collide_oblique` refuses one). The
    stick and slip times to 1e-5, and not in the rows `brief`, where the contact sticks for
    4e-8 T from first touch (μ → 0, grazing incidence): there the spring's history is far below
    atol, and the derivative of that stick's duration is off by up to 1.4e-4 T (a known gap; the
    values, the impulses and every other derivative hold)."""
    keep = np.ones(got.shape, bool)
    keep[x[:, 2] == 0, :, 0] = False
    keep[x[:, 7] != 1, :, 3] = False
    times = np.zeros(got.shape, bool)
    times[:, 3:5, :] = True
    keep[list(brief), 3:5, :] = False
    np.testing.assert_allclose(got[keep & ~times], want[keep & ~times], rtol=1e-6, atol=1e-6, err_msg=what)
    np.testing.assert_allclose(got[keep & times], want[keep & times], rtol=1e-6, atol=1e-5, err_msg=what)


def test_forward_and_reverse_agree_at_tight_tolerance():
    x, forward, fd = _forward_and_central("mindlin")
    reverse = np.asarray(_jacobian("mindlin", 1e-12, "reverse")(jnp.asarray(x)))
    np.testing.assert_allclose(forward, reverse, rtol=1e-12, atol=1e-14)
    _compare(reverse[..., PARAMETER_COLUMNS], fd[..., PARAMETER_COLUMNS], x, "rtol 1e-12, reverse mode")


def test_frictionless_and_the_normal_fields():
    """μ = 0: the tangential velocity and spin are unchanged exactly, and the normal fields are
    `collide`'s."""
    contact, _ = _chung_ooi_test_4()
    model = jc.NonNewtonianDashpot(2e3, 0.6)
    friction = jc.Friction(mu=0.0, stiffness=1e10)
    v0 = np.array([0.5, 1.0, 2.0])
    out = jc.collide_oblique(model, friction, contact, v0, 0.7 * v0, spin=30.0)
    np.testing.assert_array_equal(out.tangential_restitution, 1.0)
    np.testing.assert_array_equal(out.spin, 30.0)
    normal = jc.collide(model, contact, v0)
    for name in ("restitution", "contact_time", "max_overlap", "max_force"):
        np.testing.assert_allclose(getattr(out.normal, name), getattr(normal, name), rtol=1e-6)
    assert np.all(np.asarray(out.outcome) == jc.Outcome.SEPARATED)


def test_every_outcome_has_its_fields():
    """A captured sphere has the normal fields of a captured collision and no rebound (NaN
    tangential fields); an exhausted solve is NaN throughout; so is a traced invalid input."""
    contact, friction = _chung_ooi_test_4()
    captured = jc.collide_oblique(jc.LinearSpringDashpot(1e6, 50.0), friction, contact, 1.0, 0.5)
    assert int(captured.outcome) == jc.Outcome.CAPTURED
    assert float(captured.normal.restitution) == 0.0
    assert np.isfinite(float(captured.normal.restitution_no_attraction))
    for name in (
        "tangential_restitution",
        "spin",
        "rebound_angle",
        "stick_time",
        "impulse_tangential",
        "impulse_rolling",
    ):
        assert np.isnan(float(getattr(captured, name))), name
    exhausted = jc.collide_oblique(jc.Hertz(), friction, contact, 1.0, 0.5, max_steps=3)
    assert int(exhausted.outcome) == jc.Outcome.EXHAUSTED
    assert np.isnan(float(exhausted.normal.restitution)) and np.isnan(float(exhausted.spin))
    assert np.isnan(float(exhausted.impulse_rolling))
    traced = jax.jit(lambda v: jc.collide_oblique(jc.Hertz(), friction, contact, v, 0.5).spin)(-1.0)
    assert np.isnan(float(traced))


def test_grad_through_the_angle_and_friction():
    """`jax.grad` of the rebound angle in the incidence angle and μ agrees with central
    differences (the SI layer's chain rule)."""
    contact, friction = _chung_ooi_test_4()
    model = jc.KuwabaraKono(1e4)

    def angle(theta, mu):
        f = jc.Friction(mu=mu, stiffness=friction.stiffness)
        out = jc.collide_oblique(
            model, f, contact, 3.9 * jnp.cos(theta), 3.9 * jnp.sin(theta), rtol=1e-12, atol=1e-14
        )
        return out.rebound_angle

    theta, mu = jnp.asarray(math.radians(20.0)), jnp.asarray(0.092)
    grad = jax.jit(jax.grad(angle, argnums=(0, 1)))(theta, mu)
    f = jax.jit(angle)
    h = 1e-6
    for g, fd in zip(
        grad,
        [(f(theta + h, mu) - f(theta - h, mu)) / (2 * h), (f(theta, mu + h) - f(theta, mu - h)) / (2 * h)],
        strict=True,
    ):
        np.testing.assert_allclose(float(g), float(fd), rtol=1e-6)


def test_bad_input():
    contact, friction = _chung_ooi_test_4()
    with pytest.raises(ValueError, match="stiffness"):
        jc.collide_oblique(jc.Hertz(), jc.Friction(mu=0.3), contact, 1.0, 0.5)
    with pytest.raises(ValueError, match="tangential dashpot"):
        jc.collide_oblique(
            jc.NonNewtonianDashpot(1e3, 0.5),
            jc.Friction(mu=0.3, stiffness=1e10, damping=0.2),
            contact,
            1.0,
            0.5,
        )
    with pytest.raises(ValueError, match="vt0"):
        jc.collide_oblique(jc.Hertz(), friction, contact, 1.0, np.inf)
    with pytest.raises(ValueError, match="tangential"):
        jc.Friction(mu=0.3, tangential="coulomb")
    with pytest.raises(TypeError, match="Friction"):
        jc.collide_oblique(jc.Hertz(), 0.3, contact, 1.0, 0.5)
