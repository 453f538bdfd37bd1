"""Posterior sampling: the whole uncertainty of a calibration, by the No-U-Turn sampler (blackjax)
through the exact derivatives of the restitution.

The model of the data is e_i = e_model(θ, v0_i) + ε_i, ε_i ~ N(0, σ_i²), with θ the fitted
parameters in the coordinates of `Calibration.params` ((log μ, n) for the non-Newtonian dashpot).
The prior is flat inside bounds (`priors.Prior`); the sampler moves in unconstrained coordinates u
(θ = logistic or exponential maps of u, their log-Jacobian added to the log density). With σ not
given, one noise scale for all points is sampled as well, with a half-normal prior of scale
`NOISE_SCALE`.

The sampler itself (blackjax's NUTS, over many chains of many datasets) is `nuts`.
"""

from collections.abc import Callable, Sequence
import time

import equinox as eqx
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
from .nuts import AbstractTarget, check_settings, diagnostics, report, run_draws, run_warmup
from .posterior import Posterior
from .priors import make_prior, NOISE_SCALE, Prior


class _Data(eqx.Module):
    """The datasets (leading axis), padded to one length: the least-squares model, the contact,
    velocities (m/s), restitution, its σ (1 where padded or inferred) and the mask of real points."""

    model: AbstractForceModel
    contact: Contact
    v0: Array
    restitution: Array
    sigma: Array
    mask: Array


class _Shared(AbstractTarget):
    """What every dataset's log density shares: the prior, the solver options, the master table
    (`None` on the ODE path), and whether σ is sampled."""

    prior: Prior
    options: SolverOptions
    table: MasterTable | None
    infer_noise: bool = eqx.field(static=True)

    def log_density(self, u, data: _Data):
        """The log posterior density (up to a constant) of one dataset at unconstrained
        coordinates u; -inf where it is not finite or, on the master path, where a point leaves
        the table's range."""
        p = len(self.prior.names)
        theta, log_jacobian = self.prior.constrain(u[:p])
        _, family = Family.encode(data.model, data.contact, u.dtype)
        restitution = model_restitution(family, data.contact, self.options, self.table)
        e, inside = restitution(theta, data.v0)
        if self.infer_noise:
            sigma = jnp.broadcast_to(jnp.exp(u[p]), data.v0.shape)
            # The half-normal prior on σ, and the log-Jacobian of σ = exp(u_p).
            log_jacobian = log_jacobian + u[p] - 0.5 * (jnp.exp(u[p]) / NOISE_SCALE) ** 2
        else:
            sigma = data.sigma
        r = (e - data.restitution) / sigma
        total = jnp.sum(jnp.where(data.mask, -0.5 * r**2 - jnp.log(sigma), 0.0))
        total = total + log_jacobian + self.prior.log_prior(theta)
        if self.table is not None:
            total = jnp.where(jnp.all((inside > 0.5) | ~data.mask), total, -jnp.inf)
        return jnp.where(jnp.isfinite(total), total, -jnp.inf)

    def record(self, u):
        """(θ, σ; NaN where σ is given)."""
        p = len(self.prior.names)
        theta, _ = self.prior.constrain(u[:p])
        sigma = jnp.exp(u[p]) if self.infer_noise else jnp.full((), jnp.nan, theta.dtype)
        return theta, sigma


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
    check_settings(num_chains, num_samples, num_warmup, seed, progress)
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
    report(progress, f"started from the least-squares fit ({time.perf_counter() - start:.1f} s)")
    dtype = calibration.params.dtype
    data = _stack_data(calibration, checked, dtype)
    options = SolverOptions(**solver_options).traced(dtype)
    table = table_for(models[0]) if method == "master" else None
    shared = _Shared(cast(the_prior, dtype), options, table, infer_noise)
    u0 = _initial_points(calibration, the_prior, infer_noise, num_chains, seed)
    states, parameters, warmup_steps = run_warmup("posterior", seed, u0, shared, data, num_warmup, progress)
    draws, sigma_draws, divergent, acceptance, steps = run_draws(
        "posterior", seed, states, parameters, shared, data, num_samples, progress
    )
    values = draws if not infer_noise else np.concatenate([draws, sigma_draws[..., None]], axis=-1)
    rhat, ess = compiled("posterior_diagnostics", diagnostics, (as_array(values),))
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
