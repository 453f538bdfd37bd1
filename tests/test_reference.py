"""Every model, several materials, sphere/sphere and sphere/wall: against scipy's DOP853 at tight
tolerance (tests/helpers.py), field by field."""

import numpy as np
import pytest

from helpers import FLOAT_FIELDS, hertz_stiffness, reference_collision, TIGHT
import jaxcontact as jc

V = np.array([0.3, 1.0, 2.6])


def _models(contact):
    return {
        "nonnewtonian": (jc.NonNewtonianDashpot(1.62e5, 1.30), 1.5, 1.0, 1.30, 4 * np.pi * 1.62e5),
        "shear-thinning": (jc.NonNewtonianDashpot(5.06e3, 0.66), 1.5, 1.0, 0.66, 4 * np.pi * 5.06e3),
        "hertz": (jc.Hertz(), 1.5, 0.0, 1.0, 0.0),
        "lee-herrmann": (jc.LeeHerrmann(3.0), 1.5, 0.0, 1.0, 3.0),
        "kuwabara-kono": (jc.KuwabaraKono(4.0e3), 1.5, 0.5, 1.0, 4.0e3),
        "tsuji": (jc.Tsuji(60.0), 1.5, 0.25, 1.0, 60.0),
        "power-law": (jc.PowerLaw(1.5, 0.75, 1.2, 2.0e4), 1.5, 0.75, 1.2, 2.0e4),
    }


CONTACTS = {
    "BR on SS wall": lambda m: jc.Contact.sphere_wall(m["BR"], m["SS"]),
    "NY on SS wall": lambda m: jc.Contact.sphere_wall(m["NY"], m["SS"]),
    "Al and GB spheres": lambda m: jc.Contact.sphere_sphere(m["Al"], m["GB"]),
}
FIELDS = list(FLOAT_FIELDS)


@pytest.mark.parametrize("contact_name", list(CONTACTS))
@pytest.mark.parametrize("model_name", list(_models(None)))
def test_against_scipy(materials, contact_name, model_name):
    contact = CONTACTS[contact_name](materials)
    model, alpha, beta, gamma, damping = _models(contact)[model_name]
    out = jc.collide(model, contact, V, **TIGHT)
    assert np.all(out.separated)
    for i, v0 in enumerate(V):
        ref = reference_collision(
            float(contact.mass), hertz_stiffness(contact), damping, alpha, beta, gamma, v0
        )
        for field in FIELDS:
            expected = getattr(ref, field)
            scale = float(contact.mass) * v0 if field.startswith("impulse") else abs(expected)
            np.testing.assert_allclose(
                getattr(out, field)[i], expected, rtol=0, atol=1e-8 * scale, err_msg=f"{field} at v0={v0}"
            )


def test_linear_spring_dashpot_against_scipy(materials):
    contact = CONTACTS["Al and GB spheres"](materials)
    k, c = 3.0e6, 2.0
    out = jc.collide(jc.LinearSpringDashpot(k, c), contact, V, **TIGHT)
    for i, v0 in enumerate(V):
        ref = reference_collision(float(contact.mass), k, c, 1.0, 0.0, 1.0, v0)
        for field in FIELDS:
            np.testing.assert_allclose(getattr(out, field)[i], getattr(ref, field), rtol=1e-8, err_msg=field)
