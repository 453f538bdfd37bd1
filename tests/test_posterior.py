"""The posterior (NUTS through the exact derivatives) against a brute-force grid posterior of the
same data, its bookkeeping (JSON, arviz, prediction bands), and its errors for bad input.

All posteriors here share their shapes (12 points, 4 chains, the same draws and warm-up), so that the
file compiles the sampler once per model structure."""

import json
import math
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxcontact as jc
from jaxcontact._inference.priors import make_prior, Prior

V0 = np.linspace(0.8, 2.6, 12)  # Table 3's velocity range, m/s
SIGMA = 0.01
SETTINGS = dict(num_chains=4, num_samples=1000, num_warmup=1000, progress=False)  # the defaults


@pytest.fixture(scope="module")
def lcs(materials):
    """The LCS sphere on the SS plate, restitution generated from Table 3 at V0 by the ODE solve,
    with Gaussian noise of σ = 0.01 (seeded): synthetic data, not measurements."""
    contact = jc.Contact.sphere_wall(materials["LCS"], materials["SS"])
    truth = jc.particle_wall_parameters()["LCS"].model()
    clean = np.asarray(jc.collide(truth, contact, V0).restitution)
    noisy = clean + SIGMA * np.random.default_rng(7).standard_normal(V0.size)
    return contact, truth, clean, noisy


@pytest.fixture(scope="module")
def nn_posterior(lcs):
    contact, truth, _, noisy = lcs
    start = jc.starting_model(jc.NonNewtonianDashpot, contact, V0, noisy)
    return jc.posterior(start, contact, V0, noisy, sigma=SIGMA, **SETTINGS)


@pytest.fixture(scope="module")
def kk_posterior(lcs):
    """Kuwabara-Kono with σ inferred: a 2-D posterior in (log C, σ). 16 chains: the joint posterior
    has a heavy tail towards large σ and small C, whose rare visits make the sd of 4 chains' draws
    scatter by up to 20 % from seed to seed (it compiles on its own anyway)."""
    contact, _, _, noisy = lcs
    start = jc.starting_model(jc.KuwabaraKono, contact, V0, noisy)
    return jc.posterior(start, contact, V0, noisy, sigma=None, **(SETTINGS | dict(num_chains=16)))


def _grid_log_posterior_nn(contact, noisy, log_mu, n):
    """log p(log μ, n | data) on a grid, flat prior, restitution from the public master path."""
    restitution = jax.jit(
        jax.vmap(
            lambda lm, nn: (
                jc.collide(jc.NonNewtonianDashpot(jnp.exp(lm), nn), contact, V0, method="master").restitution
            )
        )
    )
    mu_grid, n_grid = np.meshgrid(log_mu, n, indexing="ij")
    e = np.asarray(restitution(jnp.asarray(mu_grid.ravel()), jnp.asarray(n_grid.ravel())))
    chi2 = np.sum(((e - noisy) / SIGMA) ** 2, axis=1)
    return (-0.5 * chi2).reshape(mu_grid.shape)


def _grid_log_posterior_kk(contact, noisy, log_c, sigma):
    """log p(log C, σ | data) on a grid: flat in log C, σ half-normal of scale 0.1."""
    unit = jc.KuwabaraKono.damping_unit
    restitution = jax.jit(
        jax.vmap(
            lambda lc: (
                jc.collide(jc.KuwabaraKono(jnp.exp(lc) / unit), contact, V0, method="master").restitution
            )
        )
    )
    e = np.asarray(restitution(jnp.asarray(log_c)))  # (log C, point)
    ss = np.sum((e - noisy) ** 2, axis=1)[:, None]
    s = sigma[None, :]
    return -0.5 * ss / s**2 - V0.size * np.log(s) - 0.5 * (s / 0.1) ** 2


def _marginals(log_p, axes):
    """(mean, sd, 5 %, 95 %) of each coordinate of a grid density."""
    p = np.exp(log_p - log_p.max())
    out = []
    for k, x in enumerate(axes):
        m = p.sum(axis=1 - k)
        m = m / m.sum()
        mean = np.sum(m * x)
        sd = math.sqrt(np.sum(m * (x - mean) ** 2))
        cdf = np.cumsum(m) - 0.5 * m
        out.append((mean, sd, np.interp(0.05, cdf, x), np.interp(0.95, cdf, x)))
    return out


