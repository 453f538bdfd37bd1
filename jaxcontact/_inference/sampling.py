"""Posterior sampling: the whole uncertainty of a calibration, by the No-U-Turn sampler (blackjax)
through the exact derivatives of the restitution.

The model of the data is e_i = e_model(θ, v0_i) + ε_i, ε_i ~ N(0, σ_i²), with θ the fitted
parameters in the coordinates of `Calibration.params` ((log μ, n) for the non-Newtonian dashpot).
The prior is flat inside bounds (`priors.Prior`); the sampler moves in unconstrained coordinates u
(θ = logistic or exponential maps of u, their log-Jacobian added to the log density). With σ not
given, one noise scale for all points is sampled as well, with a half-normal prior of scale
`NOISE_SCALE`.

Why blackjax: its samplers are pure functions of a log density, so that the whole chain (warm-up and
draws, for many chains and many datasets at once) is one `vmap`ped, jit-compiled JAX function of
arrays, which jaxcontact's compiled-executable cache keeps between processes. numpyro would need the
model restated in its modelling language, around the same JAX function.
"""

from collections.abc import Callable, Sequence
import math
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike
import numpy as np

from .._master.tables import MasterTable, table_for
from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._solve.options import SolverOptions
from .._util.arrays import as_array, cast, pad
from .._util.compiled import compiled
from .._util.validation import check_restitution_data
from .calibrate import calibrate_batch
from .fitting import Family, free_parameters, model_restitution
from .posterior import Posterior
from .priors import make_prior, NOISE_SCALE, Prior

# The draws are taken in this many pieces, so that progress can be shown between them.
PIECES = 10


class _Data(eqx.Module):
    """The datasets (leading axis), padded to one length: the least-squares model, the contact,
    velocities (m/s), restitution, its σ (1 where padded or inferred) and the mask of real points."""

    model: AbstractForceModel
    contact: Contact
    v0: Array
    restitution: Array
    sigma: Array
    mask: Array


class _Shared(eqx.Module):
    """What every dataset's log density shares: the prior, the solver options, the master table
    (`None` on the ODE path), and whether σ is sampled."""

    prior: Prior
    options: SolverOptions
    table: MasterTable | None
    infer_noise: bool = eqx.field(static=True)


def log_density(u, data: _Data, shared: _Shared):
    """The log posterior density (up to a constant) of one dataset at unconstrained coordinates u;
    -inf where it is not finite or, on the master path, where a point leaves the table's range."""
    p = len(shared.prior.names)
    theta, log_jacobian = shared.prior.constrain(u[:p])
    _, family = Family.encode(data.model, data.contact, u.dtype)
    restitution = model_restitution(family, data.contact, shared.options, shared.table)
    e, inside = restitution(theta, data.v0)
    if shared.infer_noise:
        sigma = jnp.broadcast_to(jnp.exp(u[p]), data.v0.shape)
        # The half-normal prior on σ, and the log-Jacobian of σ = exp(u_p).
        log_jacobian = log_jacobian + u[p] - 0.5 * (jnp.exp(u[p]) / NOISE_SCALE) ** 2
    else:
        sigma = data.sigma
    r = (e - data.restitution) / sigma
    total = jnp.sum(jnp.where(data.mask, -0.5 * r**2 - jnp.log(sigma), 0.0))
    total = total + log_jacobian + shared.prior.log_prior(theta)
    if shared.table is not None:
        total = jnp.where(jnp.all((inside > 0.5) | ~data.mask), total, -jnp.inf)
    return jnp.where(jnp.isfinite(total), total, -jnp.inf)


