"""`posterior_oblique` (NUTS through the oblique solve) against a brute-force grid posterior of the
same data, on data GENERATED from the model (not measured) at Kharaz et al.'s angles and weights;
and its errors for bad input.

The sampler's settings and the data's shapes are those of notebooks/oblique_friction.ipynb, so that
the run's persistent compilation cache serves both."""

from chung_ooi_cases import rigid_plane, star
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import generated_like
import jaxcontact as jc

ALUMINA = jc.Material(
    name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0, radius=2.5e-3
)
BALL, PLANE = rigid_plane(ALUMINA)
CONTACT = jc.Contact.sphere_wall(BALL, PLANE)
K_MINDLIN = 8 * star(BALL)[1]
VARIANT = "mindlin_rescale/force"
MU, STIFFNESS = 0.092, 0.75 * K_MINDLIN  # the truth the data are generated from
SETTINGS = dict(num_chains=4, num_samples=100, num_warmup=100, progress=False)  # the notebook's


def _model():
    return jc.Tsuji.from_restitution(0.98, CONTACT)


def _values(mu, stiffness, data):
    """The model's value of each point of `data`, for arrays `mu` and `stiffness` (grid, ) by
    `collide_oblique` (vmapped over the grid): (grid, points)."""
    angle = jnp.asarray(data.angle)
    v = float(data.speed)
    table_of = jax.jit(
        jax.vmap(
            lambda m, k: (lambda out: jnp.stack([out.tangential_restitution, out.rebound_angle, -out.spin]))(
                jc.collide_oblique(
                    _model(),
                    jc.Friction(mu=m, stiffness=k, tangential=VARIANT),
                    CONTACT,
                    v * jnp.cos(angle),
                    v * jnp.sin(angle),
                )
            )
        )
    )
    table = np.asarray(table_of(jnp.asarray(mu), jnp.asarray(stiffness)))
    return table[:, np.asarray(data.quantity), np.arange(angle.size)]


@pytest.fixture(scope="module")
def generated():
    """Kharaz et al.'s angles and weights, values GENERATED from (MU, STIFFNESS) plus Gaussian noise
    of 1.5 σ (seeded): synthetic, not measurements."""
    data = jc.kharaz_measurements()
    clean = _values(np.array([MU]), np.array([STIFFNESS]), data)[0]
    source = "generated from mu = 0.092, k_t = 0.75 * 8G*, noise 1.5 sigma"
    return generated_like(data, clean, 1.5, 11, source)


@pytest.fixture(scope="module")
def sampled(generated):
    start = jc.Friction(mu=0.1, stiffness=K_MINDLIN, tangential=VARIANT)
    return jc.posterior_oblique(_model(), start, CONTACT, generated, fit=("mu", "stiffness"), **SETTINGS)


def test_matches_the_grid_posterior(generated, sampled):
    """The marginal means and sds of log μ and log k_t match those of the posterior on a 41 × 41
    grid, p ∝ S(θ)^(-N/2) (the flat prior on log s integrated out; S the weighted sum of squares),
    to the draws' Monte Carlo error; s is near the 1.5 the data were generated with."""
    post = sampled
    assert post.names == ("log_mu", "log_stiffness") and post.quantities[-1] == "scale"
    # (100 draws a chain: R-hat scatters by about 0.01 around 1 even for chains that mix.)
    assert np.all(np.asarray(post.rhat) < 1.05) and int(np.sum(np.asarray(post.divergences))) == 0
    estimate = np.asarray(post.calibration.params)
    errors = np.asarray(post.calibration.standard_errors)
    axes = [np.linspace(t - 6 * e, t + 6 * e, 41) for t, e in zip(estimate, errors, strict=True)]
    lm, lk = np.meshgrid(*axes, indexing="ij")
    fitted = _values(np.exp(lm.ravel()), np.exp(lk.ravel()), generated)
    r = (fitted - np.asarray(generated.value)) / np.asarray(generated.sigma)
    s2 = np.sum(r**2, axis=1)
    log_p = -0.5 * r.shape[1] * np.log(s2)
    weight = np.exp(log_p - log_p.max())
    weight /= weight.sum()
    draws = post.values()
    ess = np.asarray(post.ess)
    for j, grid in enumerate((lm.ravel(), lk.ravel())):
        mean = np.sum(weight * grid)
        sd = np.sqrt(np.sum(weight * (grid - mean) ** 2))
        assert abs(draws[:, j].mean() - mean) < 4 * sd / np.sqrt(ess[j]), (j, draws[:, j].mean(), mean, sd)
        assert abs(draws[:, j].std() / sd - 1) < 4 / np.sqrt(2 * ess[j]) + 0.03, (j, draws[:, j].std(), sd)
    scale = draws[:, 2]
    assert 1.0 < np.median(scale) < 2.2
    # The truth lies inside the posterior's bulk, and the summary names μ in its own units.
    for j, truth in enumerate(np.log([MU, STIFFNESS])):
        assert np.quantile(draws[:, j], 0.001) < truth < np.quantile(draws[:, j], 0.999)
    text = post.summary()
    assert "mu" in text and "stiffness" in text and "no divergent" in text and "R-hat" in text


def test_sigma_as_given(generated):
    """With σ taken as given (s = 1) the posterior is exp(-S(θ)/2) alone: narrower here, since the
    data scatter by 1.5 σ, and as wide as the least-squares errors without the residual variance's
    scaling (to the draws' Monte Carlo error and the Gaussian approximation's); no s is recorded."""
    start = jc.Friction(mu=0.1, stiffness=K_MINDLIN, tangential=VARIANT)
    # (One compiled NUTS kernel: s's flag is traced.)
    post = jc.posterior_oblique(
        _model(), start, CONTACT, generated, fit=("mu", "stiffness"), scale_sigma=False, **SETTINGS
    )
    assert post.quantities == ("log_mu", "log_stiffness") and np.all(np.isnan(np.asarray(post.scale)))
    assert np.all(np.asarray(post.rhat) < 1.05)
    sd = post.values()[:, 0].std()
    gaussian = float(post.calibration.standard_errors[0]) / (float(post.calibration.rms) * np.sqrt(24 / 22))
    np.testing.assert_allclose(sd, gaussian, rtol=0.3)


def test_bad_input(generated):
    start = jc.Friction(mu=0.1, stiffness=K_MINDLIN, tangential=VARIANT)
    with pytest.raises(ValueError, match="num_chains"):
        jc.posterior_oblique(_model(), start, CONTACT, generated, num_chains=1)
    with pytest.raises(TypeError, match="scale_sigma"):
        jc.posterior_oblique(_model(), start, CONTACT, generated, scale_sigma=1)
    with pytest.raises(ValueError, match="unknown parameters"):
        jc.posterior_oblique(_model(), start, CONTACT, generated, prior={"log_C": (0, 1)})
