"""Priors for posterior sampling: flat inside bounds on the fitted parameters (the coordinates of
`Calibration.params`), times a user's log-density where given, and the change of variables that
lets a sampler move on the whole real line."""

from collections.abc import Callable, Mapping

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float
import numpy as np

from .._util.arrays import as_array

# The physical range of the power-law index (and of a PowerLaw's free γ): the master tables' range.
INDEX_RANGE = (0.05, 3.0)

# The noise scale σ, when it is inferred, has a half-normal prior of this scale (dimensionless, in
# restitution): weakly informative, since measured restitution rarely scatters by more than 0.1.
NOISE_SCALE = 0.1


def default_bounds(names: tuple[str, ...]) -> np.ndarray:
    """(low, high) for each fitted parameter: the index in `INDEX_RANGE`, log-dampings free."""
    return np.array([INDEX_RANGE if name in ("n", "gamma") else (-np.inf, np.inf) for name in names])


class Prior(eqx.Module):
    """A prior on the fitted parameters θ, in the coordinates of `Calibration.params` (e.g.
    (log μ, n) for the non-Newtonian dashpot): flat inside `bounds`, times `exp(log_density(θ))`
    where a log-density is given.

    **Arguments:**

    - `names`: the parameters' names, as `Calibration.names`.
    - `bounds`: `(low, high)` for each, in its own units (log-parameters of SI values are
        dimensionless, the index n too); ±inf for an open end.
    - `log_density`: `None`, or a JAX-traceable function of θ (a 1-D array) giving the log prior
        density (up to a constant) inside the bounds.
    - `description`: how the prior is stated in summaries (made from the rest when empty).
    """

    names: tuple[str, ...] = eqx.field(static=True)
    bounds: Float[Array, "params 2"]
    log_density: Callable | None = eqx.field(static=True)
    description: str = eqx.field(static=True)

    def __init__(self, names, bounds, log_density=None, description=""):
        self.names = tuple(names)
        self.bounds = as_array(np.asarray(bounds, float))
        self.log_density = log_density
        self.description = description or _describe(self.names, np.asarray(bounds, float), log_density)

    def __check_init__(self):
        bounds = np.asarray(self.bounds)
        if bounds.shape != (len(self.names), 2):
            raise ValueError(
                f"`bounds` must hold (low, high) for each of {self.names}, got shape {bounds.shape}"
            )
        if np.any(np.isnan(bounds)) or np.any(bounds[:, 0] >= bounds[:, 1]):
            raise ValueError(f"each bound must have low < high (and no NaN), got {bounds.tolist()}")
        if self.log_density is not None and not callable(self.log_density):
            raise TypeError("`log_density` must be a function of the parameters, or None")

    def constrain(self, u: Float[Array, " params"]) -> tuple[Float[Array, " params"], Float[Array, ""]]:
        """(θ, log|dθ/du|) for the unconstrained coordinates u: a logistic map onto a finite
        interval, an exponential onto a half-line, the identity on the real line."""
        low, high = self.bounds[:, 0], self.bounds[:, 1]
        finite_low, finite_high = jnp.isfinite(low), jnp.isfinite(high)
        lo, hi = jnp.where(finite_low, low, 0.0), jnp.where(finite_high, high, 1.0)
        both = lo + (hi - lo) * jax.nn.sigmoid(u)
        both_jac = jnp.log(hi - lo) + jax.nn.log_sigmoid(u) + jax.nn.log_sigmoid(-u)
        theta = jnp.select(
            [finite_low & finite_high, finite_low, finite_high], [both, lo + jnp.exp(u), hi - jnp.exp(u)], u
        )
        jac = jnp.select([finite_low & finite_high, finite_low | finite_high], [both_jac, u], 0.0)
        return theta, jnp.sum(jac)

    def unconstrain(self, theta) -> np.ndarray:
        """The inverse of `constrain` (numpy), with θ first moved a hair inside its bounds."""
        theta = np.asarray(theta, float)
        low, high = np.asarray(self.bounds)[:, 0], np.asarray(self.bounds)[:, 1]
        width = np.where(np.isfinite(high - low), high - low, 1.0)
        theta = np.clip(theta, low + 1e-6 * width, high - 1e-6 * width)
        with np.errstate(divide="ignore", invalid="ignore"):
            fraction = (theta - low) / width
            both = np.log(fraction) - np.log1p(-fraction)
            return np.select(
                [np.isfinite(low) & np.isfinite(high), np.isfinite(low), np.isfinite(high)],
                [both, np.log(theta - low), np.log(high - theta)],
                theta,
            )

    def log_prior(self, theta) -> Float[Array, ""]:
        """The log prior density at θ inside the bounds (0 for a flat prior)."""
        return jnp.asarray(0.0, theta.dtype) if self.log_density is None else self.log_density(theta)


def _describe(names, bounds, log_density) -> str:
    parts = []
    for name, (low, high) in zip(names, bounds, strict=True):
        parts.append(
            f"{name} in [{low:g}, {high:g}]"
            if np.all(np.isfinite((low, high)))
            else f"{name} in ({low:g}, {high:g})"
        )
    text = "flat in (" + ", ".join(names) + ") over " + ", ".join(parts)
    return text + (", times the user's log-density" if log_density is not None else "")


def make_prior(names: tuple[str, ...], prior, defaults=None) -> Prior:
    """The `Prior` that `posterior`'s `prior` argument asks for: `None` (flat over the physical
    range), a `Prior`, a mapping `{name: (low, high)}` (bounds replacing the defaults), or a
    log-density function of θ (within the default bounds). `defaults`: the default bounds,
    (params, 2), where not `default_bounds(names)`."""
    bounds = default_bounds(names) if defaults is None else np.array(defaults, float)
    if prior is None:
        return Prior(names, bounds)
    if isinstance(prior, Prior):
        if prior.names != tuple(names):
            raise ValueError(f"the prior is on {prior.names}, but the model's parameters are {tuple(names)}")
        return prior
    if isinstance(prior, Mapping):
        unknown = set(prior) - set(names)
        if unknown:
            raise ValueError(f"bounds for unknown parameters {sorted(unknown)}; the parameters are {names}")
        for i, name in enumerate(names):
            if name in prior:
                bounds[i] = np.asarray(prior[name], float)
        return Prior(names, bounds)
    if callable(prior):
        return Prior(names, bounds, log_density=prior)
    raise TypeError(
        f"`prior` must be None, a Prior, a mapping of bounds or a function, got {type(prior).__name__}"
    )