def _warmup(seed, u0, data: _Data, shared: _Shared, num_warmup: int):
    """Stan's window adaptation (step size and a dense mass matrix) of every chain of every
    dataset: (NUTS states, parameters, gradient evaluations), each with leading axes (dataset, chain)."""
    import blackjax
    from blackjax.adaptation.base import get_filter_adapt_info_fn

    datasets, chains = u0.shape[:2]
    keys = jax.random.split(jax.random.PRNGKey(seed), datasets * chains).reshape(datasets, chains, -1)
    info_fn = get_filter_adapt_info_fn(info_keys={"num_integration_steps"})

    def one(key, u, d):
        adaptation = blackjax.window_adaptation(
            blackjax.nuts,
            lambda x: log_density(x, d, shared),
            is_mass_matrix_diagonal=False,
            adaptation_info_fn=info_fn,
        )
        (state, parameters), info = adaptation.run(key, u, num_warmup)
        return state, parameters, jnp.sum(info.info.num_integration_steps)

    inner = jax.vmap(one, in_axes=(0, 0, None))
    return jax.vmap(inner)(keys, u0, data)


def _draws(seed, piece, states, parameters, data: _Data, shared: _Shared, length: int):
    """`length` NUTS transitions of every chain from `states`: (new states, θ draws, σ draws (NaN
    where σ is given), divergent flags, acceptance rates, gradient evaluations)."""
    import blackjax

    datasets, chains = states.position.shape[:2]
    key = jax.random.fold_in(jax.random.PRNGKey(seed), piece + 1)
    keys = jax.random.split(key, datasets * chains * length).reshape(datasets, chains, length, -1)
    p = len(shared.prior.names)

    def one(keys, state, parameters, d):
        kernel = blackjax.nuts(lambda x: log_density(x, d, shared), **parameters)

        def step(state, key):
            state, info = kernel.step(key, state)
            theta, _ = shared.prior.constrain(state.position[:p])
            sigma = jnp.exp(state.position[p]) if shared.infer_noise else jnp.full((), jnp.nan, theta.dtype)
            out = (theta, sigma, info.is_divergent, info.acceptance_rate, info.num_integration_steps)
            return state, out

        return jax.lax.scan(step, state, keys)

    inner = jax.vmap(one, in_axes=(0, 0, 0, None))
    return jax.vmap(inner)(keys, states, parameters, data)


def _diagnostics(values):
    """(R-hat, bulk ESS) of each quantity of each dataset: rank-normalised split R-hat and the
    bulk effective sample size (Vehtari et al. 2021), from draws (dataset, chain, sample, quantity)."""
    from blackjax.diagnostics import ess_bulk, rhat

    return jax.vmap(rhat)(values), jax.vmap(ess_bulk)(values)


def _report(progress, text: str) -> None:
    if progress is True:
        print(f"posterior: {text}", file=sys.stderr, flush=True)


def _choose_method(method, model) -> str:
    if method not in (None, "master", "ode"):
        raise ValueError(f"`method` must be 'master', 'ode' or None, got {method!r}")
    if method == "ode":
        return method
    try:
        table_for(model)
    except ValueError:
        if method == "master":
            raise
        return "ode"
    return "master"


def _sigmas(sigma, count: int):
    """σ per dataset (a list of arrays or Nones) from `sigma`: None, one number, or one per dataset."""
    if sigma is None:
        return [None] * count
    if np.ndim(sigma) == 0 and not isinstance(sigma, (list, tuple)):
        return [float(sigma)] * count
    sigma = list(sigma)
    if len(sigma) != count:
        raise ValueError(f"`sigma` must hold one entry per dataset ({count}), got {len(sigma)}")
    return sigma


# How far restitution data may stray outside [0, 1] by noise: 5σ where σ is given, else 0.1.
NOISE_MARGIN = 5.0


