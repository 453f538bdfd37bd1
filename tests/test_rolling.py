"""Rolling resistance (LAMMPS's SDS model) in `collide_oblique`: against an independent scipy
solve (tests/oblique_reference.py), against its sliding limit in SI units (both channels slipping
throughout: closed forms for the spin, the impulses and their derivatives), μr → 0 against no
rolling resistance, and exact derivatives against central differences of tight solves at the
ends of its range, in both modes.

The dimensionless tests pass the exponents and the tangential variant as arrays, so that one
compile covers every normal model and variant, as in tests/test_oblique.py."""

import dataclasses
import functools

from chung_ooi_cases import AL_ALLOY_33, ALUMINA, rigid_plane, star, tsuji
import jax
import jax.numpy as jnp
import numpy as np
from oblique_reference import oblique_reference, Rolling
import pytest

from helpers import central_columns
import jaxcontact as jc
from jaxcontact._solve.oblique import solve_oblique
from jaxcontact._solve.options import SolverOptions
from jaxcontact._solve.problem import Scaled
from jaxcontact._solve.tangential import ScaledOblique

VARIANTS = ("mindlin", "mindlin/force", "mindlin_rescale", "mindlin_rescale/force", "linear_history")
CHI = 3.5
WALL = (-2.5, 2.5)  # (χsr, χrr) of a sphere on a wall
EQUAL = (0.0, 0.625)  # ... and of two equal spheres
# Cases: (α, β, Λ, μ, κ, xt, us0, γ, μr, κr, Γr, vr0, χsr, χrr).
CASES = np.array(
    [
        # Hertz with a linear dashpot, no spin: the rolling sticks from touch, moved by J alone.
        [1.5, 1.0, 0.05, 0.092, 1.2, 0.0, 0.3, 1.0, 0.05, 2.0, 0.0, 0.0, *WALL],
        # ... with a spin against the slip: the rolling slips from touch, then sticks.
        [1.5, 1.0, 0.05, 0.3, 1.2, 0.0, 0.3, 1.0, 0.05, 2.0, 0.0, -0.3, *WALL],
        # Kuwabara-Kono's δ^(1/2) dashpot with both dashpots: the rolling dashpot's force is above
        # the limit at touch, which grows faster than the spring: stick at once.
        [1.5, 0.5, 0.3, 0.2, 1.2, 0.3, 0.4, 1.0, 0.1, 1.0, 0.05, -0.2, *WALL],
        # The linear spring-dashpot (a force at touch).
        [1.0, 0.0, 0.2, 0.2, 2.0, 0.3, 0.4, 1.0, 0.1, 1.0, 0.01, 0.3, *WALL],
        # Two equal spheres, elastic (the channels do not couple).
        [1.5, 1.0, 0.0, 0.3, 1.14, 0.0, 0.035, 1.0, 0.02, 0.5, 0.0, 0.1, *EQUAL],
        # No sliding friction, the rolling slipping throughout.
        [1.5, 1.0, 0.0, 0.0, 1.14, 0.0, 0.5, 1.0, 0.05, 50.0, 0.0, -0.5, *WALL],
    ]
)
# The range's ends: μr → 0, μr large (the rolling sticks until the limit vanishes towards
# separation), heavy rolling damping.
ENDS = np.array(
    [
        [1.5, 0.5, 0.3, 0.2, 1.2, 0.3, 0.4, 1.0, 1e-4, 1.0, 0.0, -0.2, *WALL],
        [1.5, 1.0, 0.05, 0.3, 1.2, 0.0, 0.3, 1.0, 5.0, 2.0, 0.0, 0.0, *WALL],
        [1.5, 0.5, 0.3, 0.2, 1.2, 0.3, 0.4, 1.0, 0.1, 1.0, 1.0, -0.2, *WALL],
    ]
)
# The normal model's ends, for the derivatives (the reference's dashpot is linear in u): the
# power-law index n = 0.05, and heavy damping (Λ = 1.5), with a rolling dashpot on.
NORMAL_ENDS = np.array(
    [
        [1.5, 1.0, 0.3, 0.2, 1.2, 0.0, 0.4, 0.05, 0.05, 2.0, 0.02, -0.2, *WALL],
        [1.5, 1.0, 1.5, 0.3, 1.2, 0.0, 0.4, 1.0, 0.05, 2.0, 0.02, -0.2, *WALL],
    ]
)
FIELDS = ("restitution", "impulse", "slip_end", "stick_time", "slip_time", "rolling_impulse")
PARAMETER_COLUMNS = [3, 4, 8, 9, 10, 11]  # μ, κ, μr, κr, Γr, vr0


