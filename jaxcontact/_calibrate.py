"""Calibration: fit a force model's damping parameters to measured restitution, by differentiating
the terminal-velocity misfit through the diffrax solve and its event times.

The loss is the paper's (Alizadeh et al. 2013, Section 4): at each measured point (v0_i, e_i) the
simulated terminal velocity v_end,i = -e_sim,i·v0_i is compared with the measured -e_i·v0_i,

    r_i = (v_end,i - (-e_i·v0_i)) / s_i,    loss = Σ r_i²,

with s_i = v0_i·σ_i when restitution errors σ_i are given (so r_i = (e_sim,i - e_i)/σ_i and the loss
is a χ²), and s_i = 1 m/s otherwise (the paper's unweighted misfit, in m²/s²).

Every model is fitted internally as the [`PowerLaw`][] family with traced exponents, so that one
compilation serves every model with the same number of free parameters (Kuwabara-Kono, Tsuji,
Lee-Herrmann and the linear spring-dashpot share one; the non-Newtonian dashpot has its own).
"""

from collections.abc import Callable, Sequence
import math
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.sharding import Mesh, NamedSharding, PartitionSpec
import jax.tree_util as jtu
from jaxtyping import Array, ArrayLike, Bool, Float, Int
import numpy as np
import optax
import optimistix as optx

from ._collide import _cast, _check_batching, _collide_one, collide, SolverOptions
from ._contact import Contact
from ._models import (
    _AbstractHertzDashpot,
    AbstractForceModel,
    KuwabaraKono,
    LeeHerrmann,
    LinearSpringDashpot,
    NonNewtonianDashpot,
    PowerLaw,
    Tsuji,
)

_STATUS = (
    "converged",
    "the step budget ran out before the tolerance was met",
    "the loss or the parameters became non-finite",
    "a simulated collision did not separate at the fitted parameters",
    "the power-law index left its valid range (0 < n ≤ 5 for NonNewtonianDashpot, γ > 0 for PowerLaw); "
    "the starting model is returned",
)


def _names(model: AbstractForceModel) -> tuple[str, ...]:
    """The free parameters of `model`'s class, in the order of `Calibration.params`."""
    if isinstance(model, NonNewtonianDashpot):
        return ("log_mu", "n")
    if isinstance(model, PowerLaw):
        return ("log_damping", "gamma")
    if isinstance(model, (_AbstractHertzDashpot, LinearSpringDashpot)):
        return ("log_damping",)
    raise ValueError(
        f"{type(model).__name__} has no damping parameters to calibrate; pass a NonNewtonianDashpot, "
        "KuwabaraKono, Tsuji, LeeHerrmann, LinearSpringDashpot or PowerLaw as the starting model"
    )


class _Family(eqx.Module):
    """A model as the PowerLaw family: F = -K δ^α - exp(θ₀ + offset)·δ^β·sign(v)|v|^γ, with γ = θ₁
    when the model has two free parameters."""

    alpha: Array
    beta: Array
    gamma: Array
    stiffness: Array
    offset: Array
    gamma_max: Array  # the largest valid γ = θ₁ (5 for the non-Newtonian dashpot's n)

    def valid(self, theta):
        """Whether θ is inside the model's domain (γ in (0, gamma_max] when γ is free)."""
        return (theta[1] > 0) & (theta[1] <= self.gamma_max) if theta.shape[0] == 2 else jnp.array(True)

    def model(self, theta):
        gamma = theta[1] if theta.shape[0] == 2 else self.gamma
        return PowerLaw(self.alpha, self.beta, gamma, jnp.exp(theta[0] + self.offset), self.stiffness)


def _encode(model: AbstractForceModel, contact: Contact, dtype):
    """(θ, family) for one model and contact: θ = (log μ, n) or (log C,) etc."""
    names = _names(model)
    alpha, beta, gamma = model.exponents()
    offset = math.log(4.0 * math.pi) if isinstance(model, NonNewtonianDashpot) else 0.0
    gamma_max = 5.0 if isinstance(model, NonNewtonianDashpot) else math.inf
    log_damping = jnp.log(model.damping_coefficient(contact)) - offset
    theta = jnp.stack([log_damping, jnp.asarray(gamma, dtype)]) if len(names) == 2 else log_damping[None]
    as_array = lambda x: jnp.asarray(x, dtype)  # noqa: E731
    family = _Family(
        *map(as_array, (alpha, beta, gamma, model.stiffness(contact), offset, gamma_max)),
    )
    return theta.astype(dtype), family


