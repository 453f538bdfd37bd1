"""What became of each collision: `Outcome`, the integer codes of `Collision.outcome`."""

import enum


class Outcome(enum.IntEnum):
    """The outcome of one collision, as stored in [`Collision.outcome`][jaxcontact.Collision]
    (an integer array; compare it with these members, e.g. `out.outcome == jc.Outcome.SEPARATED`).

    - `SEPARATED` (0): the answer. δ returned to 0 within the time budget
      (`max_scaled_time`), at a rebound speed the solve resolves (above 100·atol·v0).
    - `CAPTURED` (1): the answer, a physical result: over-damped, the rebound does not bring δ
      back to 0 within the time budget, or creeps back slower than the solve resolves. Its
      restitution is 0 and it has no contact time (NaN); everything up to the instant the force
      turns attractive is an answer as for a separated collision: the no-attraction restitution
      (the rebound speed there, which DEM codes that end the contact there, as LAMMPS's
      `limit_damping`, give the sphere), the repulsive time, δ_max, the peak force and the
      impulses. The force always turns attractive before δ returns to 0, at any damping: on the
      way out the rebound speed grows while the force is repulsive, and the force vanishes on a
      creep speed that falls to 0 with the overlap.
    - `EXHAUSTED` (2): no answer; the float fields are NaN, with NaN derivatives. A solve
      ran out of its step budget (`max_steps` per phase) or overflowed before it could keep
      its tolerance. Raise `max_steps`.
    - `INVALID` (3): no answer; the float fields are NaN. A traced input out of its domain
      (v0, m*, K or an exponent not finite and positive, or a negative damping); concrete
      ones raise `ValueError` instead.
    - `OUTSIDE_TABLE` (4): no answer; the float fields are NaN. `method="master"` only: a
      traced input outside the range the table serves (concrete ones raise `ValueError`).

    `Collision.separated` is `outcome == Outcome.SEPARATED`.

    **Which fields hold a number, for each outcome** (SI units; e_rep is
    `restitution_no_attraction`; "NaN": no number is the answer; the last column is EXHAUSTED,
    INVALID and OUTSIDE_TABLE):

    | field | SEPARATED | CAPTURED | no answer |
    |---|---|---|---|
    | `restitution` | e = -v_end/v0 at δ = 0 | 0 | NaN |
    | `restitution_no_attraction` | -v/v0 where the force turns attractive (or e) | the same, > 0 | NaN |
    | `contact_time` | until δ = 0, s | NaN: it has no end | NaN |
    | `repulsive_time` | until the force turns attractive, s | the same (or NaN: below) | NaN |
    | `max_overlap` | δ_max, m | the same | NaN |
    | `max_force` | the first peak of the repulsive force, N | the same | NaN |
    | `impulse_repulsive` | m*·v0·(1 + e_rep), N s | the same | NaN |
    | `impulse_attractive` | m*·v0·(e_rep - e), N s | m*·v0·e_rep (brought to rest) | NaN |
    | `separated` | True | False | False |
    | `num_steps` | accepted steps (0 on the master path) | the same | the steps taken |

    The repulsive time is NaN, with either outcome, where the solve does not resolve the time of
    the force's turn to attraction to 1e-6 of it: a heavily damped rebound creeps along the curve
    where the force vanishes, and crosses it at an ill-conditioned time (its speed there is still
    an answer).

    On the master path, a collision beyond the tabulated separation boundary is CAPTURED, with
    the fields of the repulsive phase from the repulsive tables where they cover it, and NaN
    with `OUTSIDE_TABLE` where they do not, and no repulsive time (docs/master.md).
    """

    SEPARATED = 0
    CAPTURED = 1
    EXHAUSTED = 2
    INVALID = 3
    OUTSIDE_TABLE = 4
