"""Calibration: recovery of the Table 3 parameters from data generated from Table 3, honest
uncertainties (coverage), gradients of the loss against central differences of tight solves, and
the Calibration record against independent computations."""

import diffrax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import check_recovery, TIGHT, V0
import jaxcontact as jc


def test_recovers_table3_from_noise_free_generated_data(table3):
    check_recovery(table3, "lm")


def test_standard_errors_are_honest_coverage(table3):
    """200 seeded repetitions of Gaussian noise σ = 0.005 on the SS curve: the truth lies within 3
    reported standard errors in at least 95% of fits, and the z-scores have spread about 1."""
    contact, true, e = table3["SS"]
    rng = np.random.default_rng(20131)
    reps = 200
    noisy = [np.clip(e + 0.005 * rng.standard_normal(e.shape), 0, 1) for _ in range(reps)]
    # Half of the datasets lose their last two points (padded and masked inside the batch).
    keep = [12 if i % 2 else 10 for i in range(reps)]
    cal = jc.calibrate_batch(
        true,
        contact,
        [V0[:k] for k in keep],
        [x[:k] for x, k in zip(noisy, keep, strict=True)],
        sigma=[np.full(k, 0.005) for k in keep],
        method="lm",
    )
    # A few noisy fits may crawl (Levenberg-Marquardt taking tiny steps) and exhaust the budget;
    # they must say so, and stay near their optimum.
    converged = np.asarray(cal.converged)
    assert converged.sum() >= 199, sorted(set(cal.reason))
    assert np.all(np.asarray(cal.status)[~converged] == 1)
    truth = np.array([np.log(true.mu), true.n])
    z = (np.asarray(cal.params) - truth) / np.asarray(cal.standard_errors)
    inside = np.all(np.abs(z) <= 3, axis=1)
    assert inside.mean() >= 0.95, inside.mean()
    assert np.all((0.75 < z.std(axis=0)) & (z.std(axis=0) < 1.3)), z.std(axis=0)


@pytest.fixture(scope="module")
def noisy_ss(table3):
    contact, true, e = table3["SS"]
    rng = np.random.default_rng(7)
    return contact, true, np.clip(e + 0.005 * rng.standard_normal(e.shape), 0, 1)


def test_unweighted_fit_record(noisy_ss):
    """Without σ: the covariance is s²·(JᵀJ)⁻¹ with s² = loss/(N - 2), checked against a Jacobian
    of central differences of tight solves; the record's fields agree with each other."""
    contact, true, e = noisy_ss
    cal = jc.calibrate(jc.NonNewtonianDashpot(3e4, 1.0), contact, V0, e, method="lm")
    assert bool(cal.converged), cal.reason
    assert bool(cal.identifiable)
    theta = np.asarray(cal.params)

    def residuals(t):
        model = jc.NonNewtonianDashpot(np.exp(t[0]), t[1])
        return V0 * (e - np.asarray(jc.collide(model, contact, V0, **TIGHT).restitution))

    h = 1e-6
    J = np.stack([(residuals(theta + h * d) - residuals(theta - h * d)) / (2 * h) for d in np.eye(2)], axis=1)
    r = residuals(theta)
    # The fit solves at the defaults: restitution within about 2e-8 of a tight solve (README). Measured
    # (x86_64): the residuals v0·Δe off the tight ones by at most 4.7e-8 m/s (|Δe| ≤ 2.7e-8); the
    # bound is 3 times that.
    np.testing.assert_allclose(np.asarray(cal.residuals), r, rtol=0, atol=1.5e-7)
    np.testing.assert_allclose(float(cal.loss), np.sum(r**2), rtol=1e-3)
    expected = np.sum(r**2) / (12 - 2) * np.linalg.inv(J.T @ J)
    np.testing.assert_allclose(np.asarray(cal.covariance), expected, rtol=2e-3)
    # The independent (tight) Gauss-Newton step from the fitted θ is a tiny fraction of the errors.
    step = np.linalg.lstsq(J, r, rcond=None)[0]
    assert np.all(np.abs(step) <= 1e-2 * np.sqrt(np.diag(expected))), step
    history = np.asarray(cal.loss_history)[: int(cal.num_steps)]
    assert np.all(np.isfinite(history)) and np.all(np.diff(history) <= 1e-15 * history[0])
    assert np.all(np.isnan(np.asarray(cal.loss_history)[int(cal.num_steps) :]))
    np.testing.assert_allclose(np.asarray(cal.predict(V0)), np.asarray(cal.fitted_restitution), atol=1e-9)
    mu, mu_err = cal.parameters()["mu"]
    assert mu == pytest.approx(np.exp(theta[0])) and mu_err == pytest.approx(
        mu * np.sqrt(expected[0, 0]), 1e-3
    )
    assert "converged" in cal.summary()
    # Noise σ = 0.005 in e: the recovered parameters are within 4 of their standard errors.
    assert np.all(np.abs(theta - [np.log(true.mu), true.n]) <= 4 * np.asarray(cal.standard_errors))


