"""Friction calibrated from measured oblique impacts: `calibrate_oblique` fits μ (and, where the
data determine them, the tangential stiffness and the normal model's damping) to tangential
restitutions, rebound angles and rebound spins by Levenberg-Marquardt, differentiating through
the oblique solve; `ObliqueCalibration` is its result."""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int
import numpy as np

from .._physics.contact import Bodies, Contact
from .._physics.friction import Friction
from .._physics.measurements import ObliqueMeasurements, QUANTITIES
from .._physics.models import AbstractForceModel
from .._solve.options import SolverOptions
from .._solve.outcome import Outcome
from .._solve.single import collide_oblique_one, traced_variant
from .._util.arrays import cast
from .fitting import decode, Family, free_parameters, STATUS
from .optimizers import LevenbergMarquardt, Point

# What `calibrate_oblique` can fit, by name: μ, the tangential stiffness, the normal damping.
FITTABLE = ("mu", "stiffness", "damping")
# `calibrate_oblique`'s defaults: the budget of model evaluations, the relative step tolerance.
STEPS, TOL = 50, 1e-8


# Where an oblique fit's reasons are not those of `calibrate` (`STATUS`).
REASONS = {
    3: "a simulated impact did not separate (captured: no rebound, its values NaN) at the returned "
    "parameters",
    6: "a simulated impact ran out of its step budget (raise `max_steps`) or took more than 28 changes "
    "between stick and slip, so its values are unknown (NaN)",
}


class ObliqueCalibration(eqx.Module):
    """The result of [`calibrate_oblique`][jaxcontact.calibrate_oblique].

    **Fields:**

    - `model`: the fitted normal force model (SI units).
    - `friction`: the fitted [`Friction`][jaxcontact.Friction] (μ; stiffness in Pa or N/m).
    - `names`: the fitted parameters, in the order of `params`: `"log_mu"` and
        `"log_stiffness"` (natural logs of μ and of the stiffness in SI units), then the normal
        model's own as [`calibrate`][jaxcontact.calibrate] names them, prefixed `"normal_"`
        (`"normal_log_damping"`; `"normal_log_mu"`, `"normal_n"` for the non-Newtonian dashpot).
    - `params`: their values, shape (p,).
    - `covariance`: their covariance, shape (p, p); scaled by the residual variance (only the
        relative weights 1/σ² of the data count), infinite where the data do not determine them.
    - `standard_errors`: √diag(covariance), shape (p,).
    - `data`: the [`ObliqueMeasurements`][jaxcontact.ObliqueMeasurements] fitted.
    - `fitted`: the model's value at each data point, shape (N,), in the data's units.
    - `residuals`: (fitted − value)/σ, shape (N,).
    - `rms`: the root mean square of `residuals`.
    - `status`: why the fit stopped, as a code; `reason` says it in words and `converged` is
        `status == 0`: the Gauss-Newton step fell below `tol` (relative) with every value finite and
        every fitted impact separated. Otherwise `params` is the best point found (the start where
        none was finite), and a value whose solve ran out of `max_steps` (status 6), or of an
        impact that did not separate (captured: no rebound; status 3), is NaN. A point with a NaN
        value is never accepted: where none was, the start's impacts say why.
    - `num_steps`: the model evaluations taken.
    - `separated`: whether every fitted impact separated (a captured one has no rebound).
    """

    model: AbstractForceModel
    friction: Friction
    names: tuple[str, ...] = eqx.field(static=True)
    params: Float[Array, " p"]
    covariance: Float[Array, "p p"]
    standard_errors: Float[Array, " p"]
    data: ObliqueMeasurements
    fitted: Float[Array, " N"]
    residuals: Float[Array, " N"]
    rms: Float[Array, ""]
    status: Int[Array, ""]
    num_steps: Int[Array, ""]
    separated: Bool[Array, ""]

    @property
    def converged(self) -> Bool[Array, ""]:
        return self.status == 0

    @property
    def reason(self) -> str:
        """Why the fit stopped, in words."""
        return REASONS.get(int(self.status), STATUS[int(self.status)])