def _check_data(v0, restitution, sigma, i: int):
    """(v0, e, σ or None) of dataset `i`, checked as for `calibrate`, except that e may lie
    outside [0, 1] by up to `NOISE_MARGIN`·σ (0.1 where σ is inferred): measured restitution near 1
    exceeds it by its noise, and the Gaussian likelihood is defined there."""
    e = np.asarray(restitution, float)
    s = None if sigma is None else np.broadcast_to(np.asarray(sigma, float), np.shape(v0))
    v, _, s = check_restitution_data(v0, np.clip(e, 0.0, 1.0), s, f" (dataset {i})")
    margin = 0.1 if s is None else NOISE_MARGIN * s
    bad = ~np.isfinite(e) | (e < -margin) | (e > 1.0 + margin)
    if e.shape != v.shape or np.any(bad):
        j = int(np.argmax(bad)) if e.shape == v.shape else 0
        raise ValueError(
            f"`restitution` (dataset {i}) must be finite and within [0, 1] up to {NOISE_MARGIN:g}σ of "
            f"noise (0.1 with σ inferred); element {j} is {float(e.reshape(-1)[j])!r}"
        )
    return v, e, s


def _check_integers(**checks) -> None:
    """`ValueError` for each `name=(value, least, why)` whose value is not an integer ≥ least."""
    for name, (value, least, why) in checks.items():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ValueError(f"`{name}` must be an integer ≥ {least}{why}, got {value!r}")


def posterior_batch(
    models: AbstractForceModel | Sequence[AbstractForceModel],
    contacts: Contact | Sequence[Contact],
    v0: Sequence[ArrayLike],
    restitution: Sequence[ArrayLike],
    *,
    sigma=None,
    prior=None,
    method: str | None = None,
    num_chains: int = 4,
    num_samples: int = 1000,
    num_warmup: int = 1000,
    seed: int = 0,
    progress: bool | Callable = True,
    **solver_options,
) -> Posterior:
    """The posterior of many datasets in one vmapped, jit-compiled sampler: as [`posterior`][]
    for each, with `models`, `contacts`, `v0`, `restitution` (and `sigma`, where it is a sequence)
    holding one entry per dataset (m/s; restitution and σ dimensionless).

    **Returns:**

    A [`Posterior`][] whose fields carry a leading axis of the number of datasets.
    """
    _check_integers(
        num_chains=(num_chains, 2, " (R-hat needs it)"),
        num_samples=(num_samples, 10, " (R-hat needs it)"),
        num_warmup=(num_warmup, 20, ""),
        seed=(seed, 0, ""),
    )
    if seed >= 2**31:
        raise ValueError(f"`seed` must be below 2^31, got {seed!r}")
    if not (progress in (True, False, None) or callable(progress)):
        raise TypeError("`progress` must be True, False, None or a function (done, total)")
    v0, restitution = list(v0), list(restitution)
    count = len(v0)
    sigmas = _sigmas(sigma, count)
    models = [models] * count if isinstance(models, AbstractForceModel) else list(models)
    contacts = [contacts] * count if isinstance(contacts, Contact) else list(contacts)
    if not models or not isinstance(models[0], AbstractForceModel):
        raise TypeError("`models` must be a jaxcontact force model, or one per dataset")
    method = _choose_method(method, models[0])
    names = free_parameters(models[0])
    the_prior = make_prior(names, prior)
    checked = [
        _check_data(v, e, s, i) for i, (v, e, s) in enumerate(zip(v0, restitution, sigmas, strict=True))
    ]
    infer_noise = sigma is None
    start = time.perf_counter()
    calibration = calibrate_batch(
        models,
        contacts,
        [c[0] for c in checked],
        [np.clip(c[1], 0.0, 1.0) for c in checked],  # (the start only: noise may put e above 1)
        sigma=None if infer_noise else [c[2] for c in checked],
        method="master" if method == "master" else "lm",
        ode_check=False,  # (only the start is needed: no ODE re-check of the master fit)
        **solver_options,
    )
    _report(progress, f"started from the least-squares fit ({time.perf_counter() - start:.1f} s)")
    dtype = calibration.params.dtype
    data = _stack_data(calibration, checked, dtype)
    options = SolverOptions(**solver_options).traced(dtype)
    table = table_for(models[0]) if method == "master" else None
    shared = _Shared(cast(the_prior, dtype), options, table, infer_noise)
    u0 = _initial_points(calibration, the_prior, infer_noise, num_chains, seed)
    states, parameters, warmup_steps = _run_warmup(seed, u0, data, shared, num_warmup, progress, num_chains)
    draws, sigma_draws, divergent, acceptance, steps = _run_draws(
        seed, states, parameters, data, shared, num_samples, progress
    )
    values = draws if not infer_noise else np.concatenate([draws, sigma_draws[..., None]], axis=-1)
    rhat, ess = compiled("posterior_diagnostics", _diagnostics, (as_array(values),))
    return Posterior(
        model=calibration.model,
        contact=calibration.contact,
        names=names,
        method=method,
        prior=the_prior.description,
        bounds=the_prior.bounds,
        draws=as_array(draws),
        noise=as_array(sigma_draws),
        v0=calibration.v0,
        restitution=data.restitution,
        sigma=calibration.sigma,
        mask=calibration.mask,
        estimate=calibration.params,
        covariance=calibration.covariance,
        rhat=rhat,
        ess=ess,
        divergences=as_array(divergent.sum(axis=2)),
        acceptance=as_array(acceptance.mean(axis=2)),
        step_size=parameters["step_size"],
        gradient_evaluations=as_array(warmup_steps.sum(axis=1) + steps.sum(axis=(1, 2))),
    )


