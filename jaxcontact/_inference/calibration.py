"""`Calibration`: the result of a fit, with its data, statistics and diagnosis."""

import equinox as eqx
import jax.numpy as jnp
import jax.tree_util as jtu
from jaxtyping import Array, ArrayLike, Bool, Float, Int
import numpy as np

from .._collide import collide
from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .fitting import STATUS


class Calibration(eqx.Module):
    """The result of [`calibrate`][] (or of [`calibrate_batch`][], whose fields then carry a
    leading batch axis; index it, `calibration[i]`, for one dataset).

    **Fields:**

    - `model`: the fitted force model, of the starting model's class (SI units).
    - `contact`: the [`Contact`][] it was fitted for.
    - `names`: the free parameters, e.g. `("log_mu", "n")` (natural log of μ in SI units) or
        `("log_damping",)`.
    - `params`: their fitted values, shape `(p,)`.
    - `covariance`, `standard_errors`: from the Gauss-Newton Hessian JᵀJ at the optimum,
        `(JᵀJ)⁻¹`, times the residual variance loss/(N - p) when no σ was given. `inf` where the
        parameters are not identifiable from the data (`identifiable` False), e.g. n from a single
        velocity.
    - `loss`: Σ r_i² at the result (see the module docstring: m²/s² without σ, a χ² with it).
    - `residuals`: r_i, shape `(N,)` (0 at padding).
    - `v0`, `restitution`, `sigma`, `mask`: the data (m/s, dimensionless); `sigma` is NaN where
        none was given; `mask` is False at padding.
    - `fitted_restitution`: the model's restitution at each `v0`.
    - `converged`: whether the optimiser met its tolerance within the budget, with everything
        finite and every simulated collision separating. `status` is the code behind it and `reason`
        says it in words.
    - `num_steps`: the optimiser's iterations; `loss_history`: the loss at each (NaN after the end).
    - `method`: `"optax"` or `"lm"`.
    """

    model: AbstractForceModel
    contact: Contact
    names: tuple[str, ...] = eqx.field(static=True)
    method: str = eqx.field(static=True)
    params: Float[Array, "*batch p"]
    covariance: Float[Array, "*batch p p"]
    loss: Float[Array, "*batch"]
    residuals: Float[Array, "*batch N"]
    v0: Float[Array, "*batch N"]
    restitution: Float[Array, "*batch N"]
    sigma: Float[Array, "*batch N"]
    mask: Bool[Array, "*batch N"]
    fitted_restitution: Float[Array, "*batch N"]
    status: Int[Array, "*batch"]
    identifiable: Bool[Array, "*batch"]
    num_steps: Int[Array, "*batch"]
    loss_history: Float[Array, "*batch steps"]

    @property
    def converged(self) -> Bool[Array, "*batch"]:
        return self.status == 0

    @property
    def standard_errors(self) -> Float[Array, "*batch p"]:
        return jnp.sqrt(jnp.diagonal(self.covariance, axis1=-2, axis2=-1))

    @property
    def reason(self) -> str | list[str]:
        """Why the fit stopped, in words (a list for a batch)."""
        status = np.asarray(self.status)
        if status.ndim == 0:
            return STATUS[int(status)]
        return [STATUS[int(s)] for s in status.reshape(-1)]

    @property
    def rms(self) -> Float[Array, "*batch"]:
        """The RMS misfit in restitution, sqrt(mean((e_fit - e)²)) over the data points."""
        err = jnp.where(self.mask, self.fitted_restitution - self.restitution, 0.0)
        return jnp.sqrt(jnp.sum(err**2, axis=-1) / jnp.sum(self.mask, axis=-1))

    def __len__(self):
        if self.loss.ndim == 0:
            raise TypeError("a single Calibration has no length")
        return self.loss.shape[0]

    def __getitem__(self, i) -> "Calibration":
        if self.loss.ndim == 0:
            raise TypeError("a single Calibration cannot be indexed")
        return jtu.tree_map(lambda x: x[i], self)

    def _single(self):
        if self.loss.ndim != 0:
            raise TypeError("index a batched Calibration first, calibration[i]")

    def parameters(self) -> dict[str, tuple[float, float]]:
        """The fitted parameters in SI units with their standard errors, `{name: (value, error)}`:
        `mu` (N m⁻¹ (m/s)^-n) and `n`, or `damping` (N m^-β (m/s)^-γ) and, for a PowerLaw, `gamma`.
        The error of a log-parameter p = exp(θ) is the linearised p·se(θ)."""
        self._single()
        out = {}
        values, errors = np.asarray(self.params), np.asarray(self.standard_errors)
        for name, value, err in zip(self.names, values, errors, strict=True):
            if name.startswith("log_"):
                out[name[4:]] = (float(np.exp(value)), float(np.exp(value) * err))
            else:
                out[name] = (float(value), float(err))
        return out

    def predict(self, v0: ArrayLike, **solver_options) -> Array:
        """The fitted model's restitution at impact velocities `v0` (m/s), any shape."""
        self._single()
        return collide(self.model, self.contact, v0, **solver_options).restitution

    def summary(self) -> str:
        """A few lines for people: parameters ± standard errors, RMS misfit, convergence."""
        if self.loss.ndim != 0:
            return "\n\n".join(self[i].summary() for i in range(len(self)))
        lines = [f"{type(self.model).__name__} fitted by {self.method} to {int(np.sum(self.mask))} points"]
        units = {"mu": "N m^-1 (m/s)^-n", "damping": "SI", "n": "", "gamma": ""}
        for name, (value, err) in self.parameters().items():
            lines.append(f"  {name:8s} = {value:.6g} ± {err:.2g} {units[name]}".rstrip())
        lines.append(f"  RMS misfit in restitution = {float(self.rms):.3g}")
        lines.append(
            f"  {'converged' if bool(self.converged) else 'NOT converged'}: {self.reason}, "
            f"{int(self.num_steps)} iterations"
        )
        if not bool(self.identifiable):
            lines.append("  the parameters are not identifiable from these data (singular JᵀJ)")
        return "\n".join(lines)
