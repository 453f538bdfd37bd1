"""Exact derivatives at the default options, in both modes: every output field with respect to
every model field, every contact field and v0, for every model, against closed forms (Tsuji, the
linear spring-dashpot, Hertz) and central differences of tight (rtol 1e-12) solves, for the
non-Newtonian dashpot over its whole range of n (0.05 to 3, light to heavy damping, up to near the
separation boundary); their convergence as rtol tightens, from 1e-6 to 1e-12, shear-thinning
dashpots included; and a clear error for second derivatives."""

import math
import warnings

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import hertz_contact_time_factor, TIGHT
import jaxcontact as jc

FIELDS = [
    "restitution",
    "contact_time",
    "repulsive_time",
    "max_overlap",
    "impulse_repulsive",
    "impulse_attractive",
    "max_force",
    "restitution_no_attraction",
]
CONTACT = [1.31e-3, 3.1e-3, 44e9]  # m* (kg), R* (m), E* (Pa): a 4 mm steel bead on steel
V = [0.3, 1.7, 4.6]  # m/s
# name: (the model from its parameters, parameter sets in SI units)
CASES = {
    "Tsuji": (lambda p: jc.Tsuji(p[0]), [[400.0]]),
    "KuwabaraKono": (lambda p: jc.KuwabaraKono(p[0]), [[1.0e4]]),
    "LeeHerrmann": (lambda p: jc.LeeHerrmann(p[0]), [[10.0]]),
    "LinearSpringDashpot": (lambda p: jc.LinearSpringDashpot(p[0], p[1]), [[2.0e6, 8.0]]),
    # (μ in N m^-1 (m/s)^-n, n): n from 0.05 to 3; Λ from about 0.01 (e ≈ 0.99) to about 1 (e ≈ 0.2,
    # and n = 0.2 at μ = 6e5 within 20 % of its separation boundary at 0.3 m/s). One compilation.
    "NonNewtonianDashpot": (
        lambda p: jc.NonNewtonianDashpot(p[0], p[1]),
        [
            [1.0e5, 0.05],
            [3.0e5, 0.05],
            [3.0e5, 0.1],
            [1.0e5, 0.2],
            [6.0e5, 0.2],
            [3.0e5, 0.3],
            [3.0e5, 0.45],
            [1.0e6, 0.45],
            [3.0e5, 0.55],
            [1.6e5, 1.4],
            [1.0e6, 3.0],
        ],
    ),
    "Hertz": (lambda p: jc.Hertz(), [[]]),
}


def _function(name, **options):
    """x = (model parameters, m*, R*, E*, v0) ↦ the output fields of one collision."""
    build, params = CASES[name]
    k = len(params[0])

    def fields(x):
        out = jc.collide(build(x[:k]), jc.Contact(x[k], x[k + 1], x[k + 2]), x[k + 3], **options)
        return jnp.stack([getattr(out, f) for f in FIELDS])

    return fields


def _points(name):
    _, params = CASES[name]
    return np.array([p + CONTACT + [v] for p in params for v in V])


_COMPILED = {}


def _derivatives(name):
    """(x, outputs, forward-mode Jacobian, reverse-mode Jacobian) at the default options, central
    differences of tight solves (the Jacobians each (points, fields, inputs)), and the outputs as
    computed under each mode. Computed once per model."""
    if name in _COMPILED:
        return _COMPILED[name]
    x = jnp.asarray(_points(name))
    f = _function(name)
    values = jax.jit(jax.vmap(f))(x)

    def with_values(xi):  # the values computed under differentiation, as the aux output
        y = f(xi)
        return y, y

    forward, forward_values = jax.jit(jax.vmap(jax.jacfwd(with_values, has_aux=True)))(x)
    reverse, reverse_values = jax.jit(jax.vmap(jax.jacrev(with_values, has_aux=True)))(x)
    tight = jax.jit(jax.vmap(_function(name, **TIGHT)))
    h = 1e-5 * x
    steps = jnp.eye(x.shape[1])[None] * h[:, None, :]  # (points, inputs, inputs)
    plus = tight((x[:, None, :] + steps).reshape(-1, x.shape[1])).reshape(x.shape[0], x.shape[1], -1)
    minus = tight((x[:, None, :] - steps).reshape(-1, x.shape[1])).reshape(x.shape[0], x.shape[1], -1)
    central = np.swapaxes(np.asarray((plus - minus) / (2 * h[:, :, None])), 1, 2)
    arrays = (x, values, forward, reverse, central, forward_values, reverse_values)
    _COMPILED[name] = tuple(np.asarray(a) for a in arrays)
    return _COMPILED[name]