def _stack_data(calibration, checked, dtype) -> _Data:
    """The `_Data` of the datasets, at the calibration's padded length (the σ of padded points, and
    all of them where σ is inferred, set to 1)."""
    length = calibration.v0.shape[1]
    rows, observed = [], []
    for v, e, s in checked:
        sigma = np.ones(length)
        if s is not None:
            sigma[: v.size] = s
        rows.append(sigma)
        observed.append(pad(e, length, e[0]))
    return _Data(
        model=calibration.model,
        contact=calibration.contact,
        v0=calibration.v0,
        restitution=as_array(np.stack(observed), dtype),
        sigma=as_array(np.stack(rows), dtype),
        mask=calibration.mask,
    )


def _initial_points(calibration, prior: Prior, infer_noise: bool, num_chains: int, seed: int) -> Array:
    """Every chain's starting point (dataset, chain, coordinate), unconstrained: the least-squares
    estimate, jittered by half its standard error (or 5 % where that is not finite)."""
    rng = np.random.default_rng(seed)
    theta = np.asarray(calibration.params)
    errors = np.sqrt(np.abs(np.diagonal(np.asarray(calibration.covariance), axis1=-2, axis2=-1)))
    errors = np.where(np.isfinite(errors), errors, 0.05 * (1.0 + np.abs(theta)))
    jitter = rng.standard_normal((theta.shape[0], num_chains, theta.shape[1]))
    points = prior.unconstrain(theta[:, None, :] + 0.5 * errors[:, None, :] * jitter)
    if infer_noise:
        rms = np.maximum(np.asarray(calibration.rms), 1e-4)
        noise = np.log(rms)[:, None] + 0.1 * rng.standard_normal((theta.shape[0], num_chains))
        points = np.concatenate([points, noise[..., None]], axis=-1)
    return as_array(points, calibration.params.dtype)


def _run_warmup(seed, u0, data, shared, num_warmup, progress, num_chains):
    datasets = u0.shape[0]
    what = f"{num_chains} chains" + (f" × {datasets} datasets" if datasets > 1 else "")
    _report(progress, f"warm-up, {what} × {num_warmup} steps (the first call compiles, minutes)")
    start = time.perf_counter()
    args = (as_array(seed, jnp.int32), u0, data, shared, num_warmup)
    states, parameters, steps = compiled("posterior_warmup", _warmup, args)
    jax.block_until_ready(states)
    _report(progress, f"warm-up done in {time.perf_counter() - start:.1f} s")
    return states, parameters, np.asarray(steps)


