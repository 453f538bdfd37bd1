"""The result of posterior sampling (`Posterior`) and its predictions (`RestitutionBand`)."""

import dataclasses

import equinox as eqx
import jax
from jaxtyping import Array, Bool, Float, Int
import numpy as np

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._solve.options import SolverOptions
from .._util.arrays import as_array, take
from .._util.compiled import compiled
from .._util.json_values import decode_json, encode_json
from .calibration import MODEL_CLASSES
from .fitting import Family, model_restitution

RHAT_LIMIT = 1.01  # chains with a larger R-hat have not mixed (Vehtari et al. 2021)


def all_mixed(rhat) -> bool:
    """Whether every R-hat in `rhat` is at most `RHAT_LIMIT` (and finite)."""
    rhat = np.asarray(rhat)
    return bool(np.all(np.isfinite(rhat) & (rhat <= RHAT_LIMIT)))


class RestitutionBand(eqx.Module):
    """Posterior quantiles of the restitution against impact velocity, from
    [`Posterior.predict`][jaxcontact.Posterior.predict].

    - `v0`: the velocities, in m/s; `quantiles`: the levels, e.g. (0.05, 0.5, 0.95).
    - `restitution`: (quantile, velocity), the posterior quantiles of e (dimensionless), from the
        ODE solve at each of `draws` posterior draws.
    - `extrapolated`: where a velocity lies outside the data's range: there the band is what the
        posterior implies, with nothing measured to hold it.
    """

    v0: Float[Array, " velocities"]
    quantiles: Float[Array, " levels"]
    restitution: Float[Array, "levels velocities"]
    extrapolated: Bool[Array, " velocities"]
    draws: int = eqx.field(static=True)


def _band_restitution(thetas, model, contact, v0, options):
    """e at every velocity for every θ (draw, velocity) of `model`'s class, by the ODE solve."""
    _, family = Family.encode(model, contact, thetas.dtype)
    fn = model_restitution(family, contact, options, None)
    return jax.vmap(lambda theta: fn(theta, v0)[0])(thetas)


_ARRAYS = (
    "bounds",
    "draws",
    "noise",
    "v0",
    "restitution",
    "sigma",
    "mask",
    "estimate",
    "covariance",
    "rhat",
    "ess",
    "divergences",
    "acceptance",
    "step_size",
    "gradient_evaluations",
)


