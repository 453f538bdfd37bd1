"""The posterior of friction given measured oblique impacts: `posterior_oblique` samples μ (and,
where fitted, the tangential stiffness and the normal damping) by the No-U-Turn sampler through
the exact derivatives of the oblique solve; `ObliquePosterior` is its result.

The data model is y_i = f_i(θ) + ε_i, ε_i ~ N(0, (s·σ_i)²): f_i the oblique solve's value of
measurement i (tangential restitution, rebound angle or rebound spin), σ_i its stated uncertainty.
With `scale_sigma` (the default) the common factor s is sampled too, flat in log s: digitised
data carry no uncertainty of their own, only relative weights (as `calibrate_oblique`'s standard
errors are scaled by the residual variance). Otherwise s = 1.
"""

from collections.abc import Callable

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int
import numpy as np

from .._physics.contact import Contact
from .._physics.friction import Friction
from .._physics.measurements import ObliqueMeasurements
from .._physics.models import AbstractForceModel
from .._solve.outcome import Outcome
from .._util.arrays import as_array
from .._util.compiled import compiled
from .nuts import AbstractTarget, check_settings, diagnostics, report, sample_piecewise
from .oblique import fit_prepared, ObliqueCalibration, ObliqueProblem, prepare, STEPS, TOL
from .posterior import all_mixed, RHAT_LIMIT
from .priors import INDEX_RANGE, make_prior, Prior

# The default prior is flat in θ (the logs of μ, of the stiffness, of the dampings) over these
# ranges: μ in [1e-3, 10], the others within a factor 1e3 of their start.
MU_RANGE = (1e-3, 10.0)
FACTOR = 1e3


class ObliquePosterior(eqx.Module):
    """The result of [`posterior_oblique`][jaxcontact.posterior_oblique].

    **Fields:**

    - `calibration`: the least-squares fit the chains started from, an
        [`ObliqueCalibration`][jaxcontact.ObliqueCalibration] (its `standard_errors` are the
        Gaussian approximation of this posterior).
    - `names`: the sampled parameters, as `calibration.names` (`"log_mu"`, `"log_stiffness"`,
        `"normal_log_damping"`, ...: natural logs of SI values).
    - `prior`: the prior, in words; `bounds`: its (low, high) per parameter, in θ.
    - `draws`: (chain, sample, parameter), θ.
    - `scale`: (chain, sample), the draws of the factor s on every σ, or NaN where s = 1.
    - `rhat`, `ess`: R-hat and bulk effective sample size of each parameter (then s, if sampled).
    - `divergences`: divergent transitions per chain; `acceptance`: mean acceptance per chain;
        `step_size`: the adapted step size per chain.
    - `gradient_evaluations`: the log-density gradients computed, over all chains; each costs one
        oblique solve with its derivatives per data point.
    """

    calibration: ObliqueCalibration
    names: tuple[str, ...] = eqx.field(static=True)
    prior: str = eqx.field(static=True)
    bounds: Float[Array, "params 2"]
    draws: Float[Array, "chains samples params"]
    scale: Float[Array, "chains samples"]
    rhat: Float[Array, " quantities"]
    ess: Float[Array, " quantities"]
    divergences: Int[Array, " chains"]
    acceptance: Float[Array, " chains"]
    step_size: Float[Array, " chains"]
    gradient_evaluations: Int[Array, ""]

    @property
    def scale_sampled(self) -> bool:
        """Whether the factor s on σ was sampled."""
        return bool(np.all(np.isfinite(np.asarray(self.scale))))

    @property
    def quantities(self) -> tuple[str, ...]:
        """The names of `rhat` and `ess`: the parameters, then `"scale"` where s was sampled."""
        return self.names + (("scale",) if self.scale_sampled else ())

    @property
    def mixed(self) -> bool:
        """Whether every R-hat is at most 1.01 (and finite)."""
        return all_mixed(self.rhat)

    def values(self) -> np.ndarray:
        """All draws, (chain × sample, quantity), in the order of `quantities` (θ, then s)."""
        draws = np.asarray(self.draws).reshape(-1, len(self.names))
        if self.scale_sampled:
            draws = np.concatenate([draws, np.asarray(self.scale).reshape(-1, 1)], axis=1)
        return draws

    def summary(self) -> str:
        """A few lines for people: each parameter in its own SI units (μ, not log μ), its mean,
        sd and 5-50-95 % quantiles with R-hat and ESS, the least-squares estimate beside it, and
        divergences and mixing, flagged."""
        chains, samples = self.draws.shape[:2]
        data, cal = self.calibration.data, self.calibration
        lines = [
            f"posterior of {type(cal.model).__name__} with {cal.friction.tangential} "
            f"friction by NUTS on the oblique solve: {chains} chains × {samples} draws, "
            f"{np.asarray(data.value).size} points ({data.source or 'no source given'})",
            f"  prior: {self.prior}",
            "  noise: " + ("σ_i·s, s sampled (flat in log s)" if self.scale_sampled else "σ_i as given"),
            "  " + " ".join(f"{h:>16s}" if i == 0 else f"{h:>10s}" for i, h in enumerate(_HEADER)),
        ]
        values, rhat, ess = self.values(), np.asarray(self.rhat), np.asarray(self.ess)
        for j, name in enumerate(self.quantities):
            label, x = _natural(name, values[:, j])
            q = np.quantile(x, [0.05, 0.5, 0.95])
            lines.append(
                f"  {label:>16s} {x.mean():10.5g} {x.std(ddof=1):10.3g} "
                + " ".join(f"{v:10.5g}" for v in q)
                + f" {rhat[j]:10.3f} {ess[j]:10.0f}"
            )
        estimate = np.asarray(self.calibration.params)
        errors = np.asarray(self.calibration.standard_errors)
        parts = []
        for name, v, e in zip(self.names, estimate, errors, strict=True):
            label, value = _natural(name, np.asarray(v))
            spread = e * value if label != name else e  # (the delta method, for a log)
            parts.append(f"{label} = {float(value):.5g} ± {float(spread):.2g}")
        lines.append("  least squares (Gaussian): " + ", ".join(parts))
        divergent = int(np.sum(np.asarray(self.divergences)))
        lines.append(
            f"  WARNING: {divergent} divergent transitions of {chains * samples}: the draws near them may "
            "be biased"
            if divergent
            else f"  no divergent transitions of {chains * samples}"
        )
        if self.mixed:
            lines.append(f"  mixed: every R-hat ≤ {RHAT_LIMIT}")
        else:
            worst = f"{np.nanmax(rhat):.3f}"
            lines.append(f"  WARNING: the chains have not mixed (R-hat up to {worst}); take more draws")
        return "\n".join(lines)


