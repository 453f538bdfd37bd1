"""What became of each collision: `Outcome`, the integer codes of `Collision.outcome`."""

import enum


class Outcome(enum.IntEnum):
    """The outcome of one collision, as stored in [`Collision.outcome`][jaxcontact.Collision]
    (an integer array; compare it with these members, e.g. `out.outcome == jc.Outcome.SEPARATED`).

    - `SEPARATED` (0): the answer. δ returned to 0 within the time budget
      (`max_scaled_time`), at a rebound speed the solve resolves (above 100·atol·v0).
    - `CAPTURED` (1): the answer, a physical result: e = 0, and the times are those
      simulated (lower bounds). Over-damped: the rebound does not bring δ back to 0 within
      the time budget, or creeps back slower than the solve resolves.
    - `EXHAUSTED` (2): no answer; the float fields are NaN, with NaN derivatives. A solve
      ran out of its step budget (`max_steps` per phase) or overflowed before it could keep
      its tolerance. Raise `max_steps`.
    - `INVALID` (3): no answer; the float fields are NaN. A traced input out of its domain
      (v0, m*, K or an exponent not finite and positive, or a negative damping); concrete
      ones raise `ValueError` instead.
    - `OUTSIDE_TABLE` (4): no answer; the float fields are NaN. `method="master"` only: a
      traced input outside the range the table serves (concrete ones raise `ValueError`).

    `Collision.separated` is `outcome == Outcome.SEPARATED`.
    """

    SEPARATED = 0
    CAPTURED = 1
    EXHAUSTED = 2
    INVALID = 3
    OUTSIDE_TABLE = 4