class Posterior(eqx.Module):
    """The result of [`posterior`][jaxcontact.posterior] (or of
    [`posterior_batch`][jaxcontact.posterior_batch], whose fields carry a leading batch axis;
    index it, `posterior[i]`, for one dataset).

    **Fields:**

    - `model`, `contact`: the least-squares fit the chains started from (SI units), and the contact.
    - `names`: the sampled parameters, as `Calibration.names` (e.g. `("log_mu", "n")`).
    - `method`: `"master"` or `"ode"`; `prior`: the prior, in words; `bounds`: its (low, high).
    - `draws`: (chain, sample, parameter), in the coordinates of `Calibration.params`.
    - `noise`: (chain, sample), the draws of the inferred σ, or NaN where σ was given.
    - `v0` (m/s), `restitution`, `sigma` (NaN where inferred), `mask`: the data, padded.
    - `estimate`, `covariance`: the least-squares estimate and its Gaussian covariance.
    - `rhat`, `ess`: R-hat and bulk effective sample size of each parameter (then σ, if inferred).
    - `divergences`: divergent transitions per chain; `acceptance`: mean acceptance per chain;
        `step_size`: the adapted step size per chain.
    - `gradient_evaluations`: the log-density gradients computed, over all chains (warm-up and
        draws); each costs one simulated collision per data point (with its derivatives).
    """

    model: AbstractForceModel
    contact: Contact
    names: tuple[str, ...] = eqx.field(static=True)
    method: str = eqx.field(static=True)
    prior: str = eqx.field(static=True)
    bounds: Float[Array, "*batch params 2"]
    draws: Float[Array, "*batch chains samples params"]
    noise: Float[Array, "*batch chains samples"]
    v0: Float[Array, "*batch points"]
    restitution: Float[Array, "*batch points"]
    sigma: Float[Array, "*batch points"]
    mask: Bool[Array, "*batch points"]
    estimate: Float[Array, "*batch params"]
    covariance: Float[Array, "*batch params params"]
    rhat: Float[Array, "*batch quantities"]
    ess: Float[Array, "*batch quantities"]
    divergences: Int[Array, "*batch chains"]
    acceptance: Float[Array, "*batch chains"]
    step_size: Float[Array, "*batch chains"]
    gradient_evaluations: Int[Array, "*batch"]

    def __len__(self):
        if self.draws.ndim == 3:
            raise TypeError("a single Posterior has no length")
        return self.draws.shape[0]

    def __getitem__(self, i) -> "Posterior":
        if self.draws.ndim == 3:
            raise TypeError("a single Posterior cannot be indexed")
        out = take(self, i)
        return dataclasses.replace(out, bounds=self.bounds) if self.bounds.ndim == 2 else out

    def _single(self):
        if self.draws.ndim != 3:
            raise TypeError("index a batched Posterior first, posterior[i]")

    @property
    def noise_inferred(self) -> bool:
        """Whether σ was sampled (not given)."""
        return bool(np.all(np.isfinite(np.asarray(self.noise))))

    @property
    def quantities(self) -> tuple[str, ...]:
        """The names of `rhat` and `ess`: the parameters, then `"sigma"` where σ was inferred."""
        return self.names + (("sigma",) if self.noise_inferred else ())

    @property
    def mixed(self) -> bool:
        """Whether every R-hat is at most 1.01 (and finite)."""
        return all_mixed(self.rhat)

    def values(self) -> np.ndarray:
        """All draws, (chain × sample, quantity), in the order of `quantities`."""
        self._single()
        draws = np.asarray(self.draws).reshape(-1, len(self.names))
        if self.noise_inferred:
            draws = np.concatenate([draws, np.asarray(self.noise).reshape(-1, 1)], axis=1)
        return draws

    def summary(self) -> str:
        """A few lines for people: the prior, each quantity's mean, sd and 5-50-95 % quantiles with
        R-hat and ESS, the least-squares estimate beside it, and divergences and mixing, flagged."""
        if self.draws.ndim != 3:
            return "\n\n".join(self[i].summary() for i in range(len(self)))
        chains, samples = self.draws.shape[:2]
        path = "the master table" if self.method == "master" else "the ODE solve"
        points = int(np.sum(np.asarray(self.mask)))
        lines = [
            f"{type(self.model).__name__} posterior by NUTS on {path}: {chains} chains × {samples} draws, "
            f"{points} points",
            f"  prior: {self.prior}",
            "  noise: "
            + ("σ inferred (half-normal prior, scale 0.1)" if self.noise_inferred else "σ given per point"),
            "  " + " ".join(f"{h:>10s}" for h in ("", "mean", "sd", "5%", "50%", "95%", "R-hat", "ESS")),
        ]
        values, rhat, ess = self.values(), np.asarray(self.rhat), np.asarray(self.ess)
        for j, name in enumerate(self.quantities):
            x = values[:, j]
            q = np.quantile(x, [0.05, 0.5, 0.95])
            lines.append(
                f"  {name:>10s} {x.mean():10.5g} {x.std(ddof=1):10.3g} "
                + " ".join(f"{v:10.5g}" for v in q)
                + f" {rhat[j]:10.3f} {ess[j]:10.0f}"
            )
        errors = np.sqrt(np.abs(np.diagonal(np.asarray(self.covariance))))
        estimate = ", ".join(
            f"{n} = {v:.5g} ± {e:.2g}"
            for n, v, e in zip(self.names, np.asarray(self.estimate), errors, strict=True)
        )
        lines.append(f"  least squares (Gaussian): {estimate}")
        divergent = np.asarray(self.divergences)
        if divergent.sum():
            bad = ", ".join(str(i) for i in np.flatnonzero(divergent))
            lines.append(
                f"  WARNING: {int(divergent.sum())} divergent transitions of {chains * samples} "
                f"(chains {bad}): the draws near them may be biased"
            )
        else:
            lines.append(f"  no divergent transitions of {chains * samples}")
        if self.mixed:
            lines.append(f"  mixed: every R-hat ≤ {RHAT_LIMIT}")
        else:
            worst = self.quantities[int(np.nanargmax(np.where(np.isfinite(rhat), rhat, np.inf)))]
            lines.append(
                f"  WARNING: the chains have not mixed (R-hat of {worst} is {np.max(rhat):.3f} > "
                f"{RHAT_LIMIT}); take more warm-up or more draws"
            )
        return "\n".join(lines)

    def predict(
        self, v0, quantiles=(0.05, 0.5, 0.95), max_draws: int = 400, **solver_options
    ) -> RestitutionBand:
        """The posterior band of restitution at the velocities `v0` (m/s, 1-D), inside the data's
        range or outside it, from the ODE solve at up to `max_draws` posterior draws (evenly
        thinned) and `**solver_options` ([`SolverOptions`][jaxcontact.SolverOptions]).

        **Returns:**

        A [`RestitutionBand`][jaxcontact.RestitutionBand] of the `quantiles` (levels in [0, 1]).
        """
        self._single()
        v0 = np.asarray(v0, float).reshape(-1)
        levels = np.asarray(quantiles, float)
        if v0.size == 0 or not np.all(np.isfinite(v0) & (v0 > 0)):
            raise ValueError("`v0` must hold finite velocities > 0 (m/s)")
        if not np.all((levels >= 0) & (levels <= 1)):
            raise ValueError("`quantiles` must lie in [0, 1]")
        dtype = self.draws.dtype
        draws = np.asarray(self.draws).reshape(-1, len(self.names))
        keep = np.unique(np.linspace(0, draws.shape[0] - 1, min(max_draws, draws.shape[0])).astype(int))
        options = SolverOptions(**solver_options).traced(dtype)
        args = (as_array(draws[keep], dtype), self.model, self.contact, as_array(v0, dtype), options)
        e = np.asarray(compiled("posterior_predict", _band_restitution, args))
        data = np.asarray(self.v0)[np.asarray(self.mask)]
        return RestitutionBand(
            v0=as_array(v0, dtype),
            quantiles=as_array(levels, dtype),
            restitution=as_array(np.nanquantile(e, levels, axis=0), dtype),
            extrapolated=as_array((v0 < data.min()) | (v0 > data.max())),
            draws=int(keep.size),
        )

    def to_arviz(self):
        """The draws as an `arviz.InferenceData` (posterior: each quantity, (chain, draw); sample
        stats: nothing per draw beyond the posterior). Needs `arviz` installed."""
        self._single()
        import arviz

        names = self.quantities
        values = self.values().reshape(*self.draws.shape[:2], len(names))
        return arviz.from_dict(posterior={name: values[..., j] for j, name in enumerate(names)})

    def to_dict(self) -> dict:
        """This (single) posterior as strict JSON values, which `Posterior.from_dict` turns back
        into an equal `Posterior`: `model` and `model_fields` (SI), `contact` (m* kg, R* m, E* Pa),
        `names`, `method`, `prior`, the arrays by field name (NaN as null, ±inf as "inf"/"-inf"),
        and `dtypes`; and, derived (ignored by `from_dict`), `summary`."""
        self._single()
        out = {
            "model": type(self.model).__name__,
            "model_fields": {
                f.name: encode_json(getattr(self.model, f.name)) for f in dataclasses.fields(self.model)
            },
            "contact": {
                f.name: encode_json(getattr(self.contact, f.name)) for f in dataclasses.fields(self.contact)
            },
            "names": list(self.names),
            "method": self.method,
            "prior": self.prior,
        }
        out |= {name: encode_json(getattr(self, name)) for name in _ARRAYS}
        out["dtypes"] = {name: str(np.asarray(getattr(self, name)).dtype) for name in _ARRAYS}
        out["summary"] = self.summary()
        return out

    @classmethod
    def from_dict(cls, d: dict) -> "Posterior":
        """The `Posterior` that `to_dict` wrote. `ValueError` for an unknown model or a missing key."""
        if d.get("model") not in MODEL_CLASSES:
            raise ValueError(f"unknown model class {d.get('model')!r}; known: {', '.join(MODEL_CLASSES)}")
        model_class = MODEL_CLASSES[d["model"]]
        try:
            real = d["dtypes"]["draws"]
            fields = [d["model_fields"][f.name] for f in dataclasses.fields(model_class)]
            contact = {f.name: decode_json(d["contact"][f.name], real) for f in dataclasses.fields(Contact)}
            arrays = {name: decode_json(d[name], d["dtypes"][name]) for name in _ARRAYS}
            static = {"names": tuple(d["names"]), "method": d["method"], "prior": d["prior"]}
        except KeyError as error:
            raise ValueError(f"not a Posterior dict: it has no {error.args[0]!r}") from None
        model = model_class(*[None if x is None else decode_json(x, real) for x in fields])
        return cls(model=model, contact=Contact(**contact), **static, **arrays)


def gaussian_ellipse(mean, covariance, level: float = 0.9, points: int = 200) -> np.ndarray:
    """The (points, 2) outline of the `level` region of a 2-D Gaussian (for plots)."""
    radius = np.sqrt(-2.0 * np.log1p(-level))
    values, vectors = np.linalg.eigh(np.asarray(covariance, float))
    angle = np.linspace(0.0, 2 * np.pi, points)
    circle = np.stack([np.cos(angle), np.sin(angle)])
    return (
        np.asarray(mean, float)[:, None]
        + vectors @ (np.sqrt(np.maximum(values, 0))[:, None] * radius * circle)
    ).T
