"""The dimensionless oblique solve: the normal phases of `phases.py` with the tangential state
(`tangential.py`) in the same `diffeqsolve`, the stick/slip transitions as events that end a
segment, and exact derivatives by forward sensitivities.

**Segments.** A `lax.while_loop` runs segments of one compiled `diffeqsolve`. Each ends at the
first of: its normal phase's events (as in `phases.py`), the tangential transition of its mode
(stick to slip where |ft| reaches μ|f|, slip to stick where the spring would unload below the
limit), the same for the rolling resistance where it acts, a certain capture or the time budget.
A normal event advances the phase; a tangential one flips its channel's mode and leaves the
phase. No segment integrates across a transition or the turn. A phase that starts in a mode its
conditions rule out (a slip at the turn to attraction, where |f| grows again) changes it where it
starts, in a segment of no length, once per channel.

**Two events in one step.** diffrax ends a step at the first condition listed that changed sign
in it, not at the earliest. So a segment's conditions reach diffrax as one, their minimum
(`_earliest`), and the one nearest 0 where the segment ended says which it was.

**Resets.** At a slip-to-stick transition the history becomes the one that carries the slip force
(`ScaledOblique.history_in_slip`, `rolling_history_in_slip`); where the rescaled variants start
to unload, h → h/a. The sensitivities go through these maps, and through the state at touch
(`ScaledOblique.initial_state`).
"""

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, Float, Int

from .options import SolverOptions
from .outcome import Outcome
from .phases import (
    attraction_slack,
    capture_bound,
    capture_condition,
    first_order_only,
    normal_outcome,
    phase_conditions,
    PhaseEnds,
)
from .problem import ScaledCollision
from .segment import error_norm, integrate_segment, SegmentEnd
from .tangential import Mode, NORMAL_PARAMETERS, ROLLING_PARAMETERS, ScaledOblique, TANGENTIAL_PARAMETERS

PARAMETERS = NORMAL_PARAMETERS + TANGENTIAL_PARAMETERS + ROLLING_PARAMETERS
# The most segments a collision may take: the four phases and this many transitions between
# stick and slip, of both channels together. Beyond it the solve is EXHAUSTED.
MAX_SEGMENTS = 32


class ScaledObliqueCollision(eqx.Module):
    """The dimensionless outcome of an oblique solve: the normal [`ScaledCollision`][], and the
    tangential impulse J (m*·v0) and slip velocity at the end (v0), the rolling resistance's
    impulse Jr (m*·v0; 0 without it), and the times in stick and in slip (T). NaN where the
    collision did not separate (no rebound), or failed."""

    normal: ScaledCollision
    impulse: Float[Array, ""]
    rolling_impulse: Float[Array, ""]
    slip_end: Float[Array, ""]
    stick_time: Float[Array, ""]
    slip_time: Float[Array, ""]
    transitions: Int[Array, ""]


def _condition_values(problem: ScaledOblique, mode: Mode, slack, held=False):
    """The float event conditions of a segment as one function of (s, y), returning them
    stacked: the normal phase's two and the mode's tangential ones (two, and two more for the
    rolling resistance), each positive where the segment may go on and falling to 0 at its event
    (the tangential ones computed together, once). With `held`, the tangential ones are held at
    1 (see `_held`)."""
    default = jnp.result_type(float)
    normal_one, normal_two = phase_conditions(problem.normal, mode.phase, slack)

    def values(s, y):
        tangential = jnp.where(held, 1.0, jnp.stack(problem.conditions(y, mode))).astype(default)
        return jnp.concatenate([jnp.stack([normal_one(s, y), normal_two(s, y)]), tangential])

    return values


def _held(problem: ScaledOblique, phase, y, slack):
    """Whether a segment that starts at `y` on the way out keeps its mode to separation: below
    ξ = atol (`slack`) the force vanishes towards separation, and stick and slip could alternate
    without end (a Zeno sequence, seen with Kuwabara-Kono's δ^(1/2) dashpot) over an impulse
    below μ·Λ·atol^(1+β). Decided once per segment: a hold that switched on within one would
    raise a condition that had fallen below 0 back above it, and the root finder could take
    separation for the transition before it."""
    return (phase >= 2) & (problem.normal.overlap(y[1]) < slack)


def _earliest(values, s_start):
    """One condition that falls to 0 at the earliest root of any of the conditions `values` in a
    step (their minimum): diffrax ends a step at the first condition listed that changed sign in
    it, not at the earliest, and two transitions can fall in one step (a slip just before the
    force turns attractive). Taken as positive at the segment's start, where some of them are 0 by
    construction and rise (the force rate and the tangential ones at first touch; the new mode's
    at a transition): a minimum of 0 there would keep diffrax from seeing the first step's
    crossings."""
    return lambda s, y: jnp.where(s == s_start, 1.0, jnp.min(values(s, y)))