def _decode(start: AbstractForceModel, theta: Array) -> AbstractForceModel:
    """The model of `start`'s class at parameters θ."""
    damping = jnp.exp(theta[0])
    if isinstance(start, NonNewtonianDashpot):
        return NonNewtonianDashpot(damping, theta[1])
    if isinstance(start, PowerLaw):
        return PowerLaw(start.alpha, start.beta, theta[1], damping, start.stiffness_)
    if isinstance(start, LinearSpringDashpot):
        return LinearSpringDashpot(start.stiffness_, damping)
    return type(start)(damping)


class _Data(eqx.Module):
    """One dataset, padded: velocities (m/s), restitution, weights 1/s_i (0 where padded)."""

    v0: Array
    restitution: Array
    weight: Array
    mask: Array

    def residuals(self, e):
        """r_i = w_i·v0_i·(e_i - e_model,i) for the model's restitution `e`."""
        return self.weight * self.v0 * (self.restitution - e)

    def residual_jacobian(self, jacobian):
        """∂r/∂θ from ∂e_model/∂θ."""
        return -(self.weight * self.v0)[:, None] * jacobian


class _Config(eqx.Module):
    method: str = eqx.field(static=True)
    gradients: str = eqx.field(static=True)
    optimizer: Any = eqx.field(static=True)
    buffer: int = eqx.field(static=True)  # the length of the loss history, ≥ steps
    weighted: bool = eqx.field(static=True)
    progress: Callable | None = eqx.field(static=True)
    options: SolverOptions
    steps: Array
    tol: Array


def _simulate(theta, family, contact, v0, options):
    """The model's restitution and separation flags at the velocities `v0`, at parameters θ."""
    out = jax.vmap(_collide_one, in_axes=(None, None, 0, None))(family.model(theta), contact, v0, options)
    return out.restitution, out.separated


def _simulate_with_jacobian(theta, family, contact, v0, config):
    """(e, ∂e/∂θ, separated): each point differentiated on its own, by forward mode (p tangent
    solves) or reverse mode (one backward pass), as `config.gradients` says."""

    def point(th, v):
        e, separated = _simulate(th, family, contact, v[None], config.options)
        return e[0], (e[0], separated[0])

    grad = jax.jacfwd if config.gradients == "forward" else jax.jacrev
    jacobian, (e, separated) = jax.vmap(grad(point, has_aux=True), in_axes=(None, 0))(theta, v0)
    return e, jacobian, separated


def _model_restitution(family, contact, config):
    """θ ↦ (restitution, separated) at the data's velocities, with a custom JVP that supplies the
    per-point Jacobian. Linearised (by optimistix) or transposed (by `jax.grad` inside an optax line
    search), it becomes a plain matrix product."""

    @jax.custom_jvp
    def restitution(theta, v0):
        e, separated = _simulate(theta, family, contact, v0, config.options)
        return e, separated.astype(theta.dtype)

    @restitution.defjvp
    def _(primals, tangents):
        theta, v0 = primals
        e, jacobian, separated = _simulate_with_jacobian(theta, family, contact, v0, config)
        return (e, separated.astype(theta.dtype)), (jacobian @ tangents[0], jnp.zeros_like(e))

    return restitution


def _residual_fn(family, contact, data, config):
    """θ ↦ (r, (e_model, separated)), r_i = w_i·v0_i·(e_i - e_model,i)."""
    restitution = _model_restitution(family, contact, config)

    def fn(theta, args=None):
        e, separated = restitution(theta, data.v0)
        return data.residuals(e), (e, separated)

    return fn


def _report(config, k, loss):
    if config.progress is not None:
        jax.debug.callback(config.progress, k, loss)


