"""`Calibration`: the result of a fit, with its data, statistics and diagnosis."""

import dataclasses

import equinox as eqx
from jaxtyping import Array, ArrayLike, Bool, Float, Int
import numpy as np

from .._collide import collide
from .._physics.contact import Contact
from .._physics.models import (
    AbstractForceModel,
    Hertz,
    KuwabaraKono,
    LeeHerrmann,
    LinearSpringDashpot,
    NonNewtonianDashpot,
    PowerLaw,
    Tsuji,
)
from .._util.arrays import array_namespace, take
from .._util.json_values import decode_json, encode_json
from .fitting import STATUS

# The model classes `Calibration.from_dict` rebuilds, by name.
MODEL_CLASSES = {
    cls.__name__: cls
    for cls in (PowerLaw, NonNewtonianDashpot, Hertz, LeeHerrmann, KuwabaraKono, Tsuji, LinearSpringDashpot)
}
# The array fields of a Calibration, in `to_dict`'s keys (v0 carries its unit).
_ARRAYS = {
    "params": "params",
    "covariance": "covariance",
    "loss": "loss",
    "residuals": "residuals",
    "v0": "v0_m_s",
    "restitution": "restitution",
    "sigma": "sigma",
    "mask": "mask",
    "fitted_restitution": "fitted_restitution",
    "status": "status",
    "identifiable": "identifiable",
    "num_steps": "num_steps",
    "loss_history": "loss_history",
    "ode_difference": "ode_difference",
}
_CONTACT = {"mass": "mass_kg", "radius": "radius_m", "modulus": "modulus_pa"}