class _Sensitivities(eqx.Module):
    """The forward sensitivities S = ∂y/∂p of the oblique state (see `phases._Sensitivities`)."""

    problem: ScaledOblique
    names: tuple = eqx.field(static=True)
    p: Array

    def rebuild(self, p) -> ScaledOblique:
        return self.problem.with_parameters(**{n: p[i] for i, n in enumerate(self.names)})

    def vector_field(self, mode):
        def field(s, state, args):
            y, S = state
            fn = lambda yy, pp: self.rebuild(pp).field(s, yy, mode)  # noqa: E731
            tangent = lambda Sj, ej: jax.jvp(fn, (y, self.p), (Sj, ej))[1]  # noqa: E731
            return fn(y, self.p), jax.vmap(tangent, in_axes=(1, 0), out_axes=1)(
                S, jnp.eye(len(self.names), dtype=self.p.dtype)
            )

        return field

    def at_event(self, values_of, which, s, y, S, mode):
        """(S + f·ds*/dp, ds*/dp) at the event that `which` marks among the conditions
        `values_of(problem)` (one function of (s, y) returning them stacked): the total derivative
        of the state there and of the event's s (see `phases._Sensitivities.at_event`)."""
        f = self.problem.field(s, y, mode)
        zero = jnp.zeros_like(s)
        eye = jnp.eye(len(self.names), dtype=self.p.dtype)
        g = lambda s, y, p: values_of(self.rebuild(p))(s, y)  # noqa: E731
        linear = lambda *t: jax.jvp(g, (s, y, self.p), t)[1]  # noqa: E731
        across = jax.vmap(lambda Sj, ej: linear(zero, Sj, ej), in_axes=(1, 0))(S, eye)  # (k, 4)
        num = jnp.sum(jnp.where(which, across, 0.0), axis=1)
        den = jnp.sum(jnp.where(which, linear(jnp.ones_like(s), f, jnp.zeros_like(self.p)), 0.0))
        hit = jnp.any(which)
        ds = jnp.where(hit, -num / jnp.where(hit & (den != 0), den, 1.0), 0.0)
        return S + jnp.outer(f, ds), ds

    def reset(self, fn, y, S):
        """(fn(y, problem), its sensitivities) for a reset map fn of the state."""
        k = len(self.names)
        value = fn(y, self.problem)
        if not k:
            return value, S
        g = lambda yy, pp: fn(yy, self.rebuild(pp))  # noqa: E731
        tangent = lambda Sj, ej: jax.jvp(g, (y, self.p), (Sj, ej))[1]  # noqa: E731
        return value, jax.vmap(tangent, in_axes=(1, 0), out_axes=1)(S, jnp.eye(k, dtype=self.p.dtype))


def _integrate(sens, conditions, mode, s, s_end, y, S, go, options, dtype) -> SegmentEnd:
    """One segment's solve from (s, y, S) to its first event (`integrate_segment`)."""
    problem, k = sens.problem, len(sens.names)
    if k:
        field, y0 = sens.vector_field(mode), (y, S)
        wrap = lambda g: lambda t, y, args, **kw: g(t, y[0])  # noqa: E731
    else:
        field, y0 = (lambda s, y, args: problem.field(s, y, mode)), y
        wrap = lambda g: lambda t, y, args, **kw: g(t, y)  # noqa: E731
    one = jnp.ones_like(problem.normal.p)
    weight = jnp.stack([one, one, jnp.asarray(problem.normal.p)] + [one] * (problem.size - 3))  # z by p
    return integrate_segment(
        field, y0, [wrap(g) for g in conditions], s, s_end, go, options, dtype, error_norm(weight, bool(k))
    )


class _Carry(eqx.Module):
    s: Array
    y: Array
    T: Array  # the total derivative of the state at the segment's start, (5, k)
    ds: Array  # ... and of its s, (k,)
    mode: Mode
    go: Array
    fresh: Array  # per channel (sliding, rolling): may change mode at once (a phase just began)
    points: Array
    jacs: Array
    fired: Array
    steps: Array
    at_max: Array
    attracted: Array
    exhausted: Array
    segments: Array
    transitions: Array
    times: Array  # (stick, slip) time, T
    times_jac: Array  # (2, k)


class _Context(eqx.Module):
    """What every segment of one solve shares."""

    sens: _Sensitivities
    bound: object
    slack: Array
    s_max: Array
    rescaled: object
    options: SolverOptions
    dtype: object = eqx.field(static=True)


