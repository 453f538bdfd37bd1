"""Batched evaluation: many collisions, of any models, contacts and velocities, in one vmapped call.

Each model is written as the general [`PowerLaw`][jaxcontact.PowerLaw] family, its exponents,
stiffness and damping one row of an array with the contact's m*, R* and E*, so that one compilation
serves every model, material and velocity. A stage's rows are padded to a common size so that
stages share that compilation.
"""

import dataclasses
import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._collide import collide, trajectory
from ..._physics.contact import Contact
from ..._physics.models import AbstractForceModel, PowerLaw
from ..._solve.results import Collision, Trajectory
from ..._util.arrays import pad

PAD_TO = 128
"""Stage sizes are rounded up to a multiple of this many rows."""


class Series(eqx.Module):
    """The collisions of one model and contact at each impact velocity (numpy arrays, SI units):
    `v0` (m/s) and the [`Collision`][jaxcontact.Collision] fields of the same name."""

    v0: np.ndarray
    restitution: np.ndarray
    restitution_no_attraction: np.ndarray
    contact_time: np.ndarray
    repulsive_time: np.ndarray
    max_overlap: np.ndarray
    max_force: np.ndarray
    impulse_repulsive: np.ndarray
    impulse_attractive: np.ndarray
    separated: np.ndarray
    outcome: np.ndarray
    num_steps: np.ndarray


class History(eqx.Module):
    """The time series of one collision (numpy arrays): `t` (s), `overlap` δ (m), `velocity` dδ/dt
    (m/s) and `force` F (N, negative = repulsive), as in [`Trajectory`][jaxcontact.Trajectory]."""

    t: np.ndarray
    overlap: np.ndarray
    velocity: np.ndarray
    force: np.ndarray


@dataclasses.dataclass(frozen=True)
class StandIn:
    """A KK or TS stand-in that is calibrated after the rows naming it are laid out.

    **Fields:**

    - `model`: `"KK"` or `"TS"`.
    - `dataset`: what it was calibrated to: a Table 2 material (`"BR"`) or a Fig. 2 restitution
        level (`0.7`).
    """

    model: str
    dataset: str | float


@dataclasses.dataclass(frozen=True)
class Request:
    """Collisions asked for under `key`: `model` (a force model, or a `StandIn` resolved when
    the rows run), `contact` and the impact velocities `v0` (m/s, 1-D)."""

    key: tuple
    model: AbstractForceModel | StandIn
    contact: Contact
    v0: np.ndarray


def row(model: AbstractForceModel, contact: Contact) -> tuple[float, ...]:
    """A model and contact as the eight numbers (α, β, γ, K, C, m*, R*, E*) of one batch row (SI)."""
    p = model.as_power_law(contact)
    numbers = (p.alpha, p.beta, p.gamma, p.stiffness(contact), p.damping, contact.mass, contact.radius)
    return tuple(float(x) for x in numbers + (contact.modulus,))


def family(p):
    """The model and contact of one batch row `p` (see `row`)."""
    return PowerLaw(p[0], p[1], p[2], p[4], p[3]), Contact(p[5], p[6], p[7])


@eqx.filter_jit
def collide_rows(params, v0):
    """One collision per row of `params` (see `row`) at the impact velocity `v0` (m/s)."""
    return jax.vmap(lambda p, v: collide(*family(p), v))(params, v0)


@eqx.filter_jit
def trajectory_rows(params, v0, n):
    """The histories, `n` samples each, of the collisions of `collide_rows`."""
    return jax.vmap(lambda p, v: trajectory(*family(p), v, n=n))(params, v0)


def padded_size(*counts: int) -> int:
    """The one batch size for stages of `counts` rows: the largest, rounded up to `PAD_TO`."""
    return PAD_TO * math.ceil(max(counts) / PAD_TO)


class Rows:
    """Collisions requested under keys, run together in one vmapped call."""

    def __init__(self):
        self.requests: list[Request] = []

    def add(self, key: tuple, model, contact: Contact, v0) -> None:
        """Ask for the collisions of `model` (a force model or a `StandIn`) and `contact` at
        `v0` (m/s, a scalar or 1-D), under `key`."""
        self.requests.append(Request(key, model, contact, np.atleast_1d(np.asarray(v0, float))))

    def __len__(self) -> int:
        return sum(r.v0.size for r in self.requests)

    def arrays(self, size: int, resolve=None):
        """The rows' parameters `(size, 8)` and velocities `(size,)`, padded with copies of the last
        row. `resolve(stand_in)` gives the model of each `StandIn`."""
        rows = []
        for r in self.requests:
            model = resolve(r.model) if isinstance(r.model, StandIn) else r.model
            rows.append(np.tile(row(model, r.contact), (r.v0.size, 1)))
        params = pad(np.concatenate(rows), size)
        v0 = pad(np.concatenate([r.v0 for r in self.requests]), size)
        return jnp.asarray(params, jnp.float64), jnp.asarray(v0, jnp.float64)

    def split(self, fields: dict) -> dict:
        """`{field: array over all rows}` -> `{key: {field: its part}}`."""
        parts, start = {}, 0
        for r in self.requests:
            parts[r.key] = {k: x[start : start + r.v0.size] for k, x in fields.items()}
            start += r.v0.size
        return parts

    def collide(self, size: int, resolve=None) -> dict:
        """Every request's `Series`, by key, from one call of `size` rows (padded: equal sizes
        share a compilation). `resolve` as for `arrays`."""
        out = collide_rows(*self.arrays(size, resolve))
        parts = self.split({f.name: np.asarray(getattr(out, f.name)) for f in dataclasses.fields(Collision)})
        return {r.key: Series(v0=r.v0, **parts[r.key]) for r in self.requests}

    def trajectories(self, n: int, resolve=None) -> dict:
        """Every request's `History` (one velocity per request), by key, `n` samples each."""
        out = trajectory_rows(*self.arrays(len(self), resolve), n)
        parts = self.split({f.name: np.asarray(getattr(out, f.name)) for f in dataclasses.fields(Trajectory)})
        return {key: History(**{k: x[0] for k, x in part.items()}) for key, part in parts.items()}
