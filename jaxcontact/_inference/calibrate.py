"""Calibration: fit a force model's damping parameters to measured restitution, by differentiating
the terminal-velocity misfit through the diffrax solve and its event times.

The loss is the paper's (Alizadeh et al. 2013, Section 4): at each measured point (v0_i, e_i) the
simulated terminal velocity v_end,i = -e_sim,i·v0_i is compared with the measured -e_i·v0_i,

    r_i = (v_end,i - (-e_i·v0_i)) / s_i,    loss = Σ r_i²,

with s_i = v0_i·σ_i when restitution errors σ_i are given (so r_i = (e_sim,i - e_i)/σ_i and the loss
is a χ²), and s_i = 1 m/s otherwise (the paper's unweighted misfit, in m²/s²).

Every model is fitted internally as the [`PowerLaw`][jaxcontact.PowerLaw] family, with the
exponents its class fixes as constants (a named model's α and β, and γ where it is not fitted), so
that the fit's solve is the one [`collide`][jaxcontact.collide] compiles for that class: one
compilation serves every model of a class (a `PowerLaw`'s exponents are traced).
"""

from collections.abc import Callable, Sequence
import dataclasses
import math
from typing import TYPE_CHECKING

import jax
import jax.numpy as jnp
from jax.sharding import Mesh
from jaxtyping import ArrayLike
import numpy as np

from .._collide import collide
from .._master.tables import MasterTable, table_for
from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._scaling import scale
from .._solve.batching import check_batching
from .._solve.options import SolverOptions
from .._util.arrays import as_array, bucket, cast, pad, stack, take
from .._util.compiled import compiled
from .._util.validation import check_restitution_data, is_concrete
from .calibration import Calibration
from .fitting import Config, Data, fit_models, fit_models_jit, free_parameters

if TYPE_CHECKING:
    import optax


def calibrate_batch(
    models: AbstractForceModel | Sequence[AbstractForceModel],
    contacts: Contact | Sequence[Contact],
    v0: Sequence[ArrayLike],
    restitution: Sequence[ArrayLike],
    *,
    sigma: Sequence[ArrayLike] | None = None,
    method: str = "optax",
    optimizer: "optax.GradientTransformation | None" = None,
    steps: int | None = None,
    tol: float = 1e-8,
    gradients: str = "forward",
    progress: Callable | None = None,
    dtype=None,
    mesh: Mesh | None = None,
    ode_check: bool = True,
    **solver_options,
) -> Calibration:
    """Calibrate many datasets in one vmapped, jit-compiled call: one fit per dataset, each with
    its own starting model and contact. Datasets of different lengths are padded and masked.

    **Arguments:**

    - `models`: one starting model for every dataset, or a sequence of them, all of one class.
    - `contacts`: one [`Contact`][] for every dataset, or a sequence (m* in kg, R* in m, E* in Pa).
    - `v0`, `restitution`, `sigma`: sequences with one 1-D array per dataset: impact velocities
        in m/s, measured restitution, and (optionally) its standard errors, dimensionless.
    - `ode_check`: for `method="master"`, whether the restitution at the optimum is recomputed by
        the ODE solve (`Calibration.ode_difference`; NaN when skipped, as for the other methods).
    - `mesh`: a one-axis `jax.sharding.Mesh` (e.g. [`batch_mesh`][]`()`) to split the datasets
        over its devices; their number is padded to a multiple of the device count inside.
    - the other arguments: as for [`calibrate`][].

    **Returns:**

    A [`Calibration`][] whose fields carry a leading axis of the number of datasets.
    """
    config = _config(
        method, optimizer, steps, tol, gradients, progress, dtype, sigma is not None, solver_options
    )
    _check_batching_arguments(mesh, solver_options, optimizer, method)
    models, contacts, checked = _datasets(models, contacts, v0, restitution, sigma)
    if method == "master":
        config = dataclasses.replace(config, table=_master_table(models[0]))
    dtype = jnp.result_type(float) if dtype is None else dtype
    batch, padded_sigma = _pad_datasets(checked, dtype)
    model = stack([cast(m, dtype) for m in models])
    contact = stack([cast(c, dtype) for c in contacts])
    args = (model, contact, batch, config, mesh)
    concrete = mesh is None and is_concrete(args)
    fitted_model, out = compiled("calibrate", fit_models, args) if concrete else fit_models_jit(*args)
    # Back to the longest dataset's length (the bucket's padding is masked: it changes nothing).
    cut = (slice(None), slice(max(v.size for v, _, _ in checked)))
    batch, padded_sigma = take((batch, padded_sigma), cut)
    out = dataclasses.replace(out, residuals=take(out.residuals, cut), fitted=take(out.fitted, cut))
    if method == "master" and ode_check:
        ode_difference = _ode_difference(fitted_model, contact, batch, out.fitted)
    else:
        ode_difference = as_array(np.full(len(models), np.nan), dtype)
    return Calibration(
        model=fitted_model,
        contact=contact,
        names=free_parameters(models[0]),
        method=method,
        params=out.theta,
        covariance=out.covariance,
        loss=out.loss,
        residuals=out.residuals,
        v0=batch.v0,
        restitution=batch.restitution,
        sigma=as_array(padded_sigma, dtype),
        mask=batch.mask,
        fitted_restitution=out.fitted,
        status=out.status,
        identifiable=out.identifiable,
        num_steps=out.num_steps,
        loss_history=take(out.history, (slice(None), slice(int(config.steps)))),
        ode_difference=ode_difference,
    )