class ObliqueProblem(eqx.Module):
    """What the residuals depend on besides θ: the start, the contact, the data and the solver's
    options (`prepare` makes it)."""

    fit: tuple[str, ...] = eqx.field(static=True)
    model: AbstractForceModel
    friction: Friction
    contact: Contact
    bodies: Bodies
    data: ObliqueMeasurements
    options: SolverOptions
    variant: Array | None

    def unpack(self, theta):
        """(normal model, friction) at θ."""
        i, model, friction = 0, self.model, self.friction
        if "mu" in self.fit:
            friction = eqx.tree_at(lambda f: f.mu, friction, jnp.exp(theta[i]))
            i += 1
        if "stiffness" in self.fit:
            friction = eqx.tree_at(lambda f: f.stiffness, friction, jnp.exp(theta[i]))
            i += 1
        if "damping" in self.fit:
            model = decode(self.model, theta[i:])
        return model, friction

    def values(self, theta):
        """(the model's value at each data point, each impact's `Outcome` code)."""
        model, friction = self.unpack(theta)
        data = self.data
        vn, vt = data.speed * jnp.cos(data.angle), data.speed * jnp.sin(data.angle)

        def one(a, b):
            spins = (jnp.zeros_like(a), jnp.zeros_like(a))
            return collide_oblique_one(
                model, friction, self.contact, self.bodies, a, b, spins, self.options, self.variant
            )

        out = jax.vmap(one)(vn, vt)
        table = jnp.stack([out.tangential_restitution, out.rebound_angle, -out.spin])
        fitted = jnp.take_along_axis(table, data.quantity[None, :], axis=0)[0]
        return fitted, out.outcome

    def point(self, theta) -> tuple[Point, Array]:
        """The residuals (fitted − value)/σ and their Jacobian, from one solve with forward
        sensitivities per data point, and each impact's `Outcome` code."""

        def residuals(th):
            fitted, outcome = self.values(th)
            r = (fitted - self.data.value) / self.data.sigma
            return r, (r, fitted, outcome)

        jacobian, (r, fitted, outcome) = jax.jacfwd(residuals, has_aux=True)(theta)
        return Point(theta, r, jacobian, fitted, outcome == Outcome.SEPARATED), outcome


def _start(fit, model, friction, contact, dtype):
    """(θ0, the names of θ, the normal model's `Family` or None): log μ, log k_t and the normal
    model's θ (as `calibrate` encodes it)."""
    parts, names, family = [], [], None
    if "mu" in fit:
        parts.append(jnp.log(jnp.asarray(friction.mu, dtype))[None])
        names.append("log_mu")
    if "stiffness" in fit:
        parts.append(jnp.log(jnp.asarray(friction.stiffness, dtype))[None])
        names.append("log_stiffness")
    if "damping" in fit:
        theta, family = Family.encode(model, contact, dtype)
        parts.append(theta)
        names.extend("normal_" + n for n in free_parameters(model))
    return jnp.concatenate(parts), tuple(names), family


@eqx.filter_jit
def _fit(problem: ObliqueProblem, theta0, steps, tol):
    optimizer = LevenbergMarquardt()
    dtype = theta0.dtype
    inf = jnp.asarray(jnp.inf, dtype)
    n, p = problem.data.value.shape[0], theta0.shape[0]
    # Nothing accepted yet: no fitted values (NaN), an infinite loss.
    empty = Point(
        theta0, jnp.full(n, inf), jnp.zeros((n, p), dtype), jnp.full(n, jnp.nan, dtype), jnp.zeros(n, bool)
    )

    def cond(carry):
        k, *_, done = carry
        return (k < steps) & ~done

    def body(carry):
        k, state, best, theta, start, _ = carry
        trial, outcome = problem.point(theta)
        start = jnp.where(k == 0, outcome, start)
        state, best, theta = optimizer.step(state, best, trial, lambda x: x)
        step = jnp.linalg.lstsq(best.jacobian, best.residuals)[0]
        small = jnp.max(jnp.abs(step)) <= tol * (1.0 + jnp.max(jnp.abs(best.theta)))
        done = jnp.isfinite(best.loss) & small
        return k + 1, state, best, theta, start, done

    start = jnp.zeros(n, jnp.int32)
    carry = (jnp.zeros((), jnp.int32), optimizer.init(theta0), empty, theta0, start, jnp.zeros((), bool))
    k, _, best, _, start, done = jax.lax.while_loop(cond, body, carry)
    return k, best, start, done


def _check(fit, friction, data):
    if not isinstance(data, ObliqueMeasurements):
        raise TypeError(f"`data` must be a jaxcontact.ObliqueMeasurements, got {type(data).__name__}")
    if not isinstance(friction, Friction) or friction.stiffness is None:
        raise ValueError("`friction` must be a jaxcontact.Friction with its `stiffness` (the starting point)")
    unknown = [name for name in fit if name not in FITTABLE]
    if unknown or not fit or len(set(fit)) != len(fit):
        raise ValueError(f"`fit` must name some of {FITTABLE}, each once, got {fit!r}")
    codes = np.asarray(data.quantity)
    if np.any((codes < 0) | (codes >= len(QUANTITIES))):
        raise ValueError(f"`data.quantity` must index {QUANTITIES}")


def prepare(model, friction, contact, data, fit, solver_options):
    """The checked inputs of a fit, in float64 where it is enabled: (the `ObliqueProblem`, θ0, the
    names of θ, the normal model's `Family` or None)."""
    _check(fit, friction, data)
    dtype = jnp.result_type(float)
    model, friction, contact, data = cast((model, friction, contact, data), dtype)
    data = eqx.tree_at(lambda d: d.quantity, data, jnp.asarray(data.quantity, jnp.int32))
    theta0, names, family = _start(fit, model, friction, contact, dtype)
    options = SolverOptions(**solver_options).traced(dtype)
    bodies = Bodies(radius_a=contact.radius, mass_a=contact.mass)
    traced, variant = traced_variant(friction)  # one compile for the four Mindlin variants
    problem = ObliqueProblem(fit, model, traced, contact, bodies, data, options, variant)
    return problem, theta0, names, family