def test_budget_exhausted_is_reported_not_converged(noisy_ss):
    contact, _, e = noisy_ss
    cal = jc.calibrate(jc.NonNewtonianDashpot(3e4, 1.0), contact, V0, e, method="lm", steps=2)
    assert not bool(cal.converged)
    assert int(cal.status) == 1 and "budget" in cal.reason
    assert "NOT converged" in cal.summary()


def test_compare_models_tsuji_cannot_follow_velocity_dependence(table3):
    contact, _, e = table3["SS"]
    comparison = jc.compare_models(contact, V0, e)
    assert set(comparison.fits) == {"NonNewtonianDashpot", "KuwabaraKono", "Tsuji", "LeeHerrmann"}
    assert comparison.best() == "NonNewtonianDashpot"
    rms = {k: float(c.rms) for k, c in comparison.fits.items()}
    assert rms["NonNewtonianDashpot"] < 1e-6
    # Tsuji's restitution does not depend on v0; the data fall from 0.91 to 0.75 over the range.
    tsuji = np.asarray(comparison.fits["Tsuji"].fitted_restitution)
    assert np.ptp(tsuji) < 1e-3 * np.ptp(e)
    assert rms["Tsuji"] > 0.25 * np.std(e)
    assert all(bool(c.converged) for c in comparison.fits.values()), comparison.table()
    assert "Tsuji" in comparison.table()


def test_starting_model_is_exact_for_tsuji(materials):
    contact = jc.Contact.sphere_wall(materials["GB"], materials["SS"])
    start = jc.starting_model(jc.Tsuji, contact, [1.0, 2.0], [0.8, 0.8])
    assert float(start.damping) == pytest.approx(
        float(jc.Tsuji.from_restitution(0.8, contact).damping), 1e-12
    )


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(v0=[1.0, -1.0]), "`v0` must be finite and > 0; element 1"),
        (dict(restitution=[0.9, 1.2]), "`restitution` must be in [0, 1]; element 1"),
        (dict(restitution=[0.9]), "matching shapes"),
        (dict(sigma=[0.01, 0.0]), "`sigma` must be finite and > 0"),
        (dict(v0=[]), "non-empty 1-D"),
        (dict(method="newton"), "`method` must be 'optax', 'lm' or 'master'"),
        (dict(gradients="sideways"), "`gradients`"),
        (dict(steps=0), "`steps` must be a positive integer"),
        (dict(tol=-1.0), "`tol`"),
        (dict(model=jc.Hertz()), "has no damping parameters"),
        (dict(adjoint=diffrax.ForwardMode()), "`adjoint` does not apply"),
        (dict(method="lm", optimizer=object()), "`optimizer` applies to method='optax'"),
    ],
)
def test_bad_input_raises_before_compiling(materials, kwargs, message):
    contact = jc.Contact.sphere_wall(materials["SS"], materials["SS"])
    args = dict(
        model=jc.NonNewtonianDashpot(1e5, 1.5), contact=contact, v0=[1.0, 2.0], restitution=[0.9, 0.8]
    )
    args.update(kwargs)
    model, contact, v0, e = (args.pop(k) for k in ("model", "contact", "v0", "restitution"))
    with pytest.raises(ValueError, match=None) as info:
        jc.calibrate(model, contact, v0, e, **args)
    assert message in str(info.value)


def test_batch_rejects_mixed_model_classes(materials):
    contact = jc.Contact.sphere_wall(materials["SS"], materials["SS"])
    with pytest.raises(ValueError, match="one class"):
        jc.calibrate_batch(
            [jc.KuwabaraKono(1.0), jc.Tsuji(1.0)], contact, [[1.0], [1.0]], [[0.9], [0.9]], method="lm"
        )