def _problem(x, variant):
    alpha, beta, lam, mu, kappa, xt, us0, gamma, mur, kr, gr, vr0, csr, crr = (x[i] for i in range(14))
    normal = Scaled(alpha, beta, gamma, lam, radius=True)
    return ScaledOblique(
        normal,
        mu,
        kappa,
        xt,
        us0,
        jnp.asarray(CHI, x.dtype),
        "traced",
        variant,
        rolling_mu=mur,
        rolling_kappa=kr,
        rolling_damping=gr,
        rolling_slip=vr0,
        coupling=csr,
        rolling_chi=crr,
    )


def _fields(x, variant):
    options = SolverOptions(rtol=1e-12, atol=1e-14, max_steps=8192).traced(jnp.float64)
    out = solve_oblique(_problem(x, variant), options, jnp.float64)
    return jnp.stack([getattr(out.normal, f) if f == "restitution" else getattr(out, f) for f in FIELDS])


@functools.cache
def _compiled(mode=None):
    if mode == "forward":
        one = jax.jacfwd(_fields)
    elif mode == "reverse":
        one = jax.jacrev(_fields)
    else:
        one = _fields
    return jax.jit(jax.vmap(one, in_axes=(0, None)))


def _solve(variant, mode=None):
    return lambda x: _compiled(mode)(x, jnp.asarray(VARIANTS.index(variant)))


def _reference(x, variant):
    alpha, beta, lam, mu, kappa, xt, us0, _, mur, kr, gr, vr0, csr, crr = x
    ref = oblique_reference(
        alpha, beta, lam, mu, kappa, xt, us0, CHI, variant, rolling=Rolling(mur, kr, gr, vr0, csr, crr)
    )
    return [getattr(ref, f) for f in FIELDS]


@pytest.mark.parametrize("variant", VARIANTS)
def test_against_scipy(variant):
    """Every case and end against the reference, and the rolling resistance acts in each (its
    impulse is not 0: with μr large it still slips as the limit μr·|f| vanishes towards
    separation, where its spring still carries a force)."""
    x = np.concatenate([CASES, ENDS])
    got = np.asarray(_solve(variant)(jnp.asarray(x)))
    for row, xx in zip(got, x, strict=True):
        want = _reference(xx, variant)
        np.testing.assert_allclose(row, want, rtol=1e-8, atol=1e-9, err_msg=f"{variant} at {xx}")
    assert np.all(np.abs(got[:, 5]) > 1e-2 * x[:, 8])


@functools.cache
def _forward_and_central(variant):
    x = np.concatenate([CASES, ENDS, NORMAL_ENDS])
    central = central_columns(lambda y: _solve(variant)(jnp.asarray(y)), x)
    return x, np.asarray(_solve(variant, "forward")(jnp.asarray(x))), central


def _compare(got, want, keep, what):
    """The values and impulses to 1e-6, the stick and slip times to 1e-5 (as in
    tests/test_oblique.py), where `keep`."""
    times = np.zeros(got.shape, bool)
    times[:, 3:5, :] = True
    np.testing.assert_allclose(got[keep & ~times], want[keep & ~times], rtol=1e-6, atol=1e-6, err_msg=what)
    np.testing.assert_allclose(got[keep & times], want[keep & times], rtol=1e-6, atol=1e-5, err_msg=what)


@pytest.mark.parametrize("variant", ["mindlin", "mindlin_rescale/force", "linear_history"])
def test_derivatives_against_central_differences(variant):
    x, got, want = _forward_and_central(variant)
    got, want = got[..., PARAMETER_COLUMNS], want[..., PARAMETER_COLUMNS]
    # Not in μ at μ = 0 nor in Γr at Γr = 0, where a central difference would leave the range.
    keep = np.ones(got.shape, bool)
    keep[x[:, 3] == 0, :, 0] = False
    keep[x[:, 10] == 0, :, 4] = False
    assert np.all(np.isfinite(want[keep])), variant
    _compare(got, want, keep, variant)


def test_forward_and_reverse_agree():
    x, forward, fd = _forward_and_central("mindlin")
    reverse = np.asarray(_solve("mindlin", "reverse")(jnp.asarray(x)))
    np.testing.assert_allclose(forward, reverse, rtol=1e-12, atol=1e-14)