def _statistics(r, jacobian, data, config):
    """(Gauss-Newton step, covariance, identifiable) at a point with residuals r and Jacobian J."""
    p = jacobian.shape[1]
    hessian = jacobian.T @ jacobian
    eigenvalues = jnp.linalg.eigvalsh(hessian)
    identifiable = eigenvalues[0] > 1e3 * jnp.finfo(r.dtype).eps * eigenvalues[-1]
    inverse = jnp.linalg.inv(jnp.where(identifiable, hessian, jnp.eye(p, dtype=r.dtype)))
    dof = jnp.sum(data.mask) - p
    loss = jnp.sum(r**2)
    variance = 1.0 if config.weighted else jnp.where(dof > 0, loss / jnp.maximum(dof, 1), jnp.inf)
    covariance = jnp.where(identifiable, variance * inverse, jnp.inf)
    # The least-norm solution of J·δ = r (the Gauss-Newton step, negated); defined for singular J.
    step = jnp.linalg.lstsq(jacobian, r)[0]
    return step, covariance, identifiable


def _converged(r, jacobian, theta, data, config):
    """Whether the fit has converged at θ: the Gauss-Newton step there is below tol·(1 + max|θ|),
    or below 1e-3 of each parameter's standard error (a step the data cannot tell from zero).

    The Jacobian is exact to the solve's tolerance (forward sensitivities of a solve with smooth
    ends), so the computed step falls to the solve's own error at the optimum: about 1e-8 relative
    at the defaults, far below either test.
    """
    step, covariance, identifiable = _statistics(r, jacobian, data, config)
    tolerance = config.tol * (1.0 + jnp.max(jnp.abs(theta)))
    errors = jnp.sqrt(jnp.diagonal(covariance))
    # (Infinite errors, as with no degrees of freedom left, make no step negligible.)
    known = identifiable & jnp.all(jnp.isfinite(errors))
    negligible = known & jnp.all(jnp.abs(step) <= 1e-3 * errors)
    return (jnp.max(jnp.abs(step)) <= tolerance) | negligible


def _fit_optax(theta0, family, contact, data, config):
    # Each iteration evaluates the residuals and their Jacobian once, at the current θ: the
    # optimiser gets the loss and its gradient 2·Jᵀr, and the loop stops when the Gauss-Newton step
    # there is below tolerance, so that the returned θ comes with its own residuals and Jacobian.
    # A line search the optimiser runs calls `objective` (and may differentiate it) on its own.
    residuals = _residual_fn(family, contact, data, config)
    objective = lambda theta: jnp.sum(residuals(theta)[0] ** 2)  # noqa: E731
    optimizer = config.optimizer

    def cond(carry):
        return ~carry[3]

    def body(carry):
        theta, state, k, _, converged, history, _ = carry
        e, jacobian, separated = _simulate_with_jacobian(theta, family, contact, data.v0, config)
        r, jacobian = data.residuals(e), data.residual_jacobian(jacobian)
        value = jnp.sum(r**2)
        grad = 2.0 * jacobian.T @ r
        converged = _converged(r, jacobian, theta, data, config)
        bad = ~jnp.isfinite(value) | ~jnp.all(jnp.isfinite(grad))
        history = history.at[k].set(value)
        _report(config, k, value)
        stop = converged | bad | (k + 1 >= config.steps)
        updates, state = optimizer.update(grad, state, theta, value=value, grad=grad, value_fn=objective)
        new = jnp.where(stop, theta, optax.apply_updates(theta, updates))
        return new, state, k + 1, stop, converged & ~bad, history, (r, jacobian, e, separated)

    history = jnp.full((config.buffer,), jnp.nan, theta0.dtype)
    n, p = data.v0.shape[0], theta0.shape[0]
    zeros = jnp.zeros((n,), theta0.dtype)
    last = (zeros, jnp.zeros((n, p), theta0.dtype), zeros, jnp.zeros((n,), bool))
    carry = (theta0, optimizer.init(theta0), jnp.array(0), jnp.array(False), jnp.array(False), history, last)
    theta, _, k, _, converged, history, (r, jacobian, e, separated) = jax.lax.while_loop(cond, body, carry)
    return theta, k, converged, history, r, jacobian, e, separated