_HEADER = ("", "mean", "sd", "5%", "50%", "95%", "R-hat", "ESS")


def _natural(name: str, x):
    """(the label, the values) of a quantity in its own units: exp of a log, e.g. μ of log μ."""
    if "log_" in name:
        return name.replace("log_", ""), np.exp(x)
    return name, x


class _Target(AbstractTarget):
    """The log posterior density of the oblique data at u, the whitened coordinates: the prior's
    unconstrained coordinates of θ, then log s, are `centre + whiten @ u`, so that the posterior
    is near a standard normal in u (the least-squares fit's Gaussian) and the sampler's first
    warm-up steps are neither tiny nor wild. Where s is not sampled (`scale_sigma` False, traced
    so that one compile serves both), the last coordinate is an independent standard normal that
    nothing depends on, and s = 1."""

    prior: Prior
    problem: ObliqueProblem
    centre: Float[Array, " coordinates"]
    whiten: Float[Array, "coordinates coordinates"]
    scale_sigma: Bool[Array, ""]

    def log_density(self, u, data: ObliqueMeasurements):
        return _log_density(u, self, data)

    def plain_log_density(self, u, data: ObliqueMeasurements):
        """The log density itself, differentiated in any mode (`log_density` is it, with its
        derivative by forward mode)."""
        p = len(self.prior.names)
        v = self.centre + self.whiten @ u  # (a constant Jacobian)
        theta, log_jacobian = self.prior.constrain(v[:p])
        problem = eqx.tree_at(lambda q: q.data, self.problem, data)
        fitted, outcome = problem.values(theta)
        r = (fitted - data.value) / data.sigma
        log_s = jnp.where(self.scale_sigma, v[p], 0.0)
        # Flat in log s: the likelihood's -N·log s, nothing from the prior.
        total = -0.5 * jnp.sum(r**2) * jnp.exp(-2.0 * log_s) - r.shape[0] * log_s
        total = total + jnp.where(self.scale_sigma, 0.0, -0.5 * u[p] ** 2)
        total = total + log_jacobian + self.prior.log_prior(theta)
        # A captured impact has no rebound: zero density there.
        total = jnp.where(jnp.all(outcome == Outcome.SEPARATED), total, -jnp.inf)
        return jnp.where(jnp.isfinite(total), total, -jnp.inf)

    def record(self, u):
        p = len(self.prior.names)
        v = self.centre + self.whiten @ u
        theta, _ = self.prior.constrain(v[:p])
        return theta, jnp.where(self.scale_sigma, jnp.exp(v[p]), jnp.nan)


