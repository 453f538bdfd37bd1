"""The fitting loops behind `calibrate`: the model as a PowerLaw family (the exponents its class
fixes kept as constants), the padded data, the per-point Jacobian through the solve, the loops of
the optimisers (`optimizers.py`, one model evaluation per iteration; a user's optax optimiser) that
stop on the Gauss-Newton step, and the batch over datasets."""

from collections.abc import Callable
import math
from typing import Any

import equinox as eqx
import jax
import jax.numpy as jnp
from jax.sharding import NamedSharding, PartitionSpec
import jax.tree_util as jtu
from jaxtyping import Array

from .._master.evaluate import restitution_on_table
from .._master.tables import MasterTable
from .._physics.contact import Contact
from .._physics.models import AbstractForceModel, PowerLaw
from .._solve.options import SolverOptions
from .._solve.single import collide_one
from .._util.arrays import pad
from .optimizers import LBFGS, LevenbergMarquardt, OptaxSteps, Point

# What `status` means, by code; `Calibration.reason` says it.
STATUS = (
    "converged",
    "the step budget ran out before the tolerance was met",
    "the loss or the parameters became non-finite",
    "a simulated collision did not separate at the fitted parameters",
    "the power-law index left its valid range (0 < n ≤ 5 for NonNewtonianDashpot, γ > 0 for PowerLaw); "
    "the starting model is returned",
    "a fitted collision lies outside the master table's range (fit with method='lm' or 'optax')",
    "a simulated collision ran out of its step budget, so its restitution is unknown (NaN); raise "
    "`max_steps`",
)


# The least γ a fit tries: the rate variable's power p (`rate_power`) covers γ ≥ 0.016.
GAMMA_MIN = 0.016


class Family(eqx.Module):
    """A model as the PowerLaw family: F = -K δ^α - exp(θ₀ + offset)·δ^β·sign(v)|v|^γ, with γ = θ₁
    when the model has two free parameters.

    The exponents that the model's class fixes (`fixed`: Python floats, as every named model's α
    and β, and γ where it is not fitted; None for a `PowerLaw`'s, which are fields of the model)
    are constants of the trace, so that the solve takes their fast paths (integer powers of its
    smooth-ends variable) and its graph is the one `collide` compiles for that class. So one
    compilation serves every model of one class; `exponents` holds all three as arrays."""

    fixed: tuple = eqx.field(static=True)
    exponents: Array
    stiffness: Array
    offset: Array
    gamma_max: Array  # the largest valid γ = θ₁ (5 for the non-Newtonian dashpot's n)

    @staticmethod
    def encode(model: AbstractForceModel, contact: Contact, dtype) -> tuple[Array, "Family"]:
        """(θ, family) for one model and contact: θ = (log μ, n), (log C, γ) or (log C,), as the
        model's class says (`free_parameters`)."""
        names = free_parameters(model)
        exponents = model.exponents()
        offset = math.log(type(model).damping_unit)
        log_damping = jnp.log(model.damping_coefficient(contact)) - offset
        gamma = exponents[2]
        theta = jnp.stack([log_damping, jnp.asarray(gamma, dtype)]) if len(names) == 2 else log_damping[None]
        fixed = tuple(float(x) if isinstance(x, (int, float)) else None for x in exponents)
        as_array = lambda x: jnp.asarray(x, dtype)  # noqa: E731
        values = (model.stiffness(contact), offset, type(model).gamma_max)
        stacked = jnp.stack([as_array(x) for x in exponents])
        return theta.astype(dtype), Family(fixed, stacked, *map(as_array, values))

    def valid(self, theta):
        """Whether θ is inside the model's domain (γ in (0, gamma_max] when γ is free)."""
        return (theta[1] > 0) & (theta[1] <= self.gamma_max) if theta.shape[0] == 2 else jnp.array(True)

    def project(self, theta):
        """θ with γ = θ₁ (when free) clipped into [`GAMMA_MIN`, gamma_max]: the fits' trial
        points stay in the model's domain."""
        if theta.shape[0] == 1:
            return theta
        return theta.at[1].set(jnp.clip(theta[1], GAMMA_MIN, self.gamma_max))

    def model(self, theta):
        alpha, beta, gamma = (x if x is not None else self.exponents[i] for i, x in enumerate(self.fixed))
        gamma = theta[1] if theta.shape[0] == 2 else gamma
        return PowerLaw(alpha, beta, gamma, jnp.exp(theta[0] + self.offset), self.stiffness)