def calibrate_oblique(
    model: AbstractForceModel,
    friction: Friction,
    contact: Contact,
    data: ObliqueMeasurements,
    *,
    fit: tuple[str, ...] = ("mu",),
    steps: int = STEPS,
    tol: float = TOL,
    **solver_options,
) -> ObliqueCalibration:
    """Fit friction to measured oblique impacts of a sphere on a wall, by Levenberg-Marquardt on
    the weighted residuals, with their Jacobian differentiated through the oblique solve
    ([`collide_oblique`][jaxcontact.collide_oblique]: exact forward sensitivities through every
    change between stick and slip).

    **Arguments:**

    - `model`: the normal force model (SI units), and the start of its damping if it is fitted.
    - `friction`: the [`Friction`][jaxcontact.Friction] (its variant, and the start of μ and of
        the stiffness, in Pa for Mindlin's, N/m for `"linear_history"`; a rolling resistance in
        it is held fixed).
    - `contact`: the [`Contact`][jaxcontact.Contact] of the sphere and the wall.
    - `data`: the [`ObliqueMeasurements`][jaxcontact.ObliqueMeasurements] (incidence angles in
        rad, the speed in m/s; e.g. [`kharaz_measurements`][jaxcontact.kharaz_measurements]).
    - `fit`: what to fit, some of `"mu"`, `"stiffness"` and `"damping"` (the normal model's
        damping parameters, as [`calibrate`][jaxcontact.calibrate] fits them). Each is fitted as
        its logarithm. Fit only what the data determine: `standard_errors` says where they do not.
    - `steps`: the budget of model evaluations (default 50).
    - `tol`: the fit stops, converged, when the Gauss-Newton step is below `tol·(1 + max|θ|)`
        (default 1e-8).
    - `**solver_options`: fields of [`SolverOptions`][jaxcontact.SolverOptions].

    **Returns:**

    An [`ObliqueCalibration`][jaxcontact.ObliqueCalibration]: the fitted model and friction, the
    parameters with their covariance and standard errors (scaled by the residual variance, as
    scipy's `curve_fit` does by default), the fitted values and residuals.
    """
    if not isinstance(steps, int) or steps < 1:
        raise ValueError(f"`steps` must be a positive integer, got {steps!r}")
    prepared = prepare(model, friction, contact, data, tuple(fit), solver_options)
    return fit_prepared(*prepared, friction.tangential, steps, tol)


def fit_prepared(problem: ObliqueProblem, theta0, names, family, tangential: str, steps: int, tol: float):
    """`calibrate_oblique` of what `prepare` returned, for the friction variant `tangential`."""
    fit, dtype = problem.fit, theta0.dtype
    k, best, start, done = _fit(problem, theta0, jnp.asarray(steps), jnp.asarray(tol, dtype))
    p = theta0.shape[0]
    dof = best.residuals.shape[0] - p
    hessian = best.jacobian.T @ best.jacobian
    eigenvalues = jnp.linalg.eigvalsh(hessian)
    identifiable = eigenvalues[0] > 1e3 * jnp.finfo(dtype).eps * eigenvalues[-1]
    variance = jnp.sum(best.residuals**2) / max(dof, 1) if dof > 0 else jnp.inf
    covariance = jnp.where(identifiable, variance * jnp.linalg.inv(hessian), jnp.inf)
    # A point with an impact that did not separate (captured: no rebound, NaN values) or that ran
    # out of its steps (NaN) is never accepted; where none was, the start's outcomes say why.
    nothing = ~jnp.all(jnp.isfinite(best.fitted))
    exhausted = nothing & jnp.any(start == Outcome.EXHAUSTED)
    captured = jnp.where(nothing, jnp.any(start == Outcome.CAPTURED), ~jnp.all(best.separated))
    finite = jnp.isfinite(jnp.sum(best.residuals**2)) & jnp.all(jnp.isfinite(best.theta))
    # The normal model's θ follows μ's and the stiffness's (those two are logs: always valid).
    invalid = jnp.zeros((), bool) if family is None else ~family.valid(best.theta[len(fit) - 1 :])
    status = jnp.select([exhausted, captured, ~finite, invalid, ~done], [6, 3, 2, 4, 1], 0)
    # No residual where a solve gave no value (the loop keeps them infinite, never accepted).
    residuals = jnp.where(jnp.isfinite(best.fitted), best.residuals, jnp.nan)
    fitted_model, fitted_friction = problem.unpack(best.theta)
    fitted_friction = dataclasses.replace(fitted_friction, tangential=tangential)
    return ObliqueCalibration(
        model=fitted_model,
        friction=fitted_friction,
        names=names,
        params=best.theta,
        covariance=covariance,
        standard_errors=jnp.sqrt(jnp.diagonal(covariance)),
        data=problem.data,
        fitted=best.fitted,
        residuals=residuals,
        rms=jnp.sqrt(jnp.mean(residuals**2)),
        status=status,
        num_steps=k,
        separated=jnp.all(best.separated),
    )