def _relative(jac, reference, x, values):
    """|x_j·(J - J_ref)_ij| over each field's scale: the largest of |f_i| and |x_j·J_ref,ij| (the
    attractive impulse, a small difference of two velocities, on the repulsive impulse's)."""
    log_ref = np.abs(reference * x[:, None, :])
    scale = np.maximum(np.abs(values), log_ref.max(axis=2))
    scale[:, FIELDS.index("impulse_attractive")] = scale[:, FIELDS.index("impulse_repulsive")]
    return np.abs((jac - reference) * x[:, None, :]) / scale[:, :, None]


def test_the_non_newtonian_points_separate_over_the_range_of_e():
    """The points above are what they say: separated, from nearly elastic to heavily damped."""
    _, values, *_ = _derivatives("NonNewtonianDashpot")
    e = values[:, FIELDS.index("restitution")]
    assert np.all((e > 0.01) & (e < 1.0)) and e.min() < 0.2 and e.max() > 0.95, e


@pytest.mark.parametrize("name", list(CASES))
def test_both_modes_match_central_differences_of_tight_solves(name):
    """Every field's derivatives (the peak force's too), in both modes, within 1e-6 of central
    differences of tight solves, and the two modes within rounding of each other."""
    x, values, forward, reverse, central, *_ = _derivatives(name)
    assert np.all(np.isfinite(forward)) and np.all(np.isfinite(reverse))
    for jac in (forward, reverse):
        err = _relative(jac, central, x, values)
        assert np.max(err) < 1e-6, (name, np.unravel_index(np.argmax(err), err.shape), np.max(err))
    # The two modes transpose one linear map: they agree to rounding. (Before issue 32 the peak
    # force's did not, under `vmap`: `jnp.max`'s derivative missed the chosen entry by a last bit,
    # at 9 of the dashpot's 33 points, 1 of Lee-Herrmann's.)
    np.testing.assert_allclose(forward, reverse, rtol=1e-9, atol=1e-12 * np.abs(forward).max())


@pytest.mark.parametrize("name", list(CASES))
def test_the_values_under_differentiation_are_the_plain_ones(name):
    """Differentiating does not change the answer: every output computed under `jax.jacfwd` and
    `jax.jacrev` equals the undifferentiated one at the same options, to 1e-9 of its scale."""
    x, values, _, _, central, forward_values, reverse_values = _derivatives(name)
    scale = np.maximum(np.abs(values), np.abs(central * x[:, None, :]).max(axis=2))
    scale[:, FIELDS.index("impulse_attractive")] = scale[:, FIELDS.index("impulse_repulsive")]
    for under in (forward_values, reverse_values):
        err = np.abs(under - values) / scale
        assert np.max(err) < 1e-9, (name, np.unravel_index(np.argmax(err), err.shape), np.max(err))


def _tsuji_restitution(x):
    """Tsuji's exact e = exp(-πζ/√(1-ζ²)), ζ = C/√(5·m*·K), K = 4/3·E*·√R*."""
    damping, mass, radius, modulus, _ = x
    zeta = damping / jnp.sqrt(5.0 * mass * 4.0 / 3.0 * modulus * jnp.sqrt(radius))
    return jnp.exp(-jnp.pi * zeta / jnp.sqrt(1.0 - zeta**2))


def _lsd_exact(x):
    """The linear spring-dashpot's e, contact time, repulsive time and δ_max in closed form."""
    k, c, m, _, _, v0 = x
    omega0 = jnp.sqrt(k / m)
    zeta = c / (2.0 * jnp.sqrt(m * k))
    omega = omega0 * jnp.sqrt(1.0 - zeta**2)
    decay = zeta * omega0
    t_max = jnp.arctan2(omega, decay) / omega
    # The force k·δ + c·v turns attractive where tan(ω t) = -c·ω/(k - c·ζ·ω0).
    t_rep = (jnp.pi - jnp.arctan2(c * omega, k - c * decay)) / omega
    return jnp.stack(
        [
            jnp.exp(-jnp.pi * zeta / jnp.sqrt(1.0 - zeta**2)),
            jnp.pi / omega,
            t_rep,
            v0 / omega * jnp.exp(-decay * t_max) * jnp.sin(omega * t_max),
        ]
    )


