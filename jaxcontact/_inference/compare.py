"""Comparing models on the same data: one calibration each, and Akaike's information criterion."""

import math

import equinox as eqx
from jaxtyping import ArrayLike
import numpy as np

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel, KuwabaraKono, LeeHerrmann, NonNewtonianDashpot, Tsuji
from .calibrate import calibrate, starting_model
from .calibration import Calibration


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