def _master_table(model: AbstractForceModel) -> MasterTable:
    """The bundled master table `method="master"` fits `model` on (found by its exponents);
    `ValueError` where none serves it, or where the table's γ is fixed but the model's is free."""
    table = table_for(model)
    if len(type(model).free_parameters) == 2 and table.exponents[2] is not None:
        raise ValueError(
            f"method='master' cannot fit the velocity exponent of {type(model).__name__}: the "
            f"{table.name} table has a fixed γ = {table.exponents[2]}; use method='lm'"
        )
    return table


def _ode_difference(model, contact, batch, master_restitution):
    """max |e_ODE - e_master| over each dataset's points at its fitted model (the ODE solve at the
    defaults): how far the master curve's fit is from what the solve says. `model`, `contact` and
    `batch` are stacked, one row per dataset."""
    out = []
    for i in range(batch.v0.shape[0]):
        ode = collide(take(model, i), take(contact, i), take(batch.v0, i)).restitution
        if not is_concrete(ode):
            gap = jnp.where(batch.mask[i], jnp.abs(ode - master_restitution[i]), 0.0)
            out.append(jnp.max(gap))
            continue
        gap = np.abs(np.asarray(ode) - np.asarray(master_restitution)[i])
        out.append(np.max(np.where(np.asarray(batch.mask)[i], gap, 0.0)))
    return stack(out)


def _check_batching_arguments(mesh, solver_options, optimizer, method):
    check_batching(None, mesh)
    if "adjoint" in solver_options:
        raise ValueError(
            "`adjoint` does not apply: derivatives are exact sensitivities (`gradients` picks the mode)"
        )
    if optimizer is not None and method != "optax":
        raise ValueError("`optimizer` applies to method='optax' only")


