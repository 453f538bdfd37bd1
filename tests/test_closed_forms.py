"""The solve against exact results: LSD, Hertz, Tsuji, the n = 0.4 invariance, momentum (the impulses
against m*·v0·(1 + e) and against quadratures of the force)."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import hertz_contact_time_factor, hertz_stiffness, reference_collision, TIGHT, VELOCITIES
import jaxcontact as jc

WIDE = np.array([0.01, 0.1, 1.0, 10.0])


@pytest.fixture(scope="module")
def wall_contact(materials):
    return jc.Contact.sphere_wall(materials["SS"], materials["SS"])


@pytest.mark.parametrize("e", [0.3, 0.7, 0.95])
def test_linear_spring_dashpot(wall_contact, e):
    k = 2.0e6
    model = jc.LinearSpringDashpot.from_restitution(e, k, wall_contact)
    out = jc.collide(model, wall_contact, VELOCITIES, **TIGHT)
    m, c = float(wall_contact.mass), float(model.damping)
    zeta = c / (2 * math.sqrt(m * k))
    omega = math.sqrt(k / m - (c / (2 * m)) ** 2)
    np.testing.assert_allclose(
        out.restitution, math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rtol=1e-10
    )
    np.testing.assert_allclose(out.restitution, e, rtol=1e-10)
    np.testing.assert_allclose(out.contact_time, math.pi / omega, rtol=1e-10)
    assert np.all(out.separated)


def test_hertz(wall_contact, materials):
    for contact in [wall_contact, jc.Contact.sphere_sphere(materials["BR"], materials["NY"])]:
        out = jc.collide(jc.Hertz(), contact, VELOCITIES, **TIGHT)
        k = 4 / 3 * float(contact.modulus) * math.sqrt(float(contact.radius))
        dmax = (5 * float(contact.mass) * VELOCITIES**2 / (4 * k)) ** 0.4
        np.testing.assert_allclose(out.restitution, 1.0, rtol=1e-10)
        np.testing.assert_allclose(out.max_overlap, dmax, rtol=1e-10)
        np.testing.assert_allclose(
            out.contact_time, hertz_contact_time_factor() * dmax / VELOCITIES, rtol=1e-10
        )
        # The published 7-digit constant agrees with the closed form.
        np.testing.assert_allclose(out.contact_time, 2.943275 * dmax / VELOCITIES, rtol=1e-6)
        np.testing.assert_allclose(out.max_force, k * dmax**1.5, rtol=1e-10)
        np.testing.assert_allclose(out.repulsive_time, out.contact_time, rtol=1e-10)
        np.testing.assert_allclose(out.impulse_attractive, 0.0, atol=1e-12 * float(contact.mass))


@pytest.mark.parametrize("e", [0.5, 0.9])
def test_tsuji_restitution_is_velocity_independent(wall_contact, e):
    model = jc.Tsuji.from_restitution(e, wall_contact)
    out = jc.collide(model, wall_contact, WIDE, **TIGHT)
    # The closed-form inverse is exact (a contact that ends at δ = 0).
    np.testing.assert_allclose(out.restitution, e, rtol=1e-10)
    np.testing.assert_allclose(out.restitution, out.restitution[0], rtol=1e-10)


def test_nonnewtonian_invariance_at_n_04(wall_contact):
    out = jc.collide(jc.NonNewtonianDashpot(1.0e5, 0.4), wall_contact, WIDE, **TIGHT)
    assert 0.2 < out.restitution[0] < 0.99
    np.testing.assert_allclose(out.restitution, out.restitution[0], rtol=1e-10)


@pytest.mark.parametrize("n, sign", [(0.3, 1), (1.5, -1)])
def test_nonnewtonian_trend(wall_contact, n, sign):
    out = jc.collide(jc.NonNewtonianDashpot(1.0e5, n), wall_contact, WIDE, **TIGHT)
    diffs = np.diff(out.restitution)
    assert np.all(sign * diffs > 1e-6), out.restitution


def test_momentum(wall_contact, materials):
    pair = jc.Contact.sphere_sphere(materials["Al"], materials["Al"])
    for contact in [wall_contact, pair]:
        models = [
            jc.NonNewtonianDashpot(1.74e5, 1.48),
            jc.KuwabaraKono(2.0e3),
            # Calibrated per contact by Tsuji's closed form: e = 0.6 on the wall and on the much
            # lighter Al pair alike, so both separate (checked against scipy below).
            jc.Tsuji.from_restitution(0.6, contact),
            jc.LeeHerrmann(0.2),
        ]
        for named in models:
            # As a PowerLaw with array exponents: the same dynamics, and one compilation for all.
            model = jax.tree.map(lambda x: jnp.asarray(x, float), named.as_power_law(contact))
            out = jc.collide(model, contact, VELOCITIES, **TIGHT)
            assert np.all(out.separated)
            if isinstance(named, jc.Tsuji):
                # Independently of the solve: scipy's solve separates (it asserts so) at e = 0.6.
                for v0, e in zip(VELOCITIES, np.asarray(out.restitution), strict=True):
                    ref = reference_collision(
                        float(contact.mass),
                        hertz_stiffness(contact),
                        float(named.damping),
                        1.5,
                        0.25,
                        1.0,
                        v0,
                    )
                    assert ref.restitution == pytest.approx(0.6, abs=1e-8) and e == pytest.approx(
                        0.6, abs=1e-8
                    )
            # Quadrature of the force along the trajectory, by Simpson's rule on a fine grid.
            traj = jc.trajectory(model, contact, VELOCITIES, n=4001, **TIGHT)
            t, f = np.asarray(traj.t), np.asarray(traj.force)
            h = (t[:, -1] - t[:, 0]) / (t.shape[1] - 1)
            simpson = h / 3 * (f[:, 0] + f[:, -1] + 4 * f[:, 1:-1:2].sum(1) + 2 * f[:, 2:-1:2].sum(1))
            net = out.impulse_repulsive - out.impulse_attractive
            # Momentum: ∫F dt over the contact is -m*·v0·(1 + e) (the impulses are magnitudes).
            momentum = float(contact.mass) * VELOCITIES * (1 + np.asarray(out.restitution))
            np.testing.assert_allclose(net, momentum, rtol=1e-9)
            # Simpson is only O(h^1.25) accurate where F ~ t^(1/4) (Tsuji) at first touch.
            np.testing.assert_allclose(-simpson, net, rtol=2e-5)
            # Each phase on its own: the repulsive and attractive parts of the force, by the
            # trapezoidal rule (the kink where F changes sign costs O(h²) of the larger part).
            repulsive = -np.trapezoid(np.minimum(f, 0.0), t, axis=1)
            attractive = np.trapezoid(np.maximum(f, 0.0), t, axis=1)
            np.testing.assert_allclose(out.impulse_repulsive, repulsive, rtol=2e-5)
            np.testing.assert_allclose(out.impulse_attractive, attractive, atol=2e-5 * repulsive.max())
            assert np.all(out.impulse_attractive >= 0) and np.all(out.impulse_repulsive > 0)