def _fit_lm(theta0, family, contact, data, config):
    fn = eqx.filter_closure_convert(_residual_fn(family, contact, data, config), theta0, None)
    solver = optx.LevenbergMarquardt(rtol=config.tol, atol=config.tol)
    options, tags = {}, frozenset()
    f_struct, aux_struct = fn.out_struct
    state0 = solver.init(fn, theta0, None, options, f_struct, aux_struct, tags)
    dynamic0, static = eqx.partition(state0, eqx.is_array)

    def cond(carry):
        return ~carry[3]

    def body(carry):
        theta, dynamic, k, _, history, _, _ = carry
        state = eqx.combine(static, dynamic)
        theta, state, _ = solver.step(fn, theta, None, options, state, tags)
        _, result = solver.terminate(fn, theta, None, options, state, tags)
        # The state holds the residuals and Jacobian at the last accepted point, `theta`. Stop on
        # the Gauss-Newton step there (as the optax path does), not on optimistix's Cauchy test,
        # which also fires when a heavily damped step is merely short.
        r, jacobian = state.f_info.residual, state.f_info.jac.as_matrix()
        loss = jnp.sum(r**2)
        converged = _converged(r, jacobian, theta, data, config)
        history = history.at[k].set(loss)
        _report(config, k, loss)
        failed = (result != optx.RESULTS.successful) | ~jnp.all(jnp.isfinite(theta))
        stop = converged | failed | (k + 1 >= config.steps)
        dynamic = eqx.filter(state, eqx.is_array)
        return theta, dynamic, k + 1, stop, history, converged & ~failed, (r, jacobian)

    history = jnp.full((config.buffer,), jnp.nan, theta0.dtype)
    n, p = data.v0.shape[0], theta0.shape[0]
    last = (jnp.zeros((n,), theta0.dtype), jnp.zeros((n, p), theta0.dtype))
    carry = (theta0, dynamic0, jnp.array(0), jnp.array(False), history, jnp.array(False), last)
    theta, dynamic, k, _, history, converged, (r, jacobian) = jax.lax.while_loop(cond, body, carry)
    # The solver's state also holds the model's output at the accepted `theta`.
    e, separated = eqx.combine(static, dynamic).aux
    return theta, k, converged, history, r, jacobian, e, separated > 0.5


def _fit_one(theta0, family, contact, data, config):
    fit = _fit_lm if config.method == "lm" else _fit_optax
    # The loops stop on `_converged` evaluated at the θ they return, with that θ's own r and J.
    theta, k, converged, history, r, J, fitted, separated = fit(theta0, family, contact, data, config)
    diverged = ~jnp.all(jnp.isfinite(theta))
    # Outside the model's domain (reachable by a long trial step) no model can be returned.
    invalid = ~diverged & ~family.valid(theta)
    theta = jnp.where(diverged | invalid, theta0, theta)
    loss = jnp.sum(r**2)
    _, covariance, identifiable = _statistics(r, J, data, config)
    finite = jnp.isfinite(loss) & ~diverged
    separated = jnp.all(separated | ~data.mask)
    status = jnp.select([~finite, invalid, ~converged, ~separated], [2, 4, 1, 3], 0)
    return dict(
        theta=theta,
        covariance=covariance,
        loss=loss,
        residuals=r,
        fitted=fitted,
        status=status,
        num_steps=k,
        history=history,
        identifiable=identifiable,
    )


@eqx.filter_jit
def _fit_batch(theta0, family, contact, data, config, mesh=None):
    """One fit per dataset (the leading axis), vmapped. With `mesh`, the datasets are padded to a
    multiple of its device count (with copies of the last one) and GSPMD splits them over it."""
    inputs = (theta0, family, contact, data)
    if mesh is None:
        return jax.vmap(_fit_one, in_axes=(0, 0, 0, 0, None))(*inputs, config)
    count = theta0.shape[0]
    extra = (-count) % mesh.size
    inputs = jtu.tree_map(lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], extra, axis=0)]), inputs)
    sharding = NamedSharding(mesh, PartitionSpec(mesh.axis_names[0]))
    inputs = jax.lax.with_sharding_constraint(inputs, sharding)
    out = jax.vmap(_fit_one, in_axes=(0, 0, 0, 0, None))(*inputs, config)
    out = jax.lax.with_sharding_constraint(out, sharding)
    return jtu.tree_map(lambda x: x[:count], out)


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
            return _STATUS[int(status)]
        return [_STATUS[int(s)] for s in status.reshape(-1)]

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