def test_models_carry_their_free_parameters(materials):
    """What calibrate fits, and how a model rebuilds itself, live on the model classes."""
    contact = jc.Contact.sphere_wall(materials["SS"], materials["SS"])
    assert jc.NonNewtonianDashpot.free_parameters == ("log_mu", "n")
    assert jc.NonNewtonianDashpot.gamma_max == 5.0 and jc.PowerLaw.gamma_max == np.inf
    assert jc.KuwabaraKono.free_parameters == jc.LinearSpringDashpot.free_parameters == ("log_damping",)
    assert jc.PowerLaw.free_parameters == ("log_damping", "gamma") and jc.Hertz.free_parameters == ()
    nn = jc.NonNewtonianDashpot(2.0e5, 1.3)
    c = float(nn.damping_coefficient(contact))
    assert c == pytest.approx(4 * np.pi * 2.0e5, rel=1e-15)
    back = nn.with_damping(c)
    assert (float(back.mu), float(back.n)) == (pytest.approx(2.0e5, rel=1e-15), 1.3)
    assert float(jc.NonNewtonianDashpot.from_damping(c, gamma=0.7).mu) == pytest.approx(2.0e5, rel=1e-15)
    lsd = jc.LinearSpringDashpot(3e6, 2.0).with_damping(5.0)
    assert (lsd.stiffness_, lsd.damping) == (3e6, 5.0)
    with pytest.raises(ValueError, match="no damping parameters"):
        jc.calibrate(jc.Hertz(), contact, [1.0, 2.0], [0.9, 0.8])
    # The PowerLaw form is the same force.
    pl = nn.as_power_law(contact)
    d, v = jnp.array([1e-6, 3e-6]), jnp.array([0.5, -0.2])
    np.testing.assert_allclose(pl.force(d, v, contact), nn.force(d, v, contact), rtol=1e-14)


def _best_monotone_rms(e):
    """The RMS misfit of the best monotone (non-increasing or non-decreasing) sequence to `e`, by
    pool-adjacent-violators (isotonic regression)."""

    def decreasing(y):
        blocks = []  # [mean, count]
        for x in y:
            blocks.append([x, 1])
            while len(blocks) > 1 and blocks[-2][0] < blocks[-1][0]:
                (m2, c2), (m1, c1) = blocks.pop(), blocks.pop()
                blocks.append([(m1 * c1 + m2 * c2) / (c1 + c2), c1 + c2])
        return np.concatenate([np.full(c, m) for m, c in blocks])

    e = np.asarray(e, float)
    return min(np.sqrt(np.mean((decreasing(y) - y) ** 2)) for y in (e, e[::-1]))


def test_robust_to_far_starts_outliers_and_unfittable_data(table3):
    """One batch of eleven fits to the SS curve generated from Table 3: starts a decade off in μ and
    ±0.5 in n recover it to 1e-5; outliers converge with the two outliers the largest residuals;
    e rising then falling (which no dashpot follows) converges to a monotone curve no closer than
    the best monotone one; at a single velocity the restitution is fitted and n flagged
    unidentifiable; e = 0 is fitted by capture, and said so; e = 1, reached only as the damping
    vanishes, runs out of the step budget and says so. None has NaN parameters, and standard errors are
    finite or the fit is flagged unidentifiable."""
    contact, true, e = table3["SS"]
    mu, n = true.mu, true.n
    starts = [
        (mu * 10, n),
        (mu / 10, n),
        (mu, n + 0.5),
        (mu, n - 0.5),
        (mu * 10, n + 0.5),
        (mu / 10, n - 0.5),
    ]
    data = [(V0, e)] * 6
    outliers = e.copy()
    outliers[[3, 8]] += 0.08
    one_velocity = np.interp(1.5, V0, e) + 0.005 * np.random.default_rng(3).standard_normal(12)
    data += [
        (V0, outliers),
        (V0, 0.8 - 0.3 * (V0 - 1.7) ** 2),  # rising, then falling: no model here does that
        (np.full(12, 1.5), np.clip(one_velocity, 0, 1)),
        (V0, np.zeros(12)),  # every sphere sticks: only μ → ∞ fits
        (V0, np.ones(12)),  # perfectly elastic: only μ → 0 fits
    ]
    starts += [(mu / 3, n)] + [(1e4, 1.0)] * 4
    cal = jc.calibrate_batch(
        [jc.NonNewtonianDashpot(a, b) for a, b in starts],
        contact,
        [v for v, _ in data],
        [x for _, x in data],
        method="lm",
    )
    params, errors = np.asarray(cal.params), np.asarray(cal.standard_errors)
    assert np.all(np.isfinite(params)) and np.all(np.isfinite(np.asarray(cal.loss)))
    identifiable = np.asarray(cal.identifiable)
    assert np.all(np.isfinite(errors[identifiable])) and np.all(np.isinf(errors[~identifiable]))
    for i in range(6):
        assert bool(cal[i].converged), (starts[i], cal[i].reason)
        np.testing.assert_allclose(params[i], [np.log(mu), n], rtol=1e-5, err_msg=str(starts[i]))
    # Outliers: the fit converges; its two largest residuals are the two outliers.
    assert bool(cal[6].converged), cal[6].reason
    assert set(np.argsort(-np.abs(np.asarray(cal[6].residuals)))[:2]) == {3, 8}
    # No dashpot can follow a rising-then-falling curve: e = f(Λ) with Λ ∝ v0^(n - 0.4) is monotone in
    # v0 for every (μ, n). The fit converges (to a local optimum: rms 0.11 measured, where the flat
    # curve of n = 0.4 would give the data's spread, 0.08), to a monotone curve, with a misfit at
    # least that of the best monotone curve through the data (isotonic regression).
    assert bool(cal[7].converged), cal[7].reason
    fitted = np.asarray(cal[7].fitted_restitution)
    assert np.all(np.diff(fitted) <= 0) or np.all(np.diff(fitted) >= 0), fitted
    assert float(cal[7].rms) >= _best_monotone_rms(data[7][1]) > 0.05
    # One velocity: the restitution there is fitted, but n is not identifiable.
    assert not bool(cal[8].identifiable)
    assert abs(float(cal[8].fitted_restitution[0]) - one_velocity.mean()) < 1e-3
    assert "not identifiable" in cal[8].summary()
    # e = 0 is fitted exactly by a model that captures every sphere (beyond the separation
    # boundary, at finite μ): the fit says that its collisions did not separate (status 3), with
    # μ raised from the start. e = 1 is approached only as the damping vanishes (μ → 0 or n → 0):
    # the loss has no minimum at finite parameters, so the fit runs out of its step budget
    # (status 1; measured: rms 2e-9 with ln μ at -5.5 from 9.2), says so, and has moved toward
    # that edge.
    assert int(cal[9].status) == 3 and "did not separate" in cal[9].reason, cal[9].reason
    assert np.all(np.asarray(cal[9].fitted_restitution) == 0) and float(cal[9].rms) == 0
    assert params[9, 0] - np.log(1e4) > 2, params[9]
    assert not bool(cal[10].converged) and int(cal[10].status) == 1, cal[10].reason
    assert "budget" in cal[10].reason and "NOT converged" in cal[10].summary()
    assert params[10, 0] - np.log(1e4) < -2, params[10]
    assert float(cal[10].rms) < 1e-3