def test_tsuji_restitution_derivatives_match_the_closed_form():
    x, values, forward, reverse, *_ = _derivatives("Tsuji")
    exact = np.asarray(jax.vmap(jax.grad(_tsuji_restitution))(jnp.asarray(x)))
    np.testing.assert_allclose(values[:, 0], jax.vmap(_tsuji_restitution)(jnp.asarray(x)), rtol=1e-7)
    for jac in (forward, reverse):
        log_err = np.abs((jac[:, 0] - exact) * x) / values[:, :1]
        assert np.max(log_err) < 1e-6, log_err


def test_linear_spring_dashpot_derivatives_match_the_closed_form():
    x, values, forward, reverse, *_ = _derivatives("LinearSpringDashpot")
    exact = np.asarray(jax.vmap(jax.jacfwd(_lsd_exact))(jnp.asarray(x)))
    np.testing.assert_allclose(values[:, :4], jax.vmap(_lsd_exact)(jnp.asarray(x)), rtol=1e-7)
    for jac in (forward, reverse):
        log_err = np.abs((jac[:, :4] - exact) * x[:, None, :]) / np.abs(values[:, :4, None])
        assert np.max(log_err) < 1e-6, log_err


def test_hertz_derivatives_follow_its_exact_scaling():
    """δ_max = (5m*v0²/4K)^(2/5), t_c ∝ δ_max/v0 and F_max = K·δ_max^(3/2), K = 4/3·E*·√R*: their
    logarithmic derivatives in (m*, R*, E*, v0) are (2/5, -1/5, -2/5, 4/5), (2/5, -1/5, -2/5, -1/5)
    and (3/5, 1/5, 2/5, 6/5); e and e without attraction are 1 at every v0."""
    x, values, forward, reverse, *_ = _derivatives("Hertz")
    m, radius, modulus, v0 = x.T
    dmax = (5 * m * v0**2 / (4 * 4 / 3 * modulus * np.sqrt(radius))) ** 0.4
    np.testing.assert_allclose(values[:, 3], dmax, rtol=1e-7)
    np.testing.assert_allclose(values[:, 1], hertz_contact_time_factor() * dmax / v0, rtol=1e-7)
    stiffness = 4 / 3 * modulus * np.sqrt(radius)
    np.testing.assert_allclose(values[:, FIELDS.index("max_force")], stiffness * dmax**1.5, rtol=1e-7)
    for jac in (forward, reverse):
        log = jac * x[:, None, :]
        np.testing.assert_allclose(
            log[:, 3] / dmax[:, None], np.tile([0.4, -0.2, -0.4, 0.8], (3, 1)), atol=1e-6
        )
        contact_time = values[:, 1, None]
        np.testing.assert_allclose(
            log[:, 1] / contact_time, np.tile([0.4, -0.2, -0.4, -0.2], (3, 1)), atol=1e-6
        )
        np.testing.assert_allclose(jac[:, 0], 0.0, atol=1e-6)  # e = 1 at every v0
        np.testing.assert_allclose(jac[:, FIELDS.index("restitution_no_attraction")], 0.0, atol=1e-6)
        peak = values[:, FIELDS.index("max_force"), None]
        np.testing.assert_allclose(
            log[:, FIELDS.index("max_force")] / peak, np.tile([0.6, 0.2, 0.4, 1.2], (3, 1)), atol=1e-6
        )


# n, μ (N m^-1 (m/s)^-n) on CONTACT: the ladder's shear-thinning dashpots, Λ about 0.2-0.5.
LADDER = [(0.05, 3.0e5), (0.1, 3.0e5), (0.2, 3.0e5), (0.3, 3.0e5), (0.45, 3.0e5)]
LADDER_RTOLS = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12])


def _ladder_fields(theta, v0, **options):
    """θ = (ln μ, n) ↦ every output field of the dashpot's collision on CONTACT at v0."""
    model = jc.NonNewtonianDashpot(jnp.exp(theta[0]), theta[1])
    out = jc.collide(model, jc.Contact(*CONTACT), v0, **options)
    return jnp.stack([getattr(out, f) for f in FIELDS])