@eqx.filter_custom_jvp
def _forward_log_density(u, target: _Target, data: ObliqueMeasurements):
    """`target`'s log density at u, whose derivative in u is its gradient by forward mode
    (`jax.jacfwd`: one tangent per coordinate, a few) applied to the tangent. Reverse mode (the
    sampler's `jax.grad`) then transposes only that product: the oblique solve is never
    differentiated backwards, which costs more here. Only u is differentiated: the tangents of
    `target` and `data` are ignored (nothing here differentiates with respect to them)."""
    return target.plain_log_density(u, data)


@_forward_log_density.def_jvp
def _(primals, tangents):
    u, target, data = primals

    def twice(x):
        y = target.plain_log_density(x, data)
        return y, y

    gradient, value = jax.jacfwd(twice, has_aux=True)(u)
    return value, gradient @ tangents[0]


# Jitted, so that JAX traces the oblique solve once and reuses that trace wherever the sampler's
# loops call it (each call would otherwise trace the whole solve again: most of a first call's time).
_log_density = eqx.filter_jit(_forward_log_density)


def _default_bounds(names, theta0) -> np.ndarray:
    """μ in `MU_RANGE`; the stiffness and the dampings within `FACTOR` of the start; n in
    `INDEX_RANGE`."""
    bounds = []
    for name, start in zip(names, np.asarray(theta0), strict=True):
        if name == "log_mu":
            bounds.append(np.log(MU_RANGE))
        elif "log_" in name:
            bounds.append((start - np.log(FACTOR), start + np.log(FACTOR)))
        else:
            bounds.append(INDEX_RANGE)
    return np.array(bounds, float)


def _whitening(calibration, prior: Prior, scale_sigma: bool):
    """(centre, matrix): the least-squares fit in the prior's unconstrained coordinates (then
    log s at the RMS misfit, or 0 where s is not sampled), and the Cholesky factor of its Gaussian
    covariance there (dθ/du by central differences of `Prior.constrain`; log s's sd 1/√(2N), or 1).
    With the σ as given, the covariance unscaled by the residual variance. Where the fit's covariance
    is not finite, 5 % of each coordinate's scale instead."""
    theta = np.asarray(calibration.params, float)
    covariance = np.asarray(calibration.covariance, float)
    n = np.asarray(calibration.residuals).size
    if not scale_sigma:  # (the σ as given: without the residual variance's scaling)
        covariance = covariance / (float(calibration.rms) ** 2 * n / max(n - theta.size, 1))
    if not np.all(np.isfinite(covariance)):
        covariance = np.diag((0.05 * (1.0 + np.abs(theta))) ** 2)
    centre = prior.unconstrain(theta)
    h = 1e-6  # (the map is elementwise)
    up, down = (np.asarray(prior.constrain(jnp.asarray(centre + d))[0]) for d in (h, -h))
    slope = (up - down) / (2 * h)
    matrix = np.linalg.cholesky(covariance / np.outer(slope, slope))
    centre = np.append(centre, np.log(max(float(calibration.rms), 1e-3)) if scale_sigma else 0.0)
    zeros = np.zeros((theta.size, 1))
    matrix = np.block([[matrix, zeros], [zeros.T, 1 / np.sqrt(2 * n) if scale_sigma else 1.0]])
    return as_array(centre, calibration.params.dtype), as_array(matrix, calibration.params.dtype)


