"""A `Calibration` through strict JSON and back (`to_dict`, `from_dict`), and the identifiability
design grid against an independent construction."""

import json

import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np
import pytest

import jaxcontact as jc


@pytest.fixture(scope="module")
def calibration():
    """A real small fit: Kuwabara-Kono to restitution generated from a known Kuwabara-Kono."""
    mats = jc.materials()
    contact = jc.Contact.sphere_wall(mats["LCS"], mats["SS"])
    truth = jc.KuwabaraKono.from_restitution(0.85, 1.5, contact)
    v0 = np.linspace(0.8, 2.6, 6)
    e = jc.collide(truth, contact, v0, method="master").restitution
    start = jc.KuwabaraKono(2.0 * float(truth.damping))
    return truth, jc.calibrate(start, contact, v0, e, method="lm")


def _assert_same(a: jc.Calibration, b: jc.Calibration):
    leaves_a, tree_a = jtu.tree_flatten(a)
    leaves_b, tree_b = jtu.tree_flatten(b)
    assert tree_a == tree_b  # classes, static fields (names, method), None leaves
    for x, y in zip(leaves_a, leaves_b, strict=True):
        x, y = np.asarray(x), np.asarray(y)
        assert x.dtype == y.dtype and x.shape == y.shape
        np.testing.assert_array_equal(x, y)  # NaN equals NaN here


def _round_trip(cal):
    text = json.dumps(cal.to_dict(), allow_nan=False)
    return jc.Calibration.from_dict(json.loads(text)), json.loads(text)


def test_round_trip_of_a_real_calibration(calibration):
    truth, cal = calibration
    assert bool(cal.converged)
    back, d = _round_trip(cal)
    _assert_same(cal, back)
    assert isinstance(back.model, jc.KuwabaraKono) and back.loss.ndim == 0
    assert d["model"] == "KuwabaraKono" and d["names"] == ["log_damping"] and d["method"] == "lm"
    assert d["sigma"] is None  # no σ given: NaN throughout, written as one null
    assert d["contact"]["mass_kg"] == pytest.approx(float(cal.contact.mass), rel=0)
    assert d["parameters"]["damping"]["value"] == pytest.approx(float(truth.damping), rel=1e-4)
    assert d["converged"] and d["rms_restitution"] < 1e-5
    # The loss history is NaN after the last iteration: null in the file.
    assert d["loss_history"][int(cal.num_steps) :] == [None] * (len(d["loss_history"]) - int(cal.num_steps))


def test_round_trip_of_non_finite_values(calibration):
    _, cal = calibration
    # As for data that do not identify the parameters: infinite covariance; and a σ per point.
    odd = eqx.tree_at(
        lambda c: (c.covariance, c.sigma, c.loss),
        cal,
        (jnp.full_like(cal.covariance, jnp.inf), jnp.full_like(cal.sigma, 0.01), jnp.asarray(-jnp.inf)),
    )
    back, d = _round_trip(odd)
    _assert_same(odd, back)
    assert d["covariance"] == [["inf"]] and d["loss"] == "-inf" and d["sigma"] == [0.01] * 6
    assert d["parameters"]["damping"]["standard_error"] == "inf"


def test_from_dict_rejects_what_to_dict_did_not_write(calibration):
    d = calibration[1].to_dict()
    with pytest.raises(ValueError, match="unknown model class 'Nope'"):
        jc.Calibration.from_dict(d | {"model": "Nope"})
    with pytest.raises(ValueError, match="'residuals'"):
        jc.Calibration.from_dict({k: v for k, v in d.items() if k != "residuals"})


def test_design_grid_against_numpy():
    v_min, v_max, points, size = 0.1, 10.0, 5, 7
    grid = jc.design_grid(v_min, v_max, points, size=size)
    v = np.exp(np.linspace(np.log(v_min), np.log(v_max), size))
    np.testing.assert_allclose(grid.velocities, v, rtol=1e-13)
    assert grid.designs.shape == (size, size, points) and grid.valid.shape == (size, size)
    for i in range(size):
        for j in range(size):
            high = v[j] if v[j] > v[i] * 1.0001 else v[i] * 1.0001
            expected = v[i] * (high / v[i]) ** (np.arange(points) / (points - 1))
            np.testing.assert_allclose(grid.designs[i, j], expected, rtol=1e-13)
            # The grid's ratio is 100**(1/6) > 1.01, so exactly the designs above the diagonal span.
            assert grid.valid[i, j] == (j > i)


@pytest.mark.parametrize(
    "args", [(1.0, 1.0, 5), (2.0, 1.0, 5), (0.0, 1.0, 5), (0.1, np.inf, 5), (0.1, 1.0, 1), (0.1, 1.0, 2.5)]
)
def test_design_grid_rejects_bad_input(args):
    with pytest.raises(ValueError):
        jc.design_grid(*args)