# SI units: an aluminium-alloy sphere spinning onto a rigid plane at 0.2 m/s (Chung & Ooi's test
# 6), elastic Hertz, with a stiff rolling spring: both channels slip from touch to separation.
BALL, PLANE = rigid_plane(AL_ALLOY_33)
CONTACT = jc.Contact.sphere_wall(BALL, PLANE)
V0 = 0.2
SPINS = np.array([30.0, 60.0, -45.0])  # rad/s


def _friction(mu, rolling_mu, rolling_stiffness=1e7, rolling_damping=0.0):
    return jc.Friction(
        mu=jnp.asarray(mu),
        stiffness=jnp.asarray(8 * star(BALL)[1]),
        rolling_mu=jnp.asarray(rolling_mu),
        rolling_stiffness=jnp.asarray(rolling_stiffness),
        rolling_damping=jnp.asarray(rolling_damping),
    )


def test_sliding_limit_with_rolling_resistance():
    """Where both slip throughout an elastic impact, the normal impulse is 2·m·v0 and each
    channel's force is its μ times the normal force: ω = ω0 - sign(ω0)·5·(μ + μr)·v0/R,
    vt = -sign(ω0)·2·μ·v0, Jr = sign(ω0)·2·μr·m·v0; and d ω/d μr = -sign(ω0)·5·v0/R (forward mode)."""
    radius, mass, sign = BALL.radius, float(CONTACT.mass), np.sign(SPINS)
    for mu in (0.0, 0.1):
        out = jc.collide_oblique(tsuji(), _friction(mu, 0.05), CONTACT, V0, 0.0, SPINS, rtol=1e-10)
        np.testing.assert_allclose(out.spin, SPINS - sign * 5 * (mu + 0.05) * V0 / radius, rtol=1e-10)
        np.testing.assert_allclose(out.tangential_velocity, -sign * 2 * mu * V0, atol=1e-11 * V0)
        np.testing.assert_allclose(out.impulse_rolling, sign * 2 * 0.05 * mass * V0, rtol=1e-9)
        np.testing.assert_allclose(out.normal.restitution, 1.0, rtol=1e-9)

    def spin(rolling_mu):
        fr = _friction(0.1, rolling_mu)
        return jc.collide_oblique(tsuji(), fr, CONTACT, V0, 0.0, SPINS, rtol=1e-10).spin

    # (Reverse mode: `test_forward_and_reverse_agree`, one compile fewer here.)
    np.testing.assert_allclose(jax.jacfwd(spin)(jnp.asarray(0.05)), -sign * 5 * V0 / radius, rtol=1e-8)


def test_no_rolling_resistance_at_mu_r_zero():
    """μr = 0 (its spring and dashpot on, a rolling velocity at touch) is no rolling resistance:
    every field as without it, and Jr = 0."""
    kwargs = dict(rtol=1e-10)
    vt = np.array([0.0, 0.05, 0.3])
    none = jc.collide_oblique(
        tsuji(), jc.Friction(mu=0.4, stiffness=8 * star(BALL)[1]), CONTACT, V0, vt, 20.0, **kwargs
    )
    zero = jc.collide_oblique(tsuji(), _friction(0.4, 0.0, 1e5, 1e-3), CONTACT, V0, vt, 20.0, **kwargs)
    for name in ("tangential_velocity", "slip_velocity", "spin", "rebound_angle", "stick_time"):
        np.testing.assert_allclose(
            getattr(zero, name), getattr(none, name), rtol=1e-9, atol=1e-12, err_msg=name
        )
    np.testing.assert_array_equal(zero.impulse_rolling, 0.0)
    np.testing.assert_array_equal(none.impulse_rolling, 0.0)


def test_captured_and_bad_input():
    """A captured collision has NaN in every tangential float field, Jr included (an exhausted
    one: tests/test_oblique.py); a rolling stiffness without μr is refused."""
    ball, plane = rigid_plane(ALUMINA)
    fr = dataclasses.replace(_friction(0.3, 0.05), stiffness=jnp.asarray(8 * star(ball)[1]))
    contact = jc.Contact.sphere_wall(ball, plane)
    out = jc.collide_oblique(jc.LinearSpringDashpot(1e6, 50.0), fr, contact, 1.0, 0.5, 5.0)
    assert int(out.outcome) == jc.Outcome.CAPTURED
    assert np.isnan(out.impulse_rolling) and np.isnan(out.spin)
    with pytest.raises(ValueError, match="rolling_stiffness"):
        jc.Friction(mu=0.3, stiffness=1.0, rolling_stiffness=1e5)
