"""Inverse calibration on the master curves: the damping that gives a restitution (bisection), and
the non-Newtonian dashpot's (μ, n) from a few points (least squares), in milliseconds."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel, NonNewtonianDashpot
from .._scaling import scale
from .._util.validation import check_positive, check_range, is_concrete
from .tables import load_tables, table_for


def _unit_model(cls, n):
    """The model of class `cls` with C = 1 (and index n): Λ is proportional to C, so its Λ is Λ/C.
    `ValueError` if the class has no master-curve inverse."""
    try:
        return cls.from_damping(jnp.ones(()), gamma=n)
    except (AttributeError, TypeError, ValueError):
        name = getattr(cls, "__name__", repr(cls))
        raise ValueError(f"no master-curve inverse for {name}") from None


def damping_for_restitution(cls, restitution, v0, contact: Contact, n=None) -> AbstractForceModel:
    """The model of class `cls` whose restitution at impact velocity `v0` is `restitution`: the
    inverse of the master curve e = f(Λ) (at fixed n), by bisection on log10 Λ (f is strictly
    decreasing in Λ: `tests/test_master.py` checks it on every tabulated column).

    **Arguments:**

    - `cls`: [`NonNewtonianDashpot`][jaxcontact.NonNewtonianDashpot],
        [`KuwabaraKono`][jaxcontact.KuwabaraKono], [`Tsuji`][jaxcontact.Tsuji] or
        [`LeeHerrmann`][jaxcontact.LeeHerrmann].
    - `restitution`: e, dimensionless, inside the table's range (about 1e-3 < e < 1 - 1e-6).
    - `v0`: the impact velocity, m/s.
    - `contact`: the [`Contact`][jaxcontact.Contact] (m* in kg, R* in m, E* in Pa).
    - `n`: the power-law index, for the non-Newtonian dashpot only.

    **Returns:**

    The model (μ in N m^-1 (m/s)^-n, or the damping C in SI units). Differentiable in its
    inputs (implicit differentiation of the root).
    """
    needs_n = "n" in getattr(cls, "free_parameters", ())
    if (n is None) == needs_n:
        raise ValueError("`n` is needed for NonNewtonianDashpot, and only for it")
    check_range("restitution", restitution, 0.0, 1.0, closed_high=False)
    check_positive("v0", v0)
    if n is not None:
        check_range("n", n, 0.0, 5.0, closed_high=True)
    e, v0 = jnp.asarray(restitution, float), jnp.asarray(v0, float)
    n_arr = None if n is None else jnp.asarray(n, float)
    unit = _unit_model(cls, n_arr)
    table = table_for(unit)
    name = cls.__name__
    if (
        n_arr is not None
        and is_concrete(n_arr)
        and not table.bounds[1][0] <= float(n_arr) <= table.bounds[1][1]
    ):
        raise ValueError(f"`n` = {float(n_arr)!r} is outside the master table's range {table.bounds[1]}")
    if is_concrete((e, n_arr)):
        lo, hi = table.log_lam_bounds(n_arr)
        f = lambda x: table(x, n_arr).restitution  # noqa: E731
        top, bottom = float(f(jnp.asarray(lo))), float(f(jnp.asarray(hi)))
        if not bottom < float(e) < top:
            raise ValueError(
                f"`restitution` = {float(e)!r} is outside the {name} master curve's range "
                f"({bottom:.6g}, {top:.6g}) at this n; use jaxcontact.calibrate"
            )
    log_lam = _invert(table, e, jnp.zeros(()) if n_arr is None else n_arr)
    return cls.from_damping(10.0**log_lam / scale(unit, contact, v0).lam, gamma=n_arr)


@eqx.filter_jit
def _invert(table, e, n):
    """log10 Λ with f(log10 Λ, n) = e on `table` (bisection, differentiable by the implicit
    function theorem)."""
    n = n if len(table.axes) == 2 else None
    lo, hi = table.log_lam_bounds(n)
    sol = optx.root_find(
        lambda x, args: table(x, n).restitution - args,
        optx.Bisection(rtol=1e-14, atol=1e-13),
        0.5 * (lo + hi),
        args=e,
        options=dict(lower=lo, upper=hi),
        max_steps=200,
        throw=False,
    )
    return sol.value


def _log10_lam(log10_c, n, contact, v0):
    """log10 Λ of the non-Newtonian dashpot with C = 10^log10_c and index n at `v0` (m/s)."""
    unit = NonNewtonianDashpot.from_damping(1.0, gamma=n)
    return log10_c + jnp.log10(scale(unit, contact, v0).lam)


def _residuals(theta, args):
    """Master-curve restitution minus the data at θ = (log10 C, n), C = 4πμ."""
    table, contact, v0, e = args
    (lo, hi), (n_lo, n_hi) = table.bounds
    n = jnp.clip(theta[1], n_lo, n_hi)
    x = jnp.clip(table.coordinate(_log10_lam(theta[0], n, contact, v0), n), lo, hi)
    return table.at(x, n).restitution - e


@eqx.filter_jit
def _least_squares(theta0, args):
    return optx.least_squares(
        _residuals,
        optx.LevenbergMarquardt(rtol=1e-12, atol=1e-12),
        theta0,
        args=args,
        max_steps=200,
        throw=False,
    )


class MasterFit(eqx.Module):
    """The result of [`fit_master`][jaxcontact.fit_master].

    **Fields:**

    - `model`: the fitted [`NonNewtonianDashpot`][jaxcontact.NonNewtonianDashpot] (μ in N m^-1 (m/s)^-n).
    - `residuals`: fitted minus given restitution at each point, dimensionless.
    - `converged`: whether Levenberg-Marquardt converged inside the table's range.
    """

    model: AbstractForceModel
    residuals: jax.Array
    converged: jax.Array


def fit_master(v0, restitution, contact: Contact, n0: float = 1.0) -> MasterFit:
    """(μ, n) of the non-Newtonian dashpot from two or more (v0, e) points, by Levenberg-Marquardt
    least squares on the master curve: milliseconds, where [`calibrate`][jaxcontact.calibrate]
    solves ODEs.

    **Arguments:**

    - `v0`: impact velocities, m/s, at least two distinct.
    - `restitution`: the restitution at each, dimensionless.
    - `contact`: the [`Contact`][jaxcontact.Contact] (m* in kg, R* in m, E* in Pa).
    - `n0`: the starting n (μ starts from the one-point inverse at the median velocity).

    **Returns:**

    A [`MasterFit`][jaxcontact.MasterFit].
    """
    v0, e = np.asarray(v0, float).reshape(-1), np.asarray(restitution, float).reshape(-1)
    if v0.shape != e.shape:
        raise ValueError(f"`v0` and `restitution` need matching shapes, got {v0.shape} and {e.shape}")
    if np.unique(v0).size < 2:
        raise ValueError(
            "fit_master needs restitution at two or more distinct velocities (n is not identifiable)"
        )
    check_positive("v0", v0)
    check_range("restitution", e, 0.0, 1.0, closed_high=False)
    table = load_tables()["NonNewtonianDashpot"]
    (lo, hi), (n_lo, n_hi) = table.bounds
    k = int(np.argsort(v0)[v0.size // 2])
    start = damping_for_restitution(NonNewtonianDashpot, e[k], v0[k], contact, n=n0)
    v0j, ej = jnp.asarray(v0), jnp.asarray(e)

    theta0 = jnp.array([jnp.log10(start.damping_coefficient(contact)), n0])
    sol = _least_squares(theta0, (table, contact, v0j, ej))
    theta = sol.value
    u = table.coordinate(_log10_lam(theta[0], theta[1], contact, v0j), theta[1])
    inside = (n_lo < float(theta[1]) < n_hi) and bool(np.all((np.asarray(u) > lo) & (np.asarray(u) < hi)))
    model = NonNewtonianDashpot.from_damping(10.0 ** theta[0], gamma=theta[1])
    ok = (sol.result == optx.RESULTS.successful) & inside
    return MasterFit(
        model=model, residuals=_residuals(theta, (table, contact, v0j, ej)), converged=jnp.asarray(ok)
    )