def _config(method, optimizer, steps, tol, gradients, progress, dtype, weighted, solver_options) -> Config:
    """The checked fitting configuration (`Config`)."""
    if method not in ("optax", "lm", "master"):
        raise ValueError(f"`method` must be 'optax', 'lm' or 'master', got {method!r}")
    if method == "master" and {k: v for k, v in solver_options.items() if k != "adjoint"}:
        raise ValueError("method='master' takes no solver options (it reads the master tables)")
    if gradients not in ("forward", "reverse"):
        raise ValueError(f"`gradients` must be 'forward' or 'reverse', got {gradients!r}")
    if steps is None:
        steps = 200 if method == "optax" else 100
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ValueError(f"`steps` must be a positive integer, got {steps!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"`tol` must be finite and > 0, got {tol!r}")
    if method == "optax" and optimizer is None:
        optimizer = "lbfgs"  # `optimizers.LBFGS`, made inside the fit (see `Config`)
    dtype = jnp.result_type(float) if dtype is None else dtype
    options = {k: v for k, v in solver_options.items() if k != "adjoint"}
    return Config(
        method=method,
        gradients=gradients,
        optimizer=optimizer,
        buffer=max(steps, 256),
        weighted=as_array(bool(weighted)),
        progress=progress,
        options=SolverOptions(**options).traced(dtype),
        steps=as_array(steps),
        tol=as_array(tol, dtype),
    )


def _datasets(models, contacts, v0, restitution, sigma):
    """(models, contacts, [(v0, e, σ or None)]): one of each per dataset, checked."""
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
    free_parameters(models[0])
    checked = [
        check_restitution_data(
            v, e, None if sigma is None else sigma[i], "" if count == 1 else f" (dataset {i})"
        )
        for i, (v, e) in enumerate(zip(v0, restitution, strict=True))
    ]
    return models, contacts, checked


def _pad_datasets(checked, dtype):
    """The datasets padded to one length, that of the longest one's bucket (`bucket`, 16·4^k), and
    stacked (`Data`, masked), and σ padded with NaN."""
    length = bucket(max(v.size for v, _, _ in checked))
    data, padded_sigma = [], []
    for v, e, s in checked:
        padded_sigma.append(pad(np.full(v.size, np.nan) if s is None else s, length, np.nan))
        weight = np.ones_like(v) if s is None else 1.0 / (v * s)
        data.append(
            Data(
                v0=as_array(pad(v, length, v[0]), dtype),
                restitution=as_array(pad(e, length, e[0]), dtype),
                weight=as_array(pad(weight, length, 0.0), dtype),
                mask=as_array(pad(np.ones(v.size, bool), length, False)),
            )
        )
    return stack(data), np.stack(padded_sigma)


def calibrate(
    model: AbstractForceModel,
    contact: Contact,
    v0: ArrayLike,
    restitution: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    method: str = "optax",
    optimizer: "optax.GradientTransformation | None" = None,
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
    - `method`: `"optax"` (default): an optax optimiser on the loss Σr², by default L-BFGS.
        `"lm"`: Levenberg-Marquardt on the residuals r. Both evaluate the model once per
        iteration (see `optimizer`), so that the compiled fit holds one solve with
        sensitivities. `"master"`: Levenberg-Marquardt with the
        restitution read from the model's master table ([`load_tables`][jaxcontact.load_tables])
        instead of solved: the same loss, statistics and diagnosis in milliseconds a step, for the
        models and the range the tables serve (a point outside it ends the fit with its reason).
        At the optimum the restitution is recomputed by the ODE solve, and the largest difference
        is `Calibration.ode_difference`. No solver options apply.
    - `optimizer`: an optax `GradientTransformation` for `method="optax"`; default: optax's
        L-BFGS direction (`optax.scale_by_lbfgs`) with a bisection line search for the weak Wolfe
        conditions, one trial step per iteration (no learning rate to tune, and superlinear
        convergence on these smooth, few-parameter problems). Pass the same instance again to
        reuse the compilation. An optimiser that calls the loss itself (as `optax.lbfgs()`'s zoom
        line search does) compiles one more solve for each place it calls it.
    - `steps`: the iteration budget, in model evaluations (default 200 for optax, 100 for lm
        and master; a rejected trial step counts as one).
    - `tol`: the tolerance on the parameters (log μ, n, ...): the fit stops, converged, when the
        Gauss-Newton step at the current point is below `tol·(1 + max|θ|)`, or below 1e-3 of each
        parameter's standard error.
    - `gradients`: how each point's restitution is differentiated through the solve and its event
        times: `"forward"` (default; `jax.jacfwd`, one tangent per free parameter) or `"reverse"`
        (`jax.jacrev`). Both give the same exact sensitivities.
    - `progress`: a function `(iteration, loss)` called from inside the compiled loop at every
        iteration (through `jax.debug.callback`), or `None`.
    - `**solver_options`: fields of [`SolverOptions`][] except `adjoint` (which `gradients` picks).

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


def starting_model(
    model_class: type, contact: Contact, v0: ArrayLike, restitution: ArrayLike, n: float = 1.0
) -> AbstractForceModel:
    """A data-driven starting point for [`calibrate`][]: the model whose dimensionless damping
    group Λ (docs/equations.md, "Scaling") equals that of the Tsuji model with the data's median
    restitution, at the median velocity. Exact for Tsuji; within a factor of a few for the others.

    **Arguments:**

    - `model_class`: a model class with a damping of its own and a Hertz spring:
        `NonNewtonianDashpot`, `KuwabaraKono`, `Tsuji` or `LeeHerrmann`.
    - `contact`: the [`Contact`][] (SI units).
    - `v0`, `restitution`: the data (m/s, dimensionless).
    - `n`: the power-law index to start a `NonNewtonianDashpot` from.

    **Returns:**

    An instance of `model_class` (SI units).
    """
    try:
        gamma = n if "n" in model_class.free_parameters else None
        unit = model_class.from_damping(1.0, gamma=gamma)
    except (AttributeError, TypeError, ValueError):
        names = "NonNewtonianDashpot, KuwabaraKono, Tsuji, LeeHerrmann"
        raise ValueError(
            f"no starting rule for {getattr(model_class, '__name__', model_class)}; use one of {names}"
        ) from None
    v = float(np.median(np.asarray(v0, float)))
    e = float(np.clip(np.median(np.asarray(restitution, float)), 0.05, 0.995))
    # Tsuji's Λ is its α_d, exactly (C = α_d·√(m*·K)), whose restitution is e at every v0.
    lam = math.sqrt(5.0) * -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
    # The unit model's Λ is Λ per unit C (through a kept executable: eagerly, `scale`'s dozen
    # small operations would each compile in every new process).
    inputs = cast((unit, contact, v), jnp.result_type(float))
    damping = lam / float(compiled("scale", scale, inputs).lam)
    return unit.with_damping(damping)