def free_parameters(model: AbstractForceModel) -> tuple[str, ...]:
    """The free parameters of `model`'s class, in the order of `Calibration.params`."""
    names = type(model).free_parameters
    if not names:
        raise ValueError(
            f"{type(model).__name__} has no damping parameters to calibrate; pass a NonNewtonianDashpot, "
            "KuwabaraKono, Tsuji, LeeHerrmann, LinearSpringDashpot or PowerLaw as the starting model"
        )
    return names


def decode(start: AbstractForceModel, theta: Array) -> AbstractForceModel:
    """The model of `start`'s class at parameters θ."""
    damping = jnp.exp(theta[0] + math.log(type(start).damping_unit))
    return start.with_damping(damping, theta[1] if theta.shape[0] == 2 else None)


class Fit(eqx.Module):
    """One fit's raw outcome (θ, covariance, loss, residuals, fitted restitution, status code,
    iterations, loss history, identifiability), which `calibrate` turns into a `Calibration`."""

    theta: Array
    covariance: Array
    loss: Array
    residuals: Array
    fitted: Array
    status: Array
    num_steps: Array
    history: Array
    identifiable: Array


class Data(eqx.Module):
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


class Config(eqx.Module):
    """How to fit: the optimiser (`method`, `optimizer`, `steps`, `tol`), how to differentiate
    (`gradients`), the solver options, the progress callback, and, for `method="master"`, the
    master table the restitution is read from (`table`, its arrays traced, not compiled in).
    `optimizer` is an optax `GradientTransformation`, or `"lbfgs"` for [`LBFGS`][] (optax's L-BFGS
    direction with a line search that takes one model evaluation per iteration; a name, so that
    the compiled fit is the same in every process)."""

    method: str = eqx.field(static=True)
    gradients: str = eqx.field(static=True)
    optimizer: Any = eqx.field(static=True)
    buffer: int = eqx.field(static=True)  # the length of the loss history, ≥ steps
    weighted: Array  # σ given: the loss is a χ² (traced, so that one compilation serves both)
    progress: Callable | None = eqx.field(static=True)
    options: SolverOptions
    steps: Array
    tol: Array
    table: MasterTable | None = None


def _simulate(theta, family, contact, v0, config):
    """The model's restitution and separation flags (inside the table, for the master path) at the
    velocities `v0`, at parameters θ: by the ODE solve, or on the master table `config.table`."""
    model = family.model(theta)
    if config.table is not None:
        return restitution_on_table(config.table, model, contact, v0)
    out = jax.vmap(collide_one, in_axes=(None, None, 0, None))(model, contact, v0, config.options)
    # (An exhausted solve gives NaN, which makes the loss non-finite; `fit_one` says why.)
    return out.restitution, out.separated


def _simulate_with_jacobian(theta, family, contact, v0, config):
    """(e, ∂e/∂θ, separated): each point differentiated on its own, by forward mode (p tangent
    solves) or reverse mode (one backward pass), as `config.gradients` says."""

    def point(th, v):
        e, separated = _simulate(th, family, contact, v[None], config)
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
        e, separated = _simulate(theta, family, contact, v0, config)
        return e, separated.astype(theta.dtype)

    @restitution.defjvp
    def _(primals, tangents):
        theta, v0 = primals
        e, jacobian, separated = _simulate_with_jacobian(theta, family, contact, v0, config)
        return (e, separated.astype(theta.dtype)), (jacobian @ tangents[0], jnp.zeros_like(e))

    return restitution