class Calibration(eqx.Module):
    """The result of [`calibrate`][jaxcontact.calibrate] (or of
    [`calibrate_batch`][jaxcontact.calibrate_batch], whose fields then carry a leading batch axis;
    index it, `calibration[i]`, for one dataset).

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
    - `num_steps`: the optimiser's iterations (model evaluations); `loss_history`: the loss of the
        accepted point after each (NaN after the end).
    - `method`: `"optax"`, `"lm"` or `"master"`.
    - `ode_difference`: for `method="master"`, the largest |e_ODE - e_master| over the data at the
        fitted parameters: the fitted model's restitution recomputed by the ODE solve at the
        defaults, against the master curve's (dimensionless). NaN for the other methods.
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
    ode_difference: Float[Array, "*batch"] | None = None

    @property
    def converged(self) -> Bool[Array, "*batch"]:
        return self.status == 0

    @property
    def standard_errors(self) -> Float[Array, "*batch p"]:
        xp = array_namespace(self.covariance)
        return xp.sqrt(xp.diagonal(xp.asarray(self.covariance), axis1=-2, axis2=-1))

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
        xp = array_namespace(self.mask, self.fitted_restitution, self.restitution)
        mask, fitted, e = (xp.asarray(x) for x in (self.mask, self.fitted_restitution, self.restitution))
        err = xp.where(mask, fitted - e, 0.0)
        return xp.sqrt(xp.sum(err**2, axis=-1) / xp.sum(mask, axis=-1))

    def __len__(self):
        if self.loss.ndim == 0:
            raise TypeError("a single Calibration has no length")
        return self.loss.shape[0]

    def __getitem__(self, i) -> "Calibration":
        if self.loss.ndim == 0:
            raise TypeError("a single Calibration cannot be indexed")
        return take(self, i)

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

    def to_dict(self) -> dict:
        """This (single, unbatched) calibration as a dict of JSON values, which
        `json.dumps(..., allow_nan=False)` accepts and `Calibration.from_dict` turns back into an
        equal `Calibration`.

        **Returns:**

        A dict with the keys

        - `model`: the model's class name, e.g. `"NonNewtonianDashpot"`; `model_fields`: its fields
            by name (SI units; `None` for a field that is `None`).
        - `contact`: `{"mass_kg", "radius_m", "modulus_pa"}`, the effective m* (kg), R* (m), E* (Pa).
        - `names`, `method`, and the array fields as (nested) lists: `params`, `covariance`, `loss`,
            `residuals`, `v0_m_s` (m/s), `restitution`, `sigma` (`None` as a whole where no σ was
            given), `mask`, `fitted_restitution`, `status`, `identifiable`, `num_steps`,
            `loss_history`; `dtypes`: the dtype of each of them, by field name.
        - `parameters`: what `parameters()` gives, for people,
            `{name: {"value", "standard_error"}}` in SI units; and `converged`, `reason` and
            `rms_restitution` (the RMS misfit in restitution). These four are derived and
            `from_dict` ignores them.

        Non-finite numbers are encoded so that the dict is strict JSON: NaN as `None` (`null`), +inf
        and -inf as the strings `"inf"` and `"-inf"` (a covariance is inf where the parameters are
        not identifiable; the loss history is NaN after the last iteration).
        """
        self._single()
        out = {
            "model": type(self.model).__name__,
            "model_fields": {
                f.name: encode_json(getattr(self.model, f.name)) for f in dataclasses.fields(self.model)
            },
            "contact": {key: encode_json(getattr(self.contact, name)) for name, key in _CONTACT.items()},
            "names": list(self.names),
            "method": self.method,
            "parameters": {
                name: {"value": encode_json(value), "standard_error": encode_json(error)}
                for name, (value, error) in self.parameters().items()
            },
        }
        arrays = {name: getattr(self, name) for name in _ARRAYS}
        if arrays["ode_difference"] is None:
            arrays["ode_difference"] = np.asarray(np.nan, np.asarray(self.loss).dtype)
        out |= {key: encode_json(arrays[name]) for name, key in _ARRAYS.items()}
        if np.all(np.isnan(np.asarray(self.sigma))):
            out["sigma"] = None
        out["dtypes"] = {name: str(np.asarray(arrays[name]).dtype) for name in _ARRAYS}
        out |= {
            "converged": bool(self.converged),
            "reason": self.reason,
            "rms_restitution": encode_json(self.rms),
        }
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Calibration":
        """The `Calibration` that `to_dict` wrote.

        **Arguments:**

        - `d`: the dict (e.g. read back with `json.load`); keys other than those `to_dict` writes
            are ignored, and so are its derived ones (`parameters`, `converged`, `reason`,
            `rms_restitution`).

        **Returns:**

        A single `Calibration` whose arrays equal the original's (values, shapes and dtypes; the
        model's and the contact's fields in the dtype of `params`).

        **Raises:**

        `ValueError` for an unknown model class or a missing key.
        """
        if d.get("model") not in MODEL_CLASSES:
            raise ValueError(f"unknown model class {d.get('model')!r}; known: {', '.join(MODEL_CLASSES)}")
        model_class = MODEL_CLASSES[d["model"]]
        if "ode_difference" not in d:  # written before the field existed
            d = d | {"ode_difference": None, "dtypes": d.get("dtypes", {}) | {"ode_difference": "float64"}}
        try:
            dtypes = {name: d["dtypes"][name] for name in _ARRAYS}
            fields = [d["model_fields"][f.name] for f in dataclasses.fields(model_class)]
            contact = {name: d["contact"][key] for name, key in _CONTACT.items()}
            arrays = {name: d[key] for name, key in _ARRAYS.items()}
            names, method = tuple(d["names"]), d["method"]
        except KeyError as error:
            raise ValueError(f"not a Calibration dict: it has no {error.args[0]!r}") from None
        real = dtypes["params"]
        if arrays["sigma"] is None:
            arrays["sigma"] = [None] * len(arrays["v0"])
        # Fields in declaration order are the classes' __init__ arguments.
        return cls(
            model=model_class(*[None if x is None else decode_json(x, real) for x in fields]),
            contact=Contact(**{name: decode_json(x, real) for name, x in contact.items()}),
            names=names,
            method=method,
            **{name: decode_json(value, dtypes[name]) for name, value in arrays.items()},
        )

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
        if self.ode_difference is not None and np.isfinite(float(self.ode_difference)):
            gap = float(self.ode_difference)
            lines.append(f"  fitted on the master curve; the ODE solve differs by {gap:.2g} in e")
        return "\n".join(lines)