_DEFAULT_OPTIMIZER = None


def _default_optimizer():
    # L-BFGS with optax's zoom (strong Wolfe) line search: no learning rate to tune, superlinear
    # convergence on these smooth few-parameter problems, and the curvature condition keeps the
    # quasi-Newton pairs positive where the loss is not convex (an Armijo backtracking search
    # stalled there). One instance, so that repeated calls reuse the compilation: optax
    # transformations are closures, compared by identity.
    global _DEFAULT_OPTIMIZER
    if _DEFAULT_OPTIMIZER is None:
        _DEFAULT_OPTIMIZER = optax.lbfgs()
    return _DEFAULT_OPTIMIZER


def _check_dataset(i, v0, restitution, sigma):
    where = "" if i is None else f" (dataset {i})"
    arrays = {}
    for name, x in (("v0", v0), ("restitution", restitution), ("sigma", sigma)):
        if x is None:
            continue
        a = np.asarray(x, dtype=float)
        if a.ndim != 1 or a.size == 0:
            raise ValueError(f"`{name}`{where} must be a non-empty 1-D array, got shape {a.shape}")
        arrays[name] = a
    if arrays["restitution"].shape != arrays["v0"].shape or (
        "sigma" in arrays and arrays["sigma"].shape != arrays["v0"].shape
    ):
        shapes = ", ".join(f"{k} {a.shape}" for k, a in arrays.items())
        raise ValueError(f"the data{where} must have matching shapes, got {shapes}")
    checks = (
        ("v0", lambda a: np.isfinite(a) & (a > 0), "finite and > 0"),
        ("restitution", lambda a: np.isfinite(a) & (a >= 0) & (a <= 1), "in [0, 1]"),
        ("sigma", lambda a: np.isfinite(a) & (a > 0), "finite and > 0"),
    )
    for name, ok, what in checks:
        if name in arrays and not np.all(ok(arrays[name])):
            j = int(np.argmin(ok(arrays[name])))
            raise ValueError(f"`{name}`{where} must be {what}; element {j} is {float(arrays[name][j])!r}")
    return arrays["v0"], arrays["restitution"], arrays.get("sigma")


