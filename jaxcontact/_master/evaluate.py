"""The master path of `collide`: the tables evaluated at each collision's Λ (and n)."""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array
import numpy as np

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._scaling import Scale, scale_batch
from .._solve.outcome import Outcome
from .._solve.problem import ScaledCollision
from .._solve.results import assemble, Collision
from .._util.arrays import as_array, bucket, pad, take
from .._util.compiled import compiled
from .._util.validation import is_concrete
from .tables import MasterTable, REPULSIVE_FIELDS, table_for

# Where a collision lies, for the master path: in the range a table serves; above the separation
# boundary, in the range its repulsive table serves (it does not separate: e = 0, and the fields
# of the repulsive phase from the repulsive table; reported, not refused); or neither (refused).
SERVED, NOT_SEPARATED, REFUSED = 0, 1, 2
# Above the tabulated boundary by this much (log10 Λ) counts as not separating: the boundary is
# interpolated linearly between points 0.0025-0.012 apart in n.
BOUNDARY_TOLERANCE = 0.01


def collide_master(model: AbstractForceModel, contact: Contact, v0) -> Collision:
    """`collide(model, contact, v0, method="master")` for a flat, float `v0` (m/s): see
    [`collide`][jaxcontact.collide]. Concrete inputs the table does not serve raise `ValueError`."""
    table = table_for(model)
    if is_concrete((model, contact, v0)):
        # Padded to a bucket (copies of the last velocity, cut off again) and through the kept
        # executable, so that a new process or a new length compiles nothing.
        size = v0.shape[0]
        padded = as_array(pad(np.asarray(v0), bucket(size, smallest=128)))
        out, refused, where = compiled("collide_master", _evaluate, (table, model, contact, padded))
        out = take(out, slice(0, size))
        cut = lambda x: np.asarray(x)[:size]  # noqa: E731
        where = eqx.tree_at(lambda w: (w.code, w.v0, w.log_lam), where, replace_fn=cut)
    else:
        out, refused, where = _evaluate_traced(table, model, contact, v0)
    # The refusal is decided on values: concrete here also under an eager `jax.jacfwd` or
    # `jax.grad` (the flag and the group carry no derivative), traced only under `jit`, where
    # the refused collisions are NaN with `Outcome.OUTSIDE_TABLE`, and so are their derivatives.
    if is_concrete((refused, where)) and bool(refused):
        k = int(np.argmax(np.asarray(where.code) == REFUSED))
        v = float(np.asarray(where.v0)[k])
        n = None if where.n is None else float(where.n)
        raise ValueError(_refusal(table, v, float(np.asarray(where.log_lam)[k]), n))
    return out


def _refusal(table: MasterTable, v0: float, log_lam: float, n: float | None) -> str:
    """The message for a collision the table does not serve."""
    where = f"log10 Λ = {log_lam:.4g}" + ("" if n is None else f", n = {n:.4g}")
    if n is not None and not table.edges[1][0] <= n <= table.edges[1][1]:
        ranges = f"n in [{table.edges[1][0]}, {table.edges[1][1]}]"
    else:
        nn = None if n is None else jnp.asarray(n)
        lo, hi = (float(b) for b in table.log_lam_bounds(nn))
        boundary = float(table.separation_boundary(nn))
        ranges = f"log10 Λ in [{lo:.6g}, {hi:.6g}]" + ("" if n is None else " at this n")
        if boundary <= table.cap + 1:
            ranges += f"; it stops separating above log10 Λ ≈ {boundary:.6g}"
        rep = table.repulsive
        if log_lam > boundary + BOUNDARY_TOLERANCE:
            if rep is None:
                ranges += ", and the table has no repulsive table for the captured collisions beyond"
            elif n is not None and not rep.edges[1][0] <= n <= rep.edges[1][1]:
                ranges += (
                    f", and its repulsive table covers the captured collisions beyond only for n in "
                    f"[{rep.edges[1][0]}, {rep.edges[1][1]}]"
                )
            else:
                top = float(rep.log_lam_bounds(nn)[1])
                ranges += f", and its repulsive table the captured collisions beyond up to {top:.6g}"
    return (
        f"method='master': at v0 = {v0!r} m/s the collision has {where}, outside the range the "
        f"{table.name} table serves ({ranges}); use method='ode' (no extrapolation)"
    )


def restitution_on_table(table: MasterTable, model, contact, v0):
    """(restitution, inside) of `model` at each impact velocity of the 1-D `v0` (m/s) on `table`,
    traceable and differentiable: where the collision lies outside the range served
    (`inside` False) the restitution is that at the nearest point of the range, not NaN, so that an
    optimiser stepping outside still sees finite values. (For fitting: `collide` NaN-masks instead.)"""
    s, log_lam = scale_batch(model, contact, v0)
    where, x, _ = _where(table, s, log_lam)
    return _dimensionless(table, s, x, where).restitution, where == SERVED


def _n(table: MasterTable, s: Scale):
    """The index n where it is a table axis (else `None`): one scalar, a batch having one model,
    so that the table is sliced at n once per call."""
    if table.exponents[2] is not None:
        return None
    return jnp.asarray(s.gamma, float)