def _assert_matches_grid(draws, grid):
    for k, (mean, sd, q05, q95) in enumerate(grid):
        x = draws[:, k]
        assert abs(x.mean() - mean) < 0.1 * sd
        assert abs(x.std() / sd - 1) < 0.1
        assert abs(np.quantile(x, 0.05) - q05) < 0.15 * sd
        assert abs(np.quantile(x, 0.95) - q95) < 0.15 * sd


def _axes_around(draws, count=241):
    """Grid axes over the draws' range, widened by half of it on each side."""
    low, high = draws.min(axis=0), draws.max(axis=0)
    pad = 0.5 * (high - low)
    return [np.linspace(a - d, b + d, count) for a, b, d in zip(low, high, pad, strict=True)]


def test_nuts_matches_a_grid_posterior_of_mu_and_n(lcs, nn_posterior):
    contact, _, _, noisy = lcs
    post = nn_posterior
    assert post.mixed and int(np.sum(post.divergences)) == 0
    draws = np.asarray(post.draws).reshape(-1, 2)
    log_mu, n = _axes_around(draws)
    grid = _marginals(_grid_log_posterior_nn(contact, noisy, log_mu, n), (log_mu, n))
    _assert_matches_grid(draws, grid)


def test_nuts_matches_a_grid_posterior_with_the_noise_inferred(lcs, kk_posterior):
    contact, _, _, noisy = lcs
    post = kk_posterior
    assert post.quantities == ("log_damping", "sigma") and post.noise_inferred and post.mixed
    draws = post.values()
    log_c, sigma = _axes_around(draws)
    sigma = sigma[sigma > 0]
    grid = _marginals(_grid_log_posterior_kk(contact, noisy, log_c, sigma), (log_c, sigma))
    _assert_matches_grid(draws, grid)


