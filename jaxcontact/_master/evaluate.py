"""The master path of `collide`: the tables evaluated at each collision's Λ (and n)."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._physics.contact import Contact
from .._physics.models import AbstractForceModel
from .._scaling import Scale, scale
from .._solve.problem import ScaledCollision
from .._solve.results import assemble, Collision
from .._util.validation import is_concrete
from .tables import load_tables, MasterTable, N0, SKEW, table_for


def collide_master(model: AbstractForceModel, contact: Contact, v0) -> Collision:
    """`collide(model, contact, v0, method="master")` for a flat, float `v0` (m/s): see
    [`collide`][jaxcontact.collide]. Concrete inputs outside the table raise `ValueError`."""
    table = table_for(model)
    out, inside, log_lam, n = _evaluate(table.name, model, contact, v0)
    if is_concrete((log_lam, n)) and not bool(np.all(np.asarray(inside))):
        k = int(np.argmin(np.asarray(inside)))
        where = f"log10 Λ = {float(log_lam[k]):.4g}" + ("" if n is None else f", n = {float(n[k]):.4g}")
        if n is None:
            ranges = f"log10 Λ in [{table.bounds[0][0]}, {table.bounds[0][1]}]"
        else:
            ranges = (
                f"n in [{table.bounds[1][0]}, {table.bounds[1][1]}] and log10 Λ - {SKEW}·(n - {N0}) in "
                f"[{table.bounds[0][0]}, {table.bounds[0][1]}]"
            )
        raise ValueError(
            f"method='master': at v0 = {float(v0[k])!r} m/s the collision has {where}, outside the "
            f"{table.name} table ({ranges}); use method='ode' (no extrapolation)"
        )
    return out


def restitution_on_table(name: str, model, contact, v0):
    """(restitution, inside) of `model` at each impact velocity of the 1-D `v0` (m/s) on the bundled
    table `name`, traceable and differentiable: where the collision lies outside the table (`inside`
    False) the restitution is that at the nearest point of the table, not NaN, so that an optimiser
    stepping outside still sees finite values. (For fitting: `collide` NaN-masks instead.)"""
    table = load_tables()[name]
    s = eqx.filter_vmap(lambda v: scale(model, contact, v))(v0)
    inside = _inside(table, s)
    return _dimensionless(table, s, inside).restitution, inside


def _inside(table: MasterTable, s: Scale):
    """Whether each collision's group lies in the range the table serves (and its inputs are valid)."""
    n = s.gamma if table.exponents[2] is None else None
    u = table.coordinate(jnp.log10(s.lam), n)
    inside = s.valid & (u >= table.bounds[0][0]) & (u <= table.bounds[0][1])
    if n is not None:
        inside = inside & (n >= table.bounds[1][0]) & (n <= table.bounds[1][1])
    return inside


def _dimensionless(table: MasterTable, s: Scale, inside) -> ScaledCollision:
    """The table's dimensionless outcome at the group of `s` (moved onto the table where not
    `inside`, so that no NaN reaches a derivative of the others)."""
    n = s.gamma if table.exponents[2] is None else None
    lo, hi = table.bounds[0]
    u = table.coordinate(jnp.log10(s.lam), n)
    u_in = jnp.clip(jnp.where(inside, u, lo), lo, hi)
    n_in = None if n is None else jnp.clip(jnp.where(inside, n, table.bounds[1][0]), *table.bounds[1])
    f = table(u_in if n is None else u_in + SKEW * (n_in - N0), n_in)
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
        separated=inside,
        num_steps=jnp.zeros(jnp.shape(e), jnp.int32),
    )


@eqx.filter_jit
def _evaluate(name: str, model, contact, v0):
    """(Collision, inside, log10 Λ, n or None): one compiled evaluation of the bundled table `name`
    (named, not passed, so that its grids stay compile-time constants)."""
    table = load_tables()[name]
    s = eqx.filter_vmap(lambda v: scale(model, contact, v))(v0)
    n = s.gamma if table.exponents[2] is None else None
    inside = _inside(table, s)
    out = assemble(s, _dimensionless(table, s, inside), inside)
    return out, inside, jnp.log10(s.lam), n