def test_master_fit_from_two_points_and_against_calibrate(table3):
    """(μ, n) from two points generated from Table 3 on the master curve, to 1e-5; and from the
    whole curve, against `jc.calibrate` (ODE) on the same data (a compilation shared with
    `test_unweighted_fit_record`)."""
    contact, true, e = table3["LCS"]
    fit = jc.fit_master(V0[[0, -1]], e[[0, -1]], contact)
    assert bool(fit.converged)
    assert abs(float(fit.model.mu) / true.mu - 1) < 1e-5 and abs(float(fit.model.n) / true.n - 1) < 1e-5
    # The whole curve, against jc.calibrate on the same data.
    full = jc.fit_master(V0, e, contact)
    cal = jc.calibrate(jc.NonNewtonianDashpot(3e4, 1.0), contact, V0, e, method="lm")
    assert abs(float(full.model.mu) / float(cal.model.mu) - 1) < 1e-5
    assert abs(float(full.model.n) / float(cal.model.n) - 1) < 1e-5


def test_identifiability_is_the_calibration_information(noisy_ss):
    """`identifiability` (master curve) gives the JᵀJ that `calibrate` (ODE, forward mode) used for
    its covariance s²·(JᵀJ)⁻¹; at a single velocity n is not identifiable (JᵀJ singular)."""
    contact, true, e = noisy_ss
    cal = jc.calibrate(jc.NonNewtonianDashpot(3e4, 1.0), contact, V0, e, method="lm")
    s2 = float(cal.loss) / (V0.size - 2)
    jtj = s2 * np.linalg.inv(np.asarray(cal.covariance))
    # calibrate's residuals are terminal-velocity misfits v0·Δe: JᵀJ = Σ v0² ∇e ∇eᵀ, a sum of
    # the one-velocity informations (a batch of designs of one point each) weighted by v0².
    each = jc.identifiability(cal.model, contact, V0[:, None], sigma=1.0).information
    np.testing.assert_allclose(np.einsum("i,ijk->jk", V0**2, np.asarray(each)), jtj, rtol=2e-3)
    ident = jc.identifiability(cal.model, contact, V0, sigma=0.01)
    np.testing.assert_allclose(np.asarray(ident.information), np.asarray(each).sum(0) / 0.01**2, rtol=1e-10)
    assert -1.0 < float(ident.correlation) < 1.0
    one = jc.identifiability(true, contact, np.full(12, 1.5), sigma=0.01)
    assert np.isinf(float(one.condition_number)) and np.all(np.isinf(np.asarray(one.standard_errors)))