def model_restitution(family: Family, contact: Contact, options: SolverOptions, table=None):
    """θ ↦ (restitution, separated) of `family`'s model at the velocities `v0` (m/s), by the ODE
    solve at `options` or read from the master `table`, with the exact per-point Jacobian as its
    derivative (forward mode), for callers other than the fits (the posterior's log-density)."""
    config = Config(
        method="lm",
        gradients="forward",
        optimizer=None,
        buffer=1,
        weighted=jnp.array(True),
        progress=None,
        options=options,
        steps=jnp.array(1),
        tol=jnp.array(1.0),
        table=table,
    )
    return _model_restitution(family, contact, config)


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


def statistics(r, jacobian, data, config):
    """(Gauss-Newton step, covariance, identifiable) at a point with residuals r and Jacobian J."""
    p = jacobian.shape[1]
    hessian = jacobian.T @ jacobian
    eigenvalues = jnp.linalg.eigvalsh(hessian)
    identifiable = eigenvalues[0] > 1e3 * jnp.finfo(r.dtype).eps * eigenvalues[-1]
    inverse = jnp.linalg.inv(jnp.where(identifiable, hessian, jnp.eye(p, dtype=r.dtype)))
    dof = jnp.sum(data.mask) - p
    loss = jnp.sum(r**2)
    variance = jnp.where(config.weighted, 1.0, jnp.where(dof > 0, loss / jnp.maximum(dof, 1), jnp.inf))
    covariance = jnp.where(identifiable, variance * inverse, jnp.inf)
    # The least-norm solution of J·δ = r (the Gauss-Newton step, negated); defined for singular J.
    step = jnp.linalg.lstsq(jacobian, r)[0]
    return step, covariance, identifiable


def has_converged(r, jacobian, theta, data, config):
    """Whether the fit has converged at θ: the Gauss-Newton step there is below tol·(1 + max|θ|),
    or below 1e-3 of each parameter's standard error (a step the data cannot tell from zero).

    The Jacobian is exact to the solve's tolerance (forward sensitivities of a solve with smooth
    ends), so the computed step falls to the solve's own error at the optimum: about 1e-8 relative
    at the defaults, far below either test.
    """
    step, covariance, identifiable = statistics(r, jacobian, data, config)
    tolerance = config.tol * (1.0 + jnp.max(jnp.abs(theta)))
    errors = jnp.sqrt(jnp.diagonal(covariance))
    # (Infinite errors, as with no degrees of freedom left, make no step negligible.)
    known = identifiable & jnp.all(jnp.isfinite(errors))
    negligible = known & jnp.all(jnp.abs(step) <= 1e-3 * errors)
    return (jnp.max(jnp.abs(step)) <= tolerance) | negligible


def _evaluate(theta, family, contact, data, config) -> Point:
    """The model at θ: the residuals and their Jacobian (one solve with forward sensitivities per
    velocity), the fitted restitution and separation flags."""
    e, jacobian, separated = _simulate_with_jacobian(theta, family, contact, data.v0, config)
    return Point(theta, data.residuals(e), data.residual_jacobian(jacobian), e, separated)