@jax.jit
def _ladder_jacobians(thetas, v0, rtol):
    """Forward- and reverse-mode Jacobians at one rtol (traced: one compilation for the ladder)."""
    f = lambda th, v: _ladder_fields(th, v, rtol=rtol, atol=rtol * 1e-2)  # noqa: E731
    return jax.vmap(jax.jacfwd(f))(thetas, v0), jax.vmap(jax.jacrev(f))(thetas, v0)


@jax.jit
def _ladder_central(thetas, v0, h=5e-4):
    """Fourth-order central differences of tight solves (Tsit5, rtol 1e-12) in (ln μ, n), with a
    step large enough that the solve's own error, divided by it, stays near 1e-9."""
    f = jax.vmap(lambda th, v: _ladder_fields(th, v, **TIGHT))

    def column(j):
        d = h * jnp.eye(2)[j]
        g = lambda a: f(thetas + a * d, v0)  # noqa: E731
        return (8 * (g(1.0) - g(-1.0)) - (g(2.0) - g(-2.0))) / (12 * h)

    return jnp.stack([column(0), column(1)], axis=-1)


@pytest.mark.slow
def test_shear_thinning_derivatives_converge_from_rtol_1e_6_to_1e_12():
    """For n from 0.05 to 0.45 the derivatives of every field in both modes converge to central
    differences of tight solves as rtol tightens, at about the rate of the values (once they
    never did: the turn's |u|^(n-1) made the sensitivity solve run out of steps)."""
    thetas = jnp.array([[np.log(mu), n] for n, mu in LADDER for _ in (0, 1)])
    v0 = jnp.array([v for _ in LADDER for v in (0.3, 3.0)])
    central = np.asarray(_ladder_central(thetas, v0))
    values = np.asarray(jax.vmap(lambda th, v: _ladder_fields(th, v, **TIGHT))(thetas, v0))
    scale = np.maximum(np.abs(values), np.abs(central).max(axis=2))[:, :, None]
    scale[:, FIELDS.index("impulse_attractive")] = scale[:, FIELDS.index("impulse_repulsive")]
    errors = []
    for rtol in LADDER_RTOLS:
        forward, reverse = (np.asarray(a) for a in _ladder_jacobians(thetas, v0, rtol))
        assert np.all(np.isfinite(forward)), rtol
        np.testing.assert_allclose(forward, reverse, rtol=1e-9, atol=1e-12 * np.abs(forward).max())
        errors.append(np.max(np.abs(forward - central) / scale))
    errors = np.array(errors)
    assert errors[list(LADDER_RTOLS).index(1e-8)] < 1e-6, errors
    assert errors[-1] < 1e-8, errors
    slope = np.polyfit(np.log10(LADDER_RTOLS[:-1]), np.log10(errors[:-1]), 1)[0]
    assert slope > 0.7, errors


def test_derivative_error_falls_as_rtol_tightens():
    """Tsuji's de/dC against the closed form from rtol 1e-6 to 1e-11: one compilation (the
    tolerances are traced)."""
    rtols = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11])
    x = jnp.asarray(_points("Tsuji"))
    exact = np.asarray(jax.vmap(jax.grad(_tsuji_restitution))(x))[:, 0]

    @jax.jit
    def derivative(rtol):
        f = lambda xi: _function("Tsuji", rtol=rtol, atol=rtol * 1e-2, max_steps=4096)(xi)[0]  # noqa: E731
        return jax.vmap(jax.grad(f))(x)[:, 0]

    errors = np.array([np.max(np.abs(np.asarray(derivative(r)) / exact - 1)) for r in rtols])
    slope = np.polyfit(np.log10(rtols), np.log10(errors), 1)[0]
    assert slope > 0.7, errors
    assert np.all(errors[2:] < 1e-6), errors
    assert errors[-1] < 1e-8, errors


def test_second_derivatives_raise_a_clear_error():
    contact = jc.Contact(*CONTACT)
    f = lambda c: jc.collide(jc.Tsuji(c), contact, 1.0).restitution  # noqa: E731
    for second in (jax.hessian, lambda g: jax.jacfwd(jax.jacfwd(g)), lambda g: jax.grad(jax.grad(g))):
        with pytest.raises(NotImplementedError, match="second derivatives"):
            second(f)(400.0)


def test_adjoint_is_deprecated():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        jc.SolverOptions(adjoint=diffrax.ForwardMode())
    assert any(issubclass(w.category, DeprecationWarning) and "ignored" in str(w.message) for w in caught)
    assert math.isclose(jc.SolverOptions().max_scaled_time, 1e3)