def calibrate_batch(
    models: AbstractForceModel | Sequence[AbstractForceModel],
    contacts: Contact | Sequence[Contact],
    v0: Sequence[ArrayLike],
    restitution: Sequence[ArrayLike],
    *,
    sigma: Sequence[ArrayLike] | None = None,
    method: str = "optax",
    optimizer: optax.GradientTransformation | None = None,
    steps: int | None = None,
    tol: float = 1e-8,
    gradients: str = "forward",
    progress: Callable | None = None,
    dtype=None,
    mesh: Mesh | None = None,
    **solver_options,
) -> Calibration:
    """Calibrate many datasets in one vmapped, jit-compiled call: one fit per dataset, each with
    its own starting model and contact. Datasets of different lengths are padded and masked.

    **Arguments:**

    - `models`: one starting model for every dataset, or a sequence of them, all of one class.
    - `contacts`: one [`Contact`][] for every dataset, or a sequence (m* in kg, R* in m, E* in Pa).
    - `v0`, `restitution`, `sigma`: sequences with one 1-D array per dataset: impact velocities
        in m/s, measured restitution, and (optionally) its standard errors, dimensionless.
    - `mesh`: a one-axis `jax.sharding.Mesh` (e.g. [`batch_mesh`][]`()`) to split the datasets
        over its devices; their number is padded to a multiple of the device count inside.
    - the other arguments: as for [`calibrate`][].

    **Returns:**

    A [`Calibration`][] whose fields carry a leading axis of the number of datasets.
    """
    if method not in ("optax", "lm"):
        raise ValueError(f"`method` must be 'optax' or 'lm', got {method!r}")
    _check_batching(None, mesh)
    if "adjoint" in solver_options:
        raise ValueError(
            "`adjoint` does not apply: derivatives are exact sensitivities (`gradients` picks the mode)"
        )
    if optimizer is not None and method != "optax":
        raise ValueError("`optimizer` applies to method='optax' only")
    if isinstance(v0, (np.ndarray, jax.Array)) or isinstance(restitution, (np.ndarray, jax.Array)):
        if np.ndim(v0) != 2 or np.ndim(restitution) != 2:
            raise ValueError("`v0` and `restitution` must be sequences of 1-D arrays, one per dataset")
    v0, restitution = list(v0), list(restitution)
    count = len(v0)
    if count == 0 or len(restitution) != count or (sigma is not None and len(sigma) != count):
        raise ValueError("`v0`, `restitution` (and `sigma`) must hold one array per dataset, equally many")
    models = [models] * count if isinstance(models, AbstractForceModel) else list(models)
    contacts = [contacts] * count if isinstance(contacts, Contact) else list(contacts)
    if len(models) != count or len(contacts) != count:
        raise ValueError(f"got {len(models)} models and {len(contacts)} contacts for {count} datasets")
    for m in models:
        if not isinstance(m, AbstractForceModel):
            raise TypeError(f"each model must be a jaxcontact force model, got {type(m).__name__}")
        if type(m) is not type(models[0]):
            raise ValueError("all models of a batch must be of one class")
    for c in contacts:
        if not isinstance(c, Contact):
            raise TypeError(f"each contact must be a jaxcontact.Contact, got {type(c).__name__}")
    names = _names(models[0])
    if gradients not in ("forward", "reverse"):
        raise ValueError(f"`gradients` must be 'forward' or 'reverse', got {gradients!r}")
    if steps is None:
        steps = 200 if method == "optax" else 100
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"`steps` must be a positive integer, got {steps!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"`tol` must be finite and > 0, got {tol!r}")
    checked = [
        _check_dataset(None if count == 1 else i, v, e, None if sigma is None else sigma[i])
        for i, (v, e) in enumerate(zip(v0, restitution, strict=True))
    ]
    dtype = jnp.result_type(float) if dtype is None else dtype
    length = max(v.size for v, _, _ in checked)
    pad = lambda a, fill: np.concatenate([a, np.full(length - a.size, fill)])  # noqa: E731
    data, padded_sigma = [], []
    for v, e, s in checked:
        padded_sigma.append(pad(np.full(v.size, np.nan) if s is None else s, np.nan))
        weight = np.ones_like(v) if s is None else 1.0 / (v * s)
        data.append(
            _Data(
                v0=jnp.asarray(pad(v, v[0]), dtype),
                restitution=jnp.asarray(pad(e, e[0]), dtype),
                weight=jnp.asarray(pad(weight, 0.0), dtype),
                mask=jnp.asarray(pad(np.ones(v.size, bool), False)),
            )
        )
    contacts = [_cast(c, dtype) for c in contacts]
    encoded = [_encode(m, c, dtype) for m, c in zip(models, contacts, strict=True)]
    stack = lambda *xs: jnp.stack(xs)  # noqa: E731
    theta0 = jnp.stack([t for t, _ in encoded])
    family = jtu.tree_map(stack, *[f for _, f in encoded])
    contact = jtu.tree_map(stack, *contacts)
    batch = jtu.tree_map(stack, *data)
    if method == "optax" and optimizer is None:
        optimizer = _default_optimizer()
    solver_options.setdefault("max_steps", 256)
    config = _Config(
        method=method,
        gradients=gradients,
        optimizer=optimizer,
        buffer=max(steps, 256),
        weighted=sigma is not None,
        progress=progress,
        options=SolverOptions(**solver_options).traced(dtype),
        steps=jnp.asarray(steps),
        tol=jnp.asarray(tol, dtype),
    )
    out = _fit_batch(theta0, family, contact, batch, config, mesh)
    theta = out["theta"]
    fitted_model = jtu.tree_map(stack, *[_decode(m, t) for m, t in zip(models, theta, strict=True)])
    return Calibration(
        model=fitted_model,
        contact=contact,
        names=names,
        method=method,
        params=theta,
        covariance=out["covariance"],
        loss=out["loss"],
        residuals=out["residuals"],
        v0=batch.v0,
        restitution=batch.restitution,
        sigma=jnp.asarray(np.stack(padded_sigma), dtype),
        mask=batch.mask,
        fitted_restitution=out["fitted"],
        status=out["status"],
        identifiable=out["identifiable"],
        num_steps=out["num_steps"],
        loss_history=out["history"][:, :steps],
    )