def _segment(ctx: "_Context", c: _Carry) -> _Carry:
    """One segment of the solve (see the module docstring), from the carry `c` to the next."""
    problem, sens, options, dtype = ctx.sens.problem, ctx.sens, ctx.options, ctx.dtype
    bound, slack, s_max, k, rescaled = ctx.bound, ctx.slack, ctx.s_max, len(ctx.sens.names), ctx.rescaled
    phase, mode, y = c.mode.phase, c.mode, c.y
    turns_at_once = c.go & (phase == 2) & (problem.normal.attraction_margin(y[1], y[2], slack) <= 0)
    separates_at_once = c.go & (phase == 3) & (y[1] <= 0)
    held = _held(problem, phase, y, slack)
    # A phase that starts in a mode its tangential conditions rule out (beyond rounding)
    # changes mode where it starts: at the turn to attraction, where |f| starts to grow again
    # and a slip stops at once. Each channel (the sliding friction, the rolling resistance)
    # once per phase: a segment each, at the same point.
    eligible = jnp.repeat(c.fresh[: 2 if problem.rolling else 1], 2)  # per condition
    t_start = jnp.where(eligible, jnp.stack(problem.conditions(y, mode)), jnp.inf)
    flips_at_once = c.go & ~held & ~turns_at_once & ~separates_at_once & (jnp.min(t_start) < -slack)
    at_once = turns_at_once | separates_at_once | flips_at_once
    values_of = lambda pr: _condition_values(pr, mode, slack, held)  # noqa: E731
    conditions = (_earliest(values_of(problem), c.s), capture_condition(bound, phase, dtype))
    run = c.go & ~at_once
    # The sensitivities at fixed s from the total derivative at the start: this segment's
    # field carries the start's shift in s (S = T - f·ds/dp).
    S0 = c.T - jnp.outer(problem.field(c.s, y, mode), c.ds) if k else c.T
    end = _integrate(sens, conditions, mode, c.s, s_max, y, S0, run, options, dtype)
    # Which condition ended the segment: the one nearest 0 at its end.
    values = values_of(problem)(end.s, end.y)
    first = jnp.argmin(values)
    event = end.mask[0]
    count = values.shape[0]
    which = (jnp.arange(count) == first) & event
    which = jnp.select(
        [turns_at_once, separates_at_once, flips_at_once],
        [
            jnp.arange(count) == 0,
            jnp.arange(count) == 1,
            jnp.arange(count) == 2 + jnp.argmin(t_start),
        ],
        which,
    )
    normal_hit = which[0] | which[1]
    slides = which[2] | which[3]  # the sliding friction changes mode
    rolls = jnp.any(which[4:])  # the rolling resistance does (False without it)
    flips = slides | rolls
    both = (phase == 0) & (end.y[2] <= 0)
    completes = ~flips  # the phase ends here (or did not run)
    y_end = jnp.where(run, end.y, y)
    # The total derivative of the state where the segment ended, and of that s (a segment
    # that did not run ends where it started).
    S_end, ds_end = end.sensitivities(S0), c.ds
    if k:
        marked = jnp.concatenate([jnp.where(both, jnp.array([False, True]), which[:2]), which[2:]])
        total, ds = sens.at_event(values_of, marked & ~at_once, end.s, end.y, end.sensitivities(S0), mode)
        S_end, ds_end = jnp.where(run, total, c.T), jnp.where(run, ds, c.ds)
    s_end = jnp.where(run, end.s, c.s)
    # The times in stick and in slip.
    slot = jnp.where(mode.stick, 0, 1)
    times = c.times.at[slot].add(y_end[0] - y[0])
    times_jac = c.times_jac.at[slot].add(S_end[0] - c.T[0])
    # The normal bookkeeping of `phases._run`, where the phase completes.
    hit = normal_hit
    skip_next = (phase == 0) & (which[1] | both)
    go_next = (
        jnp.select([phase == 0, phase == 1, phase == 2], [hit & ~skip_next, hit | c.at_max, which[0]], False)
        & ~end.failed
    )
    at = jnp.minimum(phase, 3)
    previous = c.jacs[jnp.maximum(at - 1, 0)]
    points = jnp.where(completes, c.points.at[at].set(y_end), c.points)
    jacs = jnp.where(completes, c.jacs.at[at].set(jnp.where(c.go, S_end, previous)), c.jacs)
    fired = jnp.where(completes, c.fired.at[at].set(hit), c.fired)
    attracted = jnp.where(completes & (phase == 2), which[0], c.attracted)
    at_max = jnp.where(completes & (phase == 0), hit & skip_next, c.at_max)
    new_phase = jnp.where(completes, phase + 1, phase)
    # The mode after the segment (stick to slip: σ = +1 where ft reached +μ|f|), and the
    # resets of the histories.
    new_stick = jnp.where(slides, ~mode.stick, mode.stick)
    new_sigma = jnp.where(slides & mode.stick, jnp.where(which[2], 1.0, -1.0), mode.sigma)
    unstick = slides & ~mode.stick
    rolling_slips = rolls & mode.rolling_stick
    new_rolling_stick = jnp.where(rolls, ~mode.rolling_stick, mode.rolling_stick)
    new_rolling_sigma = jnp.where(rolling_slips, jnp.where(which[4], 1.0, -1.0), mode.rolling_sigma)
    rolling_unstick = rolls & ~mode.rolling_stick
    unloads = completes & go_next & (new_phase == 2)

    def reset(yy, pr):
        h = jnp.where(unstick, pr.history_in_slip(yy, phase, mode.sigma), yy[3])
        if rescaled is not False:
            # Into unloading: h → h/a (a > 0 at maximum overlap).
            a = jnp.sqrt(pr.normal.overlap(yy[1]))
            h = jnp.where(unloads & rescaled, h / jnp.where(a > 0, a, 1.0), h)
        yy = yy.at[3].set(h)
        if pr.rolling:
            carried = pr.rolling_history_in_slip(yy, phase, mode.rolling_sigma)
            yy = yy.at[5].set(jnp.where(rolling_unstick, carried, yy[5]))
        return yy

    y_next, T_next = sens.reset(reset, y_end, S_end)
    return _Carry(
        s=s_end,
        y=y_next,
        T=T_next,
        ds=ds_end,
        mode=Mode(new_phase, new_stick, new_sigma, new_rolling_stick, new_rolling_sigma),
        go=jnp.where(completes, go_next, c.go) & ~end.failed,
        fresh=jnp.where(completes, jnp.ones(2, bool), c.fresh & flips_at_once & ~jnp.array([slides, rolls])),
        points=points,
        jacs=jacs,
        fired=fired,
        steps=c.steps + end.steps,
        at_max=at_max,
        attracted=attracted,
        exhausted=c.exhausted | end.failed,
        segments=c.segments + 1,
        transitions=c.transitions + flips.astype(jnp.int32),
        times=times,
        times_jac=times_jac,
    )