def posterior_oblique(
    model: AbstractForceModel,
    friction: Friction,
    contact: Contact,
    data: ObliqueMeasurements,
    *,
    fit: tuple[str, ...] = ("mu",),
    prior=None,
    scale_sigma: bool = True,
    num_chains: int = 4,
    num_samples: int = 1000,
    num_warmup: int = 1000,
    seed: int = 0,
    progress: bool | Callable = True,
    **solver_options,
) -> ObliquePosterior:
    """Sample the posterior of friction (μ, and where `fit` names them the tangential stiffness
    and the normal damping) given measured oblique impacts of a sphere on a wall, by the No-U-Turn
    sampler (blackjax) through the exact derivatives of
    [`collide_oblique`][jaxcontact.collide_oblique].

    **Arguments:**

    - `model`, `friction`, `contact`, `data`, `fit`, `**solver_options`: as for
        [`calibrate_oblique`][jaxcontact.calibrate_oblique], whose least-squares fit the chains
        start from (SI units: m/s, rad, Pa or N/m).
    - `prior`: `None` (flat in θ, the logs, over μ in [1e-3, 10] and within a factor 1e3 of the
        start for the stiffness and the dampings; a power-law index in [0.05, 3]), a mapping
        `{name: (low, high)}` of bounds in θ, a log-density function of θ (within the default
        bounds), or a [`Prior`][jaxcontact.Prior].
    - `scale_sigma`: sample a common factor s on every σ (flat in log s; the default, for data
        whose σ are only relative weights), or take the σ as given (`False`).
    - `num_chains`, `num_samples`, `num_warmup`: the chains (≥ 2), the draws kept of each, and the
        warm-up steps of each, in pieces of 10: each chain's step size adapted towards an
        acceptance rate of 0.8 after each piece, a dense mass matrix from the positions of the
        middle half. The chains move in coordinates whitened by the least-squares covariance, so a
        short warm-up (100) often serves; R-hat and ESS say whether it did.
    - `seed`: the random seed (an integer).
    - `progress`: `True` (lines on stderr), `False`, or a function `(done, total)` of the draws.

    **Returns:**

    An [`ObliquePosterior`][jaxcontact.ObliquePosterior]: the draws, R-hat, effective sample
    sizes, divergences, and `summary()`.
    """
    check_settings(num_chains, num_samples, num_warmup, seed, progress)
    if not isinstance(scale_sigma, bool):
        raise TypeError(f"`scale_sigma` must be True or False, got {scale_sigma!r}")
    problem, theta0, names, family = prepare(model, friction, contact, data, tuple(fit), solver_options)
    the_prior = make_prior(names, prior, _default_bounds(names, theta0))
    calibration = fit_prepared(problem, theta0, names, family, friction.tangential, STEPS, TOL)
    if int(calibration.status) not in (0, 1):
        raise ValueError(f"the least-squares start failed: {calibration.reason}")
    what = "posterior_oblique"
    report(progress, f"started from the least-squares fit ({int(calibration.num_steps)} steps)", what)
    centre, whiten = _whitening(calibration, the_prior, scale_sigma)
    target = _Target(the_prior, problem, centre, whiten, as_array(scale_sigma))
    # Every chain starts near the least-squares fit: half a standard deviation away, at random.
    jitter = 0.5 * np.random.default_rng(seed).standard_normal((1, num_chains, centre.shape[0]))
    u0 = as_array(jitter, centre.dtype)
    batch = jax.tree_util.tree_map(lambda x: x[None], problem.data)
    chains = f"{num_chains} chains × ({num_warmup} warm-up + {num_samples} draws)"
    report(progress, f"NUTS, {chains} (the first call compiles, a minute or two)", what)
    out, warmup_steps, step_size = sample_piecewise(
        what, seed, u0, target, batch, num_warmup, num_samples, progress, what
    )
    draws, scale, divergent, acceptance, steps = out
    values = np.concatenate([draws, scale[..., None]], axis=-1) if scale_sigma else draws
    rhat, ess = compiled("posterior_diagnostics", diagnostics, (as_array(values),))
    return ObliquePosterior(
        calibration=calibration,
        names=names,
        prior=the_prior.description,
        bounds=the_prior.bounds,
        draws=as_array(draws[0]),
        scale=as_array(scale[0]),
        rhat=rhat[0],
        ess=ess[0],
        divergences=as_array(divergent[0].sum(axis=1)),
        acceptance=as_array(acceptance[0].mean(axis=1)),
        step_size=as_array(step_size[0]),
        gradient_evaluations=as_array(int(warmup_steps.sum() + steps.sum())),
    )
