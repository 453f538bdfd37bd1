"""Calibration of soft, shear-thinning spheres (n < 0.4), whose derivatives through the turn at
maximum compression were once silently zero (issue 22): polypropylene, Table 3's μ = 5.39e3 and
n = 0.21 with the reproduction's assumed elastic constants, by Levenberg-Marquardt and by optax; and
four more soft spheres in one batch. The data are noise-free restitution from scipy's DOP853
(tests/helpers.py), an independent reference, not from the code under test."""

import math

import numpy as np
import pytest

from helpers import effective, reference_collision
import jaxcontact as jc

PP_V = np.linspace(0.3, 3.0, 8)  # m/s
# Hidden soft spheres on a steel plate: (sphere (E Pa, ν, ρ kg/m³, R m), μ, n). Made-up materials for
# the test, not data.
SOFT = [
    ((2.0e9, 0.40, 1150.0, 1.0e-3), 2.0e3, 0.16),
    ((1.0e10, 0.35, 2500.0, 2.5e-3), 3.0e4, 0.19),
    ((3.0e8, 0.45, 950.0, 3.0e-3), 4.0e2, 0.21),
    ((2.0e11, 0.30, 7800.0, 0.5e-3), 1.0e5, 0.23),
]
STEEL_PLATE = (1.93e11, 0.29)


def _reference_restitution(mass, radius, modulus, mu, n, v0):
    stiffness = 4.0 / 3.0 * modulus * math.sqrt(radius)
    return np.array(
        [reference_collision(mass, stiffness, 4 * math.pi * mu, 1.5, 1.0, n, v).restitution for v in v0]
    )


@pytest.fixture(scope="module")
def polypropylene(materials):
    """PP on the SS plate: contact, Table 3 model, and its noise-free restitution at PP_V."""
    contact = jc.Contact.sphere_wall(jc.assumed_materials("particle/wall")["PP"], materials["SS"])
    true = jc.particle_wall_parameters()["PP"].model()
    properties = (contact.mass, contact.radius, contact.modulus, true.mu, true.n)
    e = _reference_restitution(*(float(x) for x in properties), PP_V)
    return contact, true, e


@pytest.mark.parametrize("method", ["lm", "optax"])
def test_recovers_polypropylene_from_a_start_twice_off(polypropylene, method):
    contact, true, e = polypropylene
    assert 0.5 < e.min() < e.max() < 0.9, e  # a soft, lossy sphere whose e rises with v0
    start = jc.NonNewtonianDashpot(2 * float(true.mu), 2 * float(true.n))
    cal = jc.calibrate(start, contact, PP_V, e, method=method)
    assert bool(cal.converged), cal.reason
    log_mu, n = np.asarray(cal.params)
    assert abs(log_mu - math.log(float(true.mu))) < 1e-4, (method, log_mu)
    assert abs(n - float(true.n)) < 1e-4, (method, n)
    assert float(cal.rms) < 1e-6


def test_recovers_four_soft_spheres_in_one_batch():
    v0 = np.linspace(0.2, 4.0, 10)
    contacts, data, truths = [], [], []
    for sphere, mu, n in SOFT:
        mass, radius, modulus = effective(sphere, STEEL_PLATE)
        contacts.append(jc.Contact(mass, radius, modulus))
        data.append(_reference_restitution(mass, radius, modulus, mu, n, v0))
        truths.append((math.log(mu), n))
    starts = [jc.NonNewtonianDashpot(2 * mu, 2 * n) for _, mu, n in SOFT]
    cal = jc.calibrate_batch(starts, contacts, [v0] * len(SOFT), data, method="lm")
    assert bool(np.all(np.asarray(cal.converged))), cal.reason
    np.testing.assert_allclose(np.asarray(cal.params), np.array(truths), rtol=0, atol=1e-4)