def _run(problem: ScaledOblique, options, dtype, names: tuple):
    """The segments; returns (normal `PhaseEnds`, their Jacobian (4, 5, k), the final carry)."""
    k = len(names)
    p = jnp.stack([jnp.asarray(_parameter(problem, n), dtype) for n in names]) if k else jnp.zeros(0, dtype)
    sens = _Sensitivities(problem, names, p)
    bound = capture_bound(problem.normal, options, dtype)
    slack = attraction_slack(options, dtype)
    s_max = 2 * jnp.asarray(options.max_scaled_time, dtype) + 16

    ctx = _Context(sens, bound, slack, s_max, problem.rescaled, options, dtype)
    stick, sigma, rolling_stick, rolling_sigma = problem.start()
    size = problem.size
    # The state at touch and its sensitivities (the rolling history may start from the
    # parameters: `ScaledOblique.initial_state`).
    zero = jnp.zeros((size, k), dtype)
    start, T0 = sens.reset(lambda y, pr: pr.initial_state(dtype), jnp.zeros(size, dtype), zero)
    false = jnp.array(False)
    init = _Carry(
        s=jnp.zeros((), dtype),
        y=start,
        T=T0,
        ds=jnp.zeros(k, dtype),
        mode=Mode(
            jnp.zeros((), jnp.int32),
            stick,
            jnp.asarray(sigma, dtype),
            rolling_stick,
            jnp.asarray(rolling_sigma, dtype),
        ),
        go=jnp.array(True),
        fresh=jnp.zeros(2, bool),
        points=jnp.tile(start, (4, 1)),
        jacs=jnp.zeros((4, size, k), dtype),
        fired=jnp.zeros(4, bool),
        steps=jnp.zeros((), jnp.int32),
        at_max=false,
        attracted=false,
        exhausted=false,
        segments=jnp.zeros((), jnp.int32),
        transitions=jnp.zeros((), jnp.int32),
        times=jnp.zeros(2, dtype),
        times_jac=jnp.zeros((2, k), dtype),
    )
    out = jax.lax.while_loop(
        lambda c: (c.mode.phase < 4) & (c.segments < MAX_SEGMENTS),
        lambda c: _segment(ctx, c),
        _batched_like(init, problem),
    )
    exhausted = out.exhausted | (out.mode.phase < 4)
    ends = PhaseEnds(out.points[:, :3], out.fired, out.at_max, out.attracted, exhausted, out.steps)
    return ends, out


