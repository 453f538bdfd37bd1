"""Simulation-based calibration (Talts et al. 2018) of the posterior: parameters drawn from the
prior, data simulated from them by the ODE solve with Gaussian noise, and the posterior of every
dataset sampled (on the master path, all datasets in one vmapped call). If the sampler is right,
the rank of the truth among the draws is uniform, and the 50 % and 90 % intervals cover the truth
at their nominal rates.

Six checks are made (two parameters × rank χ², 50 % and 90 % coverage), each at 1/6 % so that a
correct sampler fails the test with probability 1 % at most. (`benchmarks/posterior_sbc.py` runs a
larger one.)"""

import numpy as np
import pytest
from scipy import stats

import jaxcontact as jc

DATASETS = 100
V0 = np.linspace(0.8, 2.6, 8)  # m/s
SIGMA = 0.01
BOUNDS = {"log_mu": (11.7, 12.9), "n": (1.2, 2.2)}  # e from 0.5 to 0.96 over V0: 4σ below 1
LEVEL = 0.01 / 6  # each check's significance (Bonferroni: 1 % for the six together)
BINS, THIN = 10, 5


@pytest.fixture(scope="module")
def sbc(materials):
    contact = jc.Contact.sphere_wall(materials["LCS"], materials["SS"])
    rng = np.random.default_rng(2026)
    low, high = np.array(list(BOUNDS.values())).T
    truth = low + (high - low) * rng.random((DATASETS, 2))
    data = []
    for log_mu, n in truth:
        model = jc.NonNewtonianDashpot(np.float64(np.exp(log_mu)), np.float64(n))
        clean = np.asarray(jc.collide(model, contact, V0).restitution)  # the ODE path
        data.append(clean + SIGMA * rng.standard_normal(V0.size))
    start = jc.NonNewtonianDashpot(np.float64(np.exp(11.8)), np.float64(1.7))
    post = jc.posterior_batch(
        start,
        contact,
        [V0] * DATASETS,
        data,
        sigma=SIGMA,
        prior=BOUNDS,
        method="master",
        num_chains=4,
        num_samples=250,
        num_warmup=300,
        seed=11,
        progress=False,
    )
    return truth, post


def test_the_posteriors_of_simulated_datasets_mixed(sbc):
    _, post = sbc
    # (250 draws a chain: R-hat scatters by about 0.01 around 1 even for chains that mix, and of
    # 200 values one may reach 1.05 by chance (one did, at 1.056 with 130 effective draws, when the
    # master tables' last bits changed), so the 1.01 rule is for the default 1000 draws, which the
    # grid tests hold to it. Chains that do not mix, stuck apart, give R-hat well above 1.1.)
    rhat = np.asarray(post.rhat)
    assert np.median(rhat) <= 1.01 and np.mean(rhat >= 1.05) <= 0.01 and np.all(rhat < 1.1)
    assert np.sum(np.asarray(post.divergences)) <= 0.01 * DATASETS * 4 * 250


def test_the_rank_of_the_truth_is_uniform(sbc):
    truth, post = sbc
    draws = np.asarray(post.draws)[:, :, ::THIN]  # (dataset, chain, sample, parameter), thinned
    draws = draws.reshape(DATASETS, -1, 2)
    ranks = np.sum(draws < truth[:, None, :], axis=1)  # 0..L
    count = draws.shape[1] + 1
    for k in range(2):
        observed = np.bincount(ranks[:, k] * BINS // count, minlength=BINS)
        assert stats.chisquare(observed).pvalue > LEVEL, (k, observed)


@pytest.mark.parametrize("coverage", [0.5, 0.9])
def test_the_intervals_cover_the_truth_at_their_nominal_rate(sbc, coverage):
    truth, post = sbc
    draws = np.asarray(post.draws).reshape(DATASETS, -1, 2)
    tail = (1 - coverage) / 2
    low, high = np.quantile(draws, [tail, 1 - tail], axis=1)
    inside = np.sum((low <= truth) & (truth <= high), axis=0)
    lo, hi = stats.binom.interval(1 - LEVEL, DATASETS, coverage)
    assert np.all((inside >= lo) & (inside <= hi)), (inside, lo, hi)