def _fit_stepwise(rule, theta0, family, contact, data, config):
    """The fit with an optimiser of `optimizers.py` (`rule`): each iteration evaluates the model
    once, at the trial point the optimiser chose, and stops when the Gauss-Newton step at the accepted
    point is below tolerance (`has_converged`), so that the returned θ comes with its own
    residuals and Jacobian."""

    def cond(carry):
        return ~carry[4]

    def body(carry):
        trial, best, state, k, _, _, history = carry
        point = _evaluate(trial, family, contact, data, config)
        state, best, trial = rule.step(state, best, point, family.project)
        converged = has_converged(best.residuals, best.jacobian, best.theta, data, config)
        # Nothing accepted yet (the starting point not usable), or a user's optimiser at a point
        # whose loss or gradient is not finite: there is nothing to go on from.
        bad = ~jnp.isfinite(best.loss) | ~jnp.all(jnp.isfinite(best.gradient))
        history = history.at[k].set(best.loss)
        _report(config, k, best.loss)
        stop = converged | bad | (k + 1 >= config.steps)
        return trial, best, state, k + 1, stop, converged & ~bad, history

    n, p = data.v0.shape[0], theta0.shape[0]
    dtype = theta0.dtype
    nowhere = Point(
        theta0,
        jnp.full((n,), jnp.inf, dtype),
        jnp.zeros((n, p), dtype),
        jnp.full((n,), jnp.nan, dtype),
        jnp.zeros((n,), bool),
    )
    history = jnp.full((config.buffer,), jnp.nan, dtype)
    carry = (theta0, nowhere, rule.init(theta0), jnp.array(0), jnp.array(False), jnp.array(False), history)
    _, best, _, k, _, converged, history = jax.lax.while_loop(cond, body, carry)
    return best.theta, k, converged, history, best.residuals, best.jacobian, best.fitted, best.separated


def fit_one(theta0, family, contact, data, config):
    # The loops stop on `has_converged` evaluated at the θ they return, with that θ's own r and J.
    if config.method != "optax":
        rule = LevenbergMarquardt()
    elif config.optimizer == "lbfgs":
        rule = LBFGS()
    else:
        residuals = _residual_fn(family, contact, data, config)
        rule = OptaxSteps(config.optimizer, lambda theta: jnp.sum(residuals(theta)[0] ** 2))
    out = _fit_stepwise(rule, theta0, family, contact, data, config)
    theta, k, converged, history, r, J, fitted, separated = out
    diverged = ~jnp.all(jnp.isfinite(theta))
    # Outside the model's domain (reachable by a long trial step) no model can be returned.
    invalid = ~diverged & ~family.valid(theta)
    theta = jnp.where(diverged | invalid, theta0, theta)
    loss = jnp.sum(r**2)
    _, covariance, identifiable = statistics(r, J, data, config)
    finite = jnp.isfinite(loss) & ~diverged
    separated = jnp.all(separated | ~data.mask)
    outside = 3 if config.table is None else 5
    exhausted = ~jnp.all(jnp.isfinite(fitted) | ~data.mask)
    status = jnp.select([exhausted, ~finite, invalid, ~converged, ~separated], [6, 2, 4, 1, outside], 0)
    return Fit(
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


def fit_all(theta0, family, contact, data, config, mesh=None):
    """One fit per dataset (the leading axis), vmapped. With `mesh`, the datasets are padded to a
    multiple of its device count (with copies of the last one) and GSPMD splits them over it."""
    inputs = (theta0, family, contact, data)
    if mesh is None:
        return jax.vmap(fit_one, in_axes=(0, 0, 0, 0, None))(*inputs, config)
    count = theta0.shape[0]
    extra = (-count) % mesh.size
    inputs = jtu.tree_map(lambda x: pad(x, count + extra), inputs)
    sharding = NamedSharding(mesh, PartitionSpec(mesh.axis_names[0]))
    inputs = jax.lax.with_sharding_constraint(inputs, sharding)
    out = jax.vmap(fit_one, in_axes=(0, 0, 0, 0, None))(*inputs, config)
    out = jax.lax.with_sharding_constraint(out, sharding)
    return jtu.tree_map(lambda x: x[:count], out)


def fit_models(model, contact, data, config, mesh=None):
    """(The fitted models, their `Fit`) for a batch of starting models, contacts and datasets,
    stacked along a leading axis: each model encoded as the `Family` (θ₀), fitted (`fit_all`), and
    decoded back to its class. One traced function from the inputs to the outputs, so that a
    process that loads it compiles nothing."""
    dtype = data.v0.dtype
    theta0, family = jax.vmap(lambda m, c: Family.encode(m, c, dtype))(model, contact)
    out = fit_all(theta0, family, contact, data, config, mesh)
    return jax.vmap(decode)(model, out.theta), out


fit_models_jit = eqx.filter_jit(fit_models)