def _where(table: MasterTable, s: Scale, log_lam):
    """(SERVED, NOT_SEPARATED or REFUSED for each collision, its coordinate x on the table, its
    coordinate y on the repulsive table or `None`); invalid inputs are refused, and so are
    collisions above the separation boundary that the repulsive table does not serve."""
    n = _n(table, s)
    x = table.coordinate(log_lam, n)
    served = s.valid & (x >= table.edges[0][0]) & (x <= table.edges[0][1])
    above = s.valid & (log_lam > table.separation_boundary(n) + BOUNDARY_TOLERANCE)
    if n is not None:
        in_n = (n >= table.edges[1][0]) & (n <= table.edges[1][1])
        served, above = served & in_n, above & in_n
    y = None
    if table.repulsive is None:
        above = jnp.zeros_like(above)
    else:
        y = table.repulsive.coordinate(log_lam, n)
        above = above & table.repulsive.serves(y, n)
    return jnp.where(served, SERVED, jnp.where(above, NOT_SEPARATED, REFUSED)), x, y


def _onto(x, low, high):
    """`x` clipped onto [low, high], with its derivative unchanged inside, ends included (where
    `jnp.clip`'s is halved)."""
    return jnp.where((x >= low) & (x <= high), x, jnp.clip(x, low, high))


def _dimensionless(table: MasterTable, s: Scale, x, where) -> ScaledCollision:
    """The table's dimensionless outcome at coordinate `x` (clipped onto the range served where it
    is not served, so that no NaN reaches a derivative of the others; `coordinate` is finite or
    +inf, and `scale_batch` harmless where the inputs are invalid)."""
    n = _n(table, s)
    x = _onto(x, *table.edges[0])
    if n is not None:
        n = _onto(jnp.where(jnp.isfinite(n), n, table.edges[1][0]), *table.edges[1])
    f = table.at(x, n)
    e = jnp.clip(f.restitution, 0.0, 1.0)
    e_rep = jnp.clip(f.restitution_no_attraction, 0.0, 1.0)
    return ScaledCollision(
        restitution=e,
        restitution_no_attraction=e_rep,
        contact_time=f.contact_time,
        repulsive_time=jnp.minimum(f.repulsive_time, f.contact_time),
        max_overlap=f.max_overlap,
        max_force=f.max_force,
        # By Newton's second law, exactly: the velocity changes over each phase, in m*·v0.
        impulse_repulsive=1.0 + e_rep,
        impulse_attractive=jnp.maximum(e_rep - e, 0.0),
        separated=where == SERVED,
        outcome=jnp.where(where == SERVED, Outcome.SEPARATED, Outcome.CAPTURED).astype(jnp.int32),
        num_steps=jnp.zeros(jnp.shape(e), jnp.int32),
    )


def _captured(table: MasterTable, s: Scale, y, where, dimensionless: ScaledCollision) -> ScaledCollision:
    """`dimensionless` with the collisions beyond the separation boundary (`NOT_SEPARATED`) as
    captured: e = 0, no contact time or repulsive time, the other fields of the repulsive phase from
    the repulsive table
    (at y clipped onto its range elsewhere, so that no NaN reaches a derivative; evaluated only
    where a batch has such a collision)."""
    rep = table.repulsive
    captured = where == NOT_SEPARATED
    n = _n(table, s)
    y = _onto(jnp.where(jnp.isfinite(y), y, 0.0), *rep.edges[0])
    if n is not None:
        n = _onto(jnp.where(jnp.isfinite(n), n, rep.edges[1][0]), *rep.edges[1])
    ones = {f: jnp.ones(jnp.shape(y), y.dtype) for f in REPULSIVE_FIELDS}
    f = jax.lax.cond(jnp.any(captured), lambda: rep.at(y, n), lambda: ones)
    e_rep = jnp.clip(f["restitution_no_attraction"], 0.0, 1.0)
    pick = lambda a, b: jnp.where(captured, a, b)  # noqa: E731
    d = dimensionless
    return ScaledCollision(
        restitution=pick(0.0, d.restitution),
        restitution_no_attraction=pick(e_rep, d.restitution_no_attraction),
        contact_time=pick(jnp.nan, d.contact_time),
        # Not given: the time of a heavily damped collision's turn to attraction is ill-conditioned
        # (its rebound creeps along the curve where the force vanishes), and the tight solves the
        # table was built from do not resolve it to 1e-6 everywhere (the ODE path gives it where
        # it does, NaN elsewhere).
        repulsive_time=pick(jnp.nan, d.repulsive_time),
        max_overlap=pick(f["max_overlap"], d.max_overlap),
        max_force=pick(f["max_force"], d.max_force),
        # By Newton's second law, exactly: the rebound reaches e_rep, and the attraction stops it.
        impulse_repulsive=pick(1.0 + e_rep, d.impulse_repulsive),
        impulse_attractive=pick(e_rep, d.impulse_attractive),
        separated=d.separated,
        outcome=d.outcome,
        num_steps=d.num_steps,
    )


class _Where(eqx.Module):
    """Where each collision lies (`SERVED`, `NOT_SEPARATED` or `REFUSED`), with its v0 (m/s),
    log10 Λ and the table's n, for the refusal message: values only, never differentiated."""

    code: Array
    v0: Array
    log_lam: Array
    n: Array | None


def _evaluate(table: MasterTable, model, contact, v0):
    """(Collision, whether any collision was refused, `_Where`): one compiled evaluation of
    `table` (its grids static, its arrays arguments)."""
    s, log_lam = scale_batch(model, contact, v0)
    where, x, y = _where(table, s, log_lam)
    n = _n(table, s)
    stop = jax.lax.stop_gradient
    located = _Where(where, stop(v0), stop(log_lam), None if n is None else stop(n))
    dimensionless = _dimensionless(table, s, x, where)
    if table.repulsive is not None:
        dimensionless = _captured(table, s, y, where, dimensionless)
    out = assemble(s, dimensionless, where != REFUSED)
    return out, jnp.any(where == REFUSED), located


_evaluate_traced = eqx.filter_jit(_evaluate)
