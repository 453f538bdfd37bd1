"""Numerical convergence: restitution and contact time converge to an independent reference (scipy
DOP853 at rtol 1e-13) as rtol tightens from 1e-6 to 1e-11, in proportion to the tolerance, with step
counts growing as the fifth-order method's rtol^(-1/5); the default tolerance gives the accuracy
the README states."""

import diffrax
import numpy as np

from helpers import reference_collision
import jaxcontact as jc

V = np.array([0.5, 1.5, 2.5])
RTOLS = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11])


def _slope(x, y):
    return np.polyfit(np.log10(x), np.log10(y), 1)[0]


def test_convergence_as_rtol_tightens(materials):
    contact = jc.Contact.sphere_wall(materials["BR"], materials["SS"])
    model = jc.NonNewtonianDashpot(1.62e5, 1.30)  # Table 3, brass
    ref = [
        reference_collision(
            float(contact.mass), float(contact.hertz_stiffness), 4 * np.pi * 1.62e5, 1.5, 1.0, 1.30, v, 1e-13
        )
        for v in V
    ]
    e_ref = np.array([r.restitution for r in ref])
    t_ref = np.array([r.contact_time for r in ref])
    errors, times, steps = [], [], []
    for rtol in RTOLS:  # the tolerances are traced: one compilation for the whole ladder
        out = jc.collide(
            model, contact, V, rtol=rtol, atol=rtol * 1e-2, max_steps=4096, solver=diffrax.Dopri5()
        )
        errors.append(np.max(np.abs(np.asarray(out.restitution) - e_ref)))
        times.append(np.max(np.abs(np.asarray(out.contact_time) / t_ref - 1)))
        steps.append(np.mean(np.asarray(out.num_steps)))
    errors, times, steps = map(np.array, (errors, times, steps))
    # Tolerance proportionality: the global error falls about as fast as rtol.
    assert 0.7 < _slope(RTOLS, errors) < 1.3, errors
    assert 0.7 < _slope(RTOLS, times) < 1.3, times
    # Fifth order: each decade of rtol costs a factor 10^(1/5) = 1.58 in steps.
    assert -0.3 < _slope(RTOLS, steps) < -0.15, steps
    assert np.all(np.diff(steps) > 0)
    # At the defaults (rtol 1e-8, atol 1e-10, Dopri5: this ladder's third rung) the README promises
    # restitution within about 2e-8 of exact. Measured (x86_64): e off by at most 1.6e-8 (brass at
    # 2.5 m/s), the contact time by 1.6e-8 relative; the bounds are 3 times those.
    default = list(RTOLS).index(1e-8)
    assert errors[default] < 5e-8, errors
    assert times[default] < 5e-8, times