def _run_draws(seed, states, parameters, data, shared, num_samples, progress):
    """The draws, in `PIECES` pieces (progress between them), trimmed to `num_samples`."""
    length = math.ceil(num_samples / PIECES)
    pieces = []
    start = time.perf_counter()
    for piece in range(math.ceil(num_samples / length)):
        args = (
            as_array(seed, jnp.int32),
            as_array(piece, jnp.int32),
            states,
            parameters,
            data,
            shared,
            length,
        )
        states, out = compiled("posterior_draws", _draws, args)
        pieces.append([np.asarray(x) for x in out])
        done = min((piece + 1) * length, num_samples)
        if callable(progress):
            progress(done, num_samples)
        elif progress:
            _report(progress, f"draws {done}/{num_samples} ({time.perf_counter() - start:.1f} s)")
    theta, sigma, divergent, acceptance, steps = (
        np.concatenate(x, axis=2)[:, :, :num_samples] for x in zip(*pieces, strict=True)
    )
    return theta, sigma, divergent, acceptance, steps


def posterior(
    model: AbstractForceModel,
    contact: Contact,
    v0: ArrayLike,
    restitution: ArrayLike,
    *,
    sigma=None,
    prior=None,
    method: str | None = None,
    num_chains: int = 4,
    num_samples: int = 1000,
    num_warmup: int = 1000,
    seed: int = 0,
    progress: bool | Callable = True,
    **solver_options,
) -> Posterior:
    """Sample the posterior of `model`'s damping parameters given measured restitution, by the
    No-U-Turn sampler through the exact derivatives of the restitution (blackjax).

    The data model is e_i = e_model(θ, v0_i) + ε_i with Gaussian ε_i of standard deviation σ_i; θ
    are the parameters [`calibrate`][jaxcontact.calibrate] fits, in its coordinates (log μ and n for
    [`NonNewtonianDashpot`][]; log C for the one-parameter models; log C and γ for [`PowerLaw`][]).

    **Arguments:**

    - `model`: a starting model of the class to sample (as for `calibrate`); the chains start at
        its least-squares fit, which the result keeps (`estimate`, `covariance`).
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `v0`: impact velocities, in m/s, 1-D.
    - `restitution`: the measured restitution at each, in [0, 1], or outside it by up to 5σ (0.1
        with σ inferred): noise puts measured values near 1 above it.
    - `sigma`: the standard deviation of each measurement (dimensionless): one number, one per point,
        or `None` to infer one common σ with a half-normal prior of scale 0.1 (then reported).
    - `prior`: `None` (flat in θ over the physical range: n or γ in [0.05, 3], log-dampings
        unbounded), a mapping `{name: (low, high)}` of bounds, a log-density function of θ (within
        the default bounds), or a [`Prior`][].
    - `method`: `"master"` (the default where a master table serves the model: the restitution read
        from it, ~100 ns a collision; a point leaving the table's range has zero density) or `"ode"`
        (the ODE solve, for every model; `**solver_options` apply).
    - `num_chains`, `num_samples`, `num_warmup`: the chains (≥ 2), the draws kept of each, and the
        warm-up steps of each (Stan's window adaptation of the step size and a dense mass matrix).
    - `seed`: the random seed (an integer).
    - `progress`: `True` (lines on stderr), `False`, or a function `(done, total)` of the draws.

    **Returns:**

    A [`Posterior`][]: the draws, R-hat, effective sample sizes, divergences, and `summary()`,
    `predict(v0)`, `to_arviz()`, `to_dict()`.
    """
    return posterior_batch(
        model,
        contact,
        [v0],
        [restitution],
        sigma=sigma if sigma is None or np.ndim(sigma) == 0 else [sigma],
        prior=prior,
        method=method,
        num_chains=num_chains,
        num_samples=num_samples,
        num_warmup=num_warmup,
        seed=seed,
        progress=progress,
        **solver_options,
    )[0]