def _batched_like(tree, problem):
    """`tree` (a loop's initial carry) with every leaf made to depend on every array of `problem`
    (by adding a zero computed from them). Under `vmap` each leaf is then batched from the start,
    so that the loop's batching rule batches its body once, and not again for each leaf that
    becomes batched in it (each pass batching the diffrax loops inside anew): a solve traced under
    `vmap` traces in less time. The values are unchanged."""
    leaves = [jnp.asarray(x) for x in jax.tree.leaves(eqx.filter(problem, eqx.is_array))]
    zero = sum((jnp.where(x == x, 0, 0).sum() for x in leaves), jnp.zeros((), jnp.int32))

    def add(x):
        return x | (zero != 0) if x.dtype == bool else x + zero.astype(x.dtype)

    return jax.tree.map(add, tree)


def _parameter(problem: ScaledOblique, name):
    return getattr(problem.normal, name) if name in NORMAL_PARAMETERS else getattr(problem, name)


def _solve_plain(problem, options, dtype):
    ends, out = _run(problem, options, dtype, ())
    _, atol, _ = options.tolerances(dtype)
    return _assemble(problem, ends, out.points, out.times, out.transitions, atol)


def _assemble(problem, ends, points, times, transitions, atol):
    normal = normal_outcome(problem.normal, ends, points[:, :3], atol)
    attracted = ends.fired[2] & ends.attracted
    end = jnp.where(attracted, points[3], points[2])
    rebound = lambda x: jnp.where(normal.outcome == Outcome.SEPARATED, x, jnp.nan)  # noqa: E731
    return ScaledObliqueCollision(
        normal=normal,
        impulse=rebound(end[4]),
        rolling_impulse=rebound(end[6] if problem.rolling else jnp.zeros_like(end[4])),
        slip_end=rebound(problem.slip_velocity(end)),
        stick_time=rebound(times[0]),
        slip_time=rebound(times[1]),
        transitions=transitions,
    )


@eqx.filter_custom_jvp
def _solve(problem, options, dtype):
    return _solve_plain(problem, options, dtype)


@_solve.def_jvp
def _solve_jvp(primals, tangents, dtype):
    problem, options = primals
    t_problem = tangents[0]
    names = tuple(
        n
        for n in PARAMETERS
        if t_problem is not None
        and _tangent_of(t_problem, n) is not None
        and _parameter(problem, n) is not None
    )
    _, atol, _ = options.tolerances(dtype)
    if not names:
        return _solve_plain(problem, options, dtype), None
    cut = jax.tree.map(lambda x: jax.lax.stop_gradient(x) if eqx.is_array(x) else x, problem)
    ends, out = _run(cut, options, dtype, names)
    p_dot = jnp.stack([jnp.asarray(_tangent_of(t_problem, n), dtype) for n in names])
    p = jnp.stack([jnp.asarray(_parameter(problem, n), dtype) for n in names])
    p_dot = p_dot * first_order_only(jnp.ones_like(p) + 0.0 * p)
    unmasked = eqx.tree_at(lambda e: e.exhausted, ends, jnp.zeros_like(ends.exhausted))

    def outcome(points, times, p):
        rebuilt = problem.with_parameters(**{n: p[i] for i, n in enumerate(names)})
        return _assemble(rebuilt, unmasked, points, times, out.transitions, atol)

    _, t_out = jax.jvp(outcome, (out.points, out.times, p), (out.jacs @ p_dot, out.times_jac @ p_dot, p_dot))
    value = _assemble(problem, ends, out.points, out.times, out.transitions, atol)
    failed = jnp.where(ends.exhausted | ~jnp.all(jnp.isfinite(out.jacs)), jnp.nan, 1.0)
    t_out = eqx.tree_at(
        lambda o: (o.normal.separated, o.normal.outcome, o.normal.num_steps, o.transitions),
        t_out,
        (None, None, None, None),
        is_leaf=lambda x: x is None,
    )
    return value, jax.tree.map(lambda t: t * failed, t_out)


def _tangent_of(t_problem, name):
    if name in NORMAL_PARAMETERS:
        return getattr(t_problem.normal, name, None) if t_problem.normal is not None else None
    return getattr(t_problem, name, None)


def solve_oblique(problem: ScaledOblique, options: SolverOptions, dtype) -> ScaledObliqueCollision:
    """Solve one dimensionless oblique collision, differentiably in its parameters."""
    return _solve(problem, options, dtype=dtype)