def calibrate(
    model: AbstractForceModel,
    contact: Contact,
    v0: ArrayLike,
    restitution: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    method: str = "optax",
    optimizer: optax.GradientTransformation | None = None,
    steps: int | None = None,
    tol: float = 1e-8,
    gradients: str = "forward",
    progress: Callable | None = None,
    **solver_options,
) -> Calibration:
    """Fit `model`'s damping parameters to measured restitution, differentiating the paper's
    terminal-velocity misfit through the solve (and through the event that ends it).

    **Arguments:**

    - `model`: the starting point, whose class says what is fitted: log μ and n for
        [`NonNewtonianDashpot`][]; log C for [`KuwabaraKono`][], [`Tsuji`][], [`LeeHerrmann`][],
        and for [`LinearSpringDashpot`][] at its fixed stiffness; log C and γ for [`PowerLaw`][].
    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `v0`: impact velocities, in m/s, 1-D.
    - `restitution`: the measured restitution at each, in [0, 1].
    - `sigma`: its standard errors (dimensionless), or `None`. Given, residuals are weighted by
        1/σ and the covariance is absolute; otherwise it is scaled by the residual variance.
    - `method`: `"optax"` (default): an optax optimiser on the loss Σr². `"lm"`: optimistix's
        Levenberg-Marquardt on the residuals r.
    - `optimizer`: an optax `GradientTransformation` for `method="optax"`; default `optax.lbfgs()`
        (with its zoom line search: no learning rate to tune, and superlinear convergence on these
        smooth, few-parameter problems). Pass the same instance again to reuse the compilation.
    - `steps`: the iteration budget (default 200 for optax, 100 for lm).
    - `tol`: the tolerance on the parameters (log μ, n, ...): the fit stops, converged, when the
        Gauss-Newton step at the current point is below `tol·(1 + max|θ|)`, or below 1e-3 of each
        parameter's standard error.
    - `gradients`: how each point's restitution is differentiated through the solve and its event
        times: `"forward"` (default; `jax.jacfwd`, one tangent per free parameter) or `"reverse"`
        (`jax.jacrev`). Both give the same exact sensitivities.
    - `progress`: a function `(iteration, loss)` called from inside the compiled loop at every
        iteration (through `jax.debug.callback`), or `None`.
    - `**solver_options`: fields of [`SolverOptions`][] except `adjoint` (which `gradients` picks);
        `max_steps` defaults to 256 per phase here.

    **Returns:**

    A [`Calibration`][]: the fitted model, parameters, covariance and standard errors, residuals,
    loss history, and `converged` (never True for a fit that failed; `reason` says why).
    """
    return calibrate_batch(
        model,
        contact,
        [v0],
        [restitution],
        sigma=None if sigma is None else [sigma],
        method=method,
        optimizer=optimizer,
        steps=steps,
        tol=tol,
        gradients=gradients,
        progress=progress,
        **solver_options,
    )[0]


_STARTABLE = {
    NonNewtonianDashpot: (1.0, None),
    KuwabaraKono: (0.5, 1.0),
    Tsuji: (0.25, 1.0),
    LeeHerrmann: (0.0, 1.0),
}