def test_the_posterior_round_trips_through_json_and_arviz(nn_posterior):
    post = nn_posterior
    text = json.dumps(post.to_dict(), allow_nan=False)
    back = jc.Posterior.from_dict(json.loads(text))
    for a, b in zip(jax.tree.leaves(post), jax.tree.leaves(back), strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
        assert np.asarray(a).dtype == np.asarray(b).dtype
    assert back.names == post.names and back.prior == post.prior and back.summary() == post.summary()
    arviz = pytest.importorskip("arviz")
    data = post.to_arviz()
    # arviz's own rank-normalised split R-hat and bulk ESS, an implementation independent of ours.
    rhat = arviz.rhat(data)
    ess = arviz.ess(data, method="bulk")
    for j, name in enumerate(post.names):
        assert abs(float(rhat[name]) - float(post.rhat[j])) < 2e-3
        assert abs(float(ess[name]) / float(post.ess[j]) - 1) < 0.05


def test_the_band_covers_the_truth_and_widens_outside_the_data(lcs, nn_posterior):
    contact, truth, clean, _ = lcs
    velocities = np.array([0.1, 0.8, 1.7, 2.6, 5.0])
    band = nn_posterior.predict(velocities)
    lo, mid, hi = np.asarray(band.restitution)
    assert np.all(lo <= mid) and np.all(mid <= hi)
    assert list(np.asarray(band.extrapolated)) == [True, False, False, False, True]
    e_truth = np.asarray(jc.collide(truth, contact, velocities).restitution)
    inside = ~np.asarray(band.extrapolated)
    assert np.all((lo[inside] <= e_truth[inside]) & (e_truth[inside] <= hi[inside]))
    # Above the data the damping's velocity dependence is extrapolated: the band widens there. (At
    # 0.1 m/s it narrows instead, in absolute terms: every draw's e approaches 1.)
    width = hi - lo
    assert width[-1] > 1.5 * width[inside].max()


def test_the_summary_states_the_prior_and_flags_what_went_wrong(nn_posterior):
    text = nn_posterior.summary()
    assert "prior: flat in (log_mu, n) over log_mu in (-inf, inf), n in [0.05, 3]" in text
    assert "mixed: every R-hat ≤ 1.01" in text and "no divergent transitions of 4000" in text
    import dataclasses

    unmixed = dataclasses.replace(
        nn_posterior, rhat=jnp.array([1.05, 1.0]), divergences=jnp.array([0, 3, 0, 0])
    )
    text = unmixed.summary()
    assert "WARNING: the chains have not mixed (R-hat of log_mu is 1.050" in text
    assert "WARNING: 3 divergent transitions of 4000 (chains 1)" in text
    assert not unmixed.mixed


@pytest.mark.parametrize(
    "bounds",
    [(0.05, 3.0), (-np.inf, np.inf), (0.0, np.inf), (-np.inf, 2.0)],
    ids=["interval", "line", "lower", "upper"],
)
def test_the_change_of_variables_and_its_log_jacobian(bounds):
    prior = Prior(("n",), [bounds])
    u = np.linspace(-4, 4, 9)
    for x in u:
        theta, log_jac = prior.constrain(jnp.array([x]))
        derivative = jax.grad(lambda v: prior.constrain(v)[0][0])(jnp.array([x]))[0]
        assert abs(float(log_jac) - math.log(abs(float(derivative)))) < 1e-12
        assert bounds[0] < float(theta[0]) < bounds[1]
        np.testing.assert_allclose(prior.unconstrain(np.asarray(theta)), [x], atol=1e-8)


def test_priors_from_bounds_functions_and_their_errors():
    names = ("log_mu", "n")
    assert np.asarray(make_prior(names, None).bounds).tolist() == [[-np.inf, np.inf], [0.05, 3.0]]
    bounded = make_prior(names, {"log_mu": (10.0, 13.0)})
    assert "log_mu in [10, 13]" in bounded.description
    assert "user's log-density" in make_prior(names, lambda t: -t[1]).description
    with pytest.raises(ValueError, match="unknown parameters"):
        make_prior(names, {"mu": (1, 2)})
    with pytest.raises(ValueError, match="low < high"):
        make_prior(names, {"n": (2.0, 1.0)})
    with pytest.raises(TypeError, match="`prior` must be"):
        make_prior(names, 3.0)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(num_chains=1), ValueError, "num_chains"),
        (dict(num_samples=5), ValueError, "num_samples"),
        (dict(num_warmup=True), ValueError, "num_warmup"),
        (dict(method="mcmc"), ValueError, "`method`"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(progress="yes"), TypeError, "progress"),
        (dict(sigma=-0.01), ValueError, "sigma"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(lcs, kwargs, error, match):
    contact, truth, clean, _ = lcs
    with pytest.raises(error, match=match):
        jc.posterior(truth, contact, V0, clean, **({"sigma": 0.01} | kwargs))


def test_the_master_path_is_refused_where_no_table_serves_the_model(lcs):
    contact, _, clean, _ = lcs
    odd = jc.PowerLaw(1.5, 0.7, 1.0, 1.0, None)
    with pytest.raises(ValueError, match="no table"):
        jc.posterior(odd, contact, V0, clean, sigma=0.01, method="master")


def test_the_command_line_prints_the_summary_and_writes_json_and_a_plot(tmp_path, capsys):
    """In-process (so that it shares this file's compiled sampler: the bundled example has 12
    points with σ, as above)."""
    from jaxcontact._cli.main import main

    example = pathlib.Path(__file__).parent.parent / "data" / "example_LCS_on_SS_generated_from_table3.csv"
    out_json, out_png = tmp_path / "post.json", tmp_path / "post.png"
    args = ["posterior", str(example), "--sphere", "LCS", "--wall", "SS", "--json", str(out_json)]
    status = main([*args, "--plot", str(out_png)])
    captured = capsys.readouterr()
    assert status == 0, captured.err
    assert "NonNewtonianDashpot posterior by NUTS on the master table: 4 chains × 1000 draws" in captured.out
    assert "draws 1000/1000" in captured.err  # progress
    written = json.loads(out_json.read_text())
    back = jc.Posterior.from_dict(written)
    assert back.summary() in captured.out and written["data_comments"]
    # The example was generated from Table 3 (μ = 1.35e5, n = 1.72) with σ = 0.005: the 5-95 %
    # intervals hold them.
    draws = np.asarray(back.draws).reshape(-1, 2)
    low, high = np.quantile(draws, [0.05, 0.95], axis=0)
    assert np.all((low <= [math.log(1.35e5), 1.72]) & ([math.log(1.35e5), 1.72] <= high))
    assert out_png.stat().st_size > 20_000


def test_data_may_stray_above_one_by_their_noise_and_no_further():
    from jaxcontact._inference.sampling import _check_data

    v, e, s = _check_data(V0[:3], [1.04, 0.9, 0.8], 0.01, 0)
    assert e[0] == 1.04 and np.all(s == 0.01)
    with pytest.raises(ValueError, match="up to 5σ"):
        _check_data(V0[:3], [1.06, 0.9, 0.8], 0.01, 0)
    with pytest.raises(ValueError, match="element 2 is -0.2"):
        _check_data(V0[:3], [0.9, 0.9, -0.2], None, 0)