def starting_model(
    model_class: type, contact: Contact, v0: ArrayLike, restitution: ArrayLike, n: float = 1.0
):
    """A data-driven starting point for [`calibrate`][]: the model whose dimensionless damping
    group Λ (EQUATIONS.md, "Scaling") equals that of the Tsuji model with the data's median
    restitution, at the median velocity. Exact for Tsuji; within a factor of a few for the others.

    **Arguments:**

    - `model_class`: `NonNewtonianDashpot`, `KuwabaraKono`, `Tsuji` or `LeeHerrmann`.
    - `contact`: the [`Contact`][] (SI units).
    - `v0`, `restitution`: the data (m/s, dimensionless).
    - `n`: the power-law index to start a `NonNewtonianDashpot` from.

    **Returns:**

    An instance of `model_class` (SI units).
    """
    if model_class not in _STARTABLE:
        names = ", ".join(c.__name__ for c in _STARTABLE)
        raise ValueError(
            f"no starting rule for {getattr(model_class, '__name__', model_class)}; use one of {names}"
        )
    beta, gamma = _STARTABLE[model_class]
    gamma = n if gamma is None else gamma
    v = float(np.median(np.asarray(v0, float)))
    e = float(np.clip(np.median(np.asarray(restitution, float)), 0.05, 0.995))
    lam = math.sqrt(5.0) * -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    mass, stiffness = float(contact.mass), float(contact.hertz_stiffness)
    length = (mass * v**2 / stiffness) ** 0.4
    damping = lam * mass * v ** (2.0 - gamma) / length ** (1.0 + beta)
    if model_class is NonNewtonianDashpot:
        return NonNewtonianDashpot(damping / (4.0 * math.pi), n)
    return model_class(damping)


class ModelComparison(eqx.Module):
    """The result of [`compare_models`][]: one [`Calibration`][] per model, and their misfits.

    **Fields:**

    - `fits`: `{model name: Calibration}`.
    - `aic`: `{model name: AIC}`, Akaike's information criterion, lower is better: χ² + 2k when
        σ was given, N·ln(loss/N) + 2k otherwise (k free parameters, N points).
    """

    fits: dict[str, Calibration]
    aic: dict[str, float] = eqx.field(static=True)

    def best(self) -> str:
        """The name of the model with the lowest AIC."""
        return min(self.aic, key=self.aic.get)

    def table(self) -> str:
        """A plain-text table: model, free parameters, RMS misfit in restitution, AIC, ΔAIC."""
        best = self.aic[self.best()]
        lines = [f"{'model':22s} {'k':>2s} {'RMS(e)':>10s} {'AIC':>10s} {'ΔAIC':>8s}  converged"]
        for name, cal in self.fits.items():
            lines.append(
                f"{name:22s} {len(cal.names):2d} {float(cal.rms):10.3g} {self.aic[name]:10.2f} "
                f"{self.aic[name] - best:8.2f}  {'yes' if bool(cal.converged) else 'NO: ' + cal.reason}"
            )
        return "\n".join(lines)


def compare_models(
    contact: Contact,
    v0: ArrayLike,
    restitution: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    method: str = "lm",
    models: dict[str, AbstractForceModel] | None = None,
    **calibrate_options,
) -> ModelComparison:
    """Fit the non-Newtonian dashpot, Kuwabara-Kono, Tsuji and Lee-Herrmann models to the same data
    and compare their misfits (the paper's Section 5: Tsuji's restitution cannot depend on v0).

    **Arguments:**

    - `contact`: the [`Contact`][] (m* in kg, R* in m, E* in Pa).
    - `v0`, `restitution`, `sigma`: the data, as for [`calibrate`][] (m/s, dimensionless).
    - `method`: as for [`calibrate`][]; default `"lm"`.
    - `models`: `{name: starting model}` to fit instead of the default four, which start from
        [`starting_model`][].
    - `**calibrate_options`: passed to [`calibrate`][].

    **Returns:**

    A [`ModelComparison`][]; `print(comparison.table())` shows it.
    """
    if models is None:
        models = {
            "NonNewtonianDashpot": starting_model(NonNewtonianDashpot, contact, v0, restitution),
            "KuwabaraKono": starting_model(KuwabaraKono, contact, v0, restitution),
            "Tsuji": starting_model(Tsuji, contact, v0, restitution),
            "LeeHerrmann": starting_model(LeeHerrmann, contact, v0, restitution),
        }
    fits, aic = {}, {}
    for name, model in models.items():
        cal = calibrate(model, contact, v0, restitution, sigma=sigma, method=method, **calibrate_options)
        count, k, loss = int(np.sum(cal.mask)), len(cal.names), float(cal.loss)
        if sigma is not None:
            aic[name] = loss + 2 * k
        else:
            aic[name] = count * math.log(max(loss, np.finfo(float).tiny) / count) + 2 * k
        fits[name] = cal
    return ModelComparison(fits, aic)
