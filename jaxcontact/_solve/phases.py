"""The dimensionless solve: one normal collision as a diffrax ODE with smooth ends and a smooth
turn, ended by events, and its exact derivatives by forward sensitivities.

With D = (m*·v0²/K)^(1/(1+α)) and T = D/v0, the overlap ξ = δ/D and its rate u = ξ' = v/v0 obey
(docs/equations.md, "Scaling")

    ξ'' = -f(ξ, u),   f = max(ξ,0)^α + Λ·max(ξ,0)^β·sign(u)|u|^γ,   ξ(0) = 0, u(0) = 1,
    Λ = C·D^(1+β)·v0^(γ-2)/m*.

**Smooth ends.** With β < 1 (Kuwabara-Kono's δ^(1/2), Tsuji's δ^(1/4)) the field is not smooth at
ξ = 0: the tangent equation's coefficient β·ξ^(β-1) is singular at first touch and at separation.
So the overlap is carried as w = ξ^(1/q), with q (`ends_power`) chosen so that every power of ξ is
a polynomial in w: q = 4 for Tsuji (β = 1/4), 2 for Hertz, Kuwabara-Kono, Lee-Herrmann and the
non-Newtonian dashpot, 1 for the linear spring-dashpot, and 4 for a `PowerLaw` whose exponents are
arrays (exact for every exponent of the named models; for others it reduces the singularity of
ξ^β to that of w^(4β)).

**A smooth turn.** With γ < 1 (a shear-thinning dashpot) the field is not smooth at maximum
compression, u = 0: the tangent equation's coefficient Λ·ξ^β·γ|u|^(γ-1) diverges there, and a solve
that controls its sensitivities collapses its step size and runs out of steps (issue 22: e = 0 and a
zero Jacobian were returned for n < 0.45). So the rate is carried as z, u = sign(z)·|z|^p, with p
(`rate_power`) an odd whole number that makes p·γ ≥ 2: u and du/dz are polynomials in z, and the
damping sign(z)|z|^(p·γ) and its derivative in γ have bounded, continuous second derivatives (p = 1,
z = u, for the named models' γ = 1 and for γ ≥ 2).

**The independent variable.** In w the motion is singular where dξ/dw = a = q·w^(q-1) vanishes,
and in z where du/dz = P = p·|z|^(p-1) does, so the independent variable is s, the arc length in
(t, w, z) (in (t, w) when p = 1):

    (dt, dw, dz)/ds = (a·P, u·P, -f·a)/ρ,   ρ the norm of that vector.

Near the ends s is w itself, near the turn z, elsewhere about t; the field is smooth everywhere,
separation is an ordinary crossing of w = 0 (the integer powers extend smoothly past it, where the
last step overshoots), and an over-damped overlap that creeps towards 0 slows down in t, not in
s, and runs into the time budget, which is kept on t (by the capture bound of phase 3; s ≥ t only
bounds the range of s).

**Phases.** Four phases of one compiled `diffeqsolve` run in a `lax.fori_loop` (the phase index is
not batched, so `lax.switch` evaluates only its own condition), each ended by a `diffrax.Event`
located by `SafeSecant`: 0. to the first peak of the repulsive force, or to maximum overlap if that
comes first; 1. on to maximum overlap, z = 0; 2. on to the force turning attractive, or to
separation; 3. through the attractive phase to separation. No phase integrates across the turn.

**Step control and outcomes.** The controller measures the error of (t, w, z), with z's weighted by
p (so that the tolerance applies to u = z^p where |u| ≈ 1). A phase that runs out of `max_steps`,
or ends non-finite, has not kept its tolerance: the collision's outcome is then
[`Outcome.EXHAUSTED`][jaxcontact.Outcome] and every float field NaN, never a number.

**Derivatives.** [`solve_scaled`][jaxcontact.solve_scaled] has a `jax.custom_jvp`. Its rule runs the
same phases with the forward sensitivities S = ∂y/∂p in the state (p: Λ, and the exponents that
carry a tangent), S' = f_y·S + f_p, and takes at each event the event-time sensitivity
ds*/dp = -(g_y·S + g_p)/(g_s + g_y·f). S is carried, not controlled: with the field smooth at the
ends and at the turn, the plain solve's steps serve it, so that the augmented solve takes exactly
those steps and returns the same values (and the same outcome) as the plain one. It returns the
Jacobian of every phase end; the output tangent is that Jacobian times the input tangent, a linear
map that JAX transposes for reverse mode. So `jax.jvp`, `jax.jacfwd`, `jax.vjp` and `jax.grad` all
work and agree, with no adjoint to choose, and the traced graph is one augmented solve instead of
the JVPs of diffrax's loops and root finders. Second derivatives raise `NotImplementedError`.
"""

import dataclasses

import equinox as eqx
import jax
from jax.extend.core import Primitive
from jax.interpreters import ad, batching, mlir
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from .capture import CaptureBound
from .options import SolverOptions
from .outcome import Outcome
from .problem import Scaled, ScaledCollision
from .segment import error_norm, integrate_segment

PARAMETERS = ("lam", "alpha", "beta", "gamma")


class PhaseEnds(eqx.Module):
    """The states (t, w, z) that make a collision's outcome, and what happened.

    `points` holds, in order, the end of each phase: the first force peak (or maximum overlap, if
    earlier), maximum overlap, the force turning attractive (or separation), and separation after
    attraction; a phase that did not run holds the state where the solve stopped. `exhausted`:
    a phase ran out of steps or ended non-finite (the points are then meaningless).
    """

    points: Float[Array, "4 3"]
    fired: Bool[Array, "4"]
    at_max: Bool[Array, ""]
    attracted: Bool[Array, ""]
    exhausted: Bool[Array, ""]
    steps: Int[Array, ""]


def phase_conditions(problem, phase, slack):
    """The two event conditions of `phase` (a condition that does not apply is held at 1):
    0: the force peak, maximum overlap; 1: -, maximum overlap; 2: the force turning attractive,
    separation; 3: -, separation."""
    # diffrax pairs each condition with a Python 0.0 in a `lax.cond`, so the conditions must have
    # JAX's default float dtype: float64 under x64 even when the solve runs in float32.
    default = jnp.result_type(float)
    first = [
        lambda y: problem.force_rate(y[1], y[2]),
        lambda y: jnp.ones_like(y[2]),
        lambda y: problem.attraction_margin(y[1], y[2], slack),
        lambda y: jnp.ones_like(y[2]),
    ]

    def one(s, y):
        return jax.lax.switch(phase, first, y).astype(default)

    def two(s, y):
        return jnp.where(phase <= 1, y[2], y[1]).astype(default)

    return one, two


def attraction_slack(options, dtype):
    """The slack of the attraction condition (`Scaled.attraction_margin`): atol, in v0."""
    _, atol, _ = options.tolerances(dtype)
    return jnp.asarray(atol, dtype)


def capture_bound(problem: Scaled, options, dtype) -> CaptureBound:
    """The test of a certain capture on the way out, with the time budget `max_scaled_time` and
    the floor of resolved rebound speeds, 100·atol."""
    _, atol, _ = options.tolerances(dtype)
    return CaptureBound(problem, jnp.asarray(options.max_scaled_time, dtype), 100 * atol)


def _certain_capture(bound: CaptureBound, phase, y):
    """Whether the collision is certainly captured at the state y, in phase 3 (through the
    attraction; phase 2 always ends where the force turns attractive, see `normal_outcome`). Never
    differentiated."""
    return jax.lax.cond(phase >= 3, lambda: bound(y[0], y[1], y[2]), lambda: jnp.array(False))


def capture_condition(bound: CaptureBound, phase, dtype):
    """`_certain_capture` as the phases' third event condition, checked at every step (an over-damped
    rebound creeps back through the attractive phase 3): a boolean where the solve's dtype is the
    default float dtype, else -1 (captured) or 1. (diffrax pairs a boolean condition with a value
    of the solve's dtype, and a float one with the default float dtype; a boolean one needs no
    root find.)"""
    default = jnp.result_type(float)

    def three(s, y):
        certain = _certain_capture(bound, phase, y)
        return certain if dtype == default else jnp.where(certain, -1.0, 1.0).astype(default)

    return three


def _no_second_derivative(primals, tangents):
    raise NotImplementedError(
        "second derivatives of collide are not supported: its derivative rule integrates first-order "
        "sensitivities only"
    )


# The identity, as a primitive whose derivative raises. (A `jax.custom_jvp` would not do: inside
# `lax.map`, JAX's partial evaluation inlines a custom_jvp function whose inputs are known, and its
# rule is lost, so a second derivative would silently come out as zero.)
_first_order_only_p = Primitive("jaxcontact_first_order_only")
_first_order_only_p.def_impl(lambda x: x)
_first_order_only_p.def_abstract_eval(lambda x: x)
mlir.register_lowering(_first_order_only_p, lambda ctx, x: [x])


def first_order_only(x):
    """`x`, raising a clear error if it is differentiated (inside the derivative rule, that is a
    second derivative of the solve)."""
    return _first_order_only_p.bind(x)


batching.primitive_batchers[_first_order_only_p] = lambda args, dims: (first_order_only(*args), dims[0])
ad.primitive_jvps[_first_order_only_p] = _no_second_derivative


class _Sensitivities(eqx.Module):
    """The forward sensitivities S = ∂(t, w, u)/∂p of a solve, p the parameters `names` of
    `problem` (stacked in `p`)."""

    problem: Scaled
    names: tuple = eqx.field(static=True)
    p: Array

    def rebuild(self, p) -> Scaled:
        return dataclasses.replace(self.problem, **{n: p[i] for i, n in enumerate(self.names)})

    def vector_field(self, s, state, args):
        """d(y, S)/ds: the field, and S' = f_y·S + f_p, one column per parameter."""
        y, S = state
        fn = lambda yy, pp: self.rebuild(pp).field(s, yy)  # noqa: E731
        tangent = lambda Sj, ej: jax.jvp(fn, (y, self.p), (Sj, ej))[1]  # noqa: E731
        return fn(y, self.p), jax.vmap(tangent, in_axes=(1, 0), out_axes=1)(S, jnp.eye(len(self.names)))

    def at_event(self, conditions, which, s, y, S):
        """The total derivative of the state at an event, S + f·ds*/dp, with the event time's
        sensitivity ds*/dp = -(g_y·S + g_p)/(g_s + g_y·f) of the condition g that `which` marks
        (none marked: no event, ds*/dp = 0)."""
        f = self.problem.field(s, y)
        zero = jnp.zeros_like(s)
        num, den = 0.0, 0.0
        for i, marked in enumerate(which):
            g = lambda s, y, p, i=i: conditions(self.rebuild(p))[i](s, y)  # noqa: E731
            linear = lambda *t, g=g: jax.jvp(g, (s, y, self.p), t)[1]  # noqa: E731
            across = jax.vmap(lambda Sj, ej, linear=linear: linear(zero, Sj, ej), in_axes=(1, 0))(
                S, jnp.eye(len(self.names))
            )
            num = num + jnp.where(marked, across, 0.0)
            den = den + jnp.where(marked, linear(jnp.ones_like(s), f, jnp.zeros_like(self.p)), 0.0)
        hit = jnp.any(which)
        ds = jnp.where(hit, -num / jnp.where(hit & (den != 0), den, 1.0), 0.0)
        return S + jnp.outer(f, ds)


class _PhaseEnd(eqx.Module):
    """Where one phase's solve stopped: the independent variable, the state and sensitivities, the
    event mask of its two conditions (a stop because the collision is certainly captured fires
    neither), its accepted steps, and whether it failed (ran out of steps, or ended non-finite)."""

    s: Float[Array, ""]
    y: Float[Array, "3"]
    S: Float[Array, "3 k"]
    mask: Bool[Array, "2"]
    steps: Int[Array, ""]
    failed: Bool[Array, ""]


def _integrate(sens: _Sensitivities, bound, phase, s, y, S, go, options, dtype) -> _PhaseEnd:
    """Run `phase` from (s, y, S) to its event, to a certain capture (`bound`) or to the time
    budget (nothing when `go` is False): one `diffeqsolve`, with the sensitivities when `sens`
    has parameters."""
    problem, k = sens.problem, len(sens.names)
    conditions = phase_conditions(problem, phase, attraction_slack(options, dtype)) + (
        capture_condition(bound, phase, dtype),
    )
    if k:
        field, y0 = sens.vector_field, (y, S)
        wrap = lambda g: lambda t, y, args, **kw: g(t, y[0])  # noqa: E731
    else:
        field, y0 = (lambda s, y, args: problem.field(s, y)), y
        wrap = lambda g: lambda t, y, args, **kw: g(t, y)  # noqa: E731
    # The time budget is kept on t, by the capture bound of phase 3 (at t past it a collision is
    # certainly captured); s ≥ t exceeds t by at most the path's length in (w, z), a few units, so
    # the range of s only has to hold that. (Ending at s = budget, as before issue 32, ended a
    # rebound that returns at 999 T of a 1000 T budget as captured.)
    s_max = 2 * jnp.asarray(options.max_scaled_time, dtype) + 16
    weight = jnp.stack([jnp.ones_like(problem.p), jnp.ones_like(problem.p), jnp.asarray(problem.p)])
    end = integrate_segment(
        field, y0, [wrap(g) for g in conditions], s, s_max, go, options, dtype, error_norm(weight, bool(k))
    )
    return _PhaseEnd(
        s=end.s,
        y=end.y,
        S=end.sensitivities(S),
        mask=end.mask[:2],
        steps=end.steps,
        failed=end.failed,
    )


def _run(problem: Scaled, options, dtype, names: tuple):
    """The four phases. With `names` (parameters of `problem`), the sensitivities with respect to
    them too. Returns (`PhaseEnds`, the Jacobian of its points, (4, 3, k))."""
    k = len(names)
    p = jnp.stack([jnp.asarray(getattr(problem, n), dtype) for n in names]) if k else jnp.zeros(0, dtype)
    sens = _Sensitivities(problem, names, p)
    bound = capture_bound(problem, options, dtype)

    def phase_solve(phase, carry):
        s, y, S, go, points, jacs, fired, steps, at_max, attracted, exhausted = carry
        # A phase on the way out that starts certainly captured does not run. Where the capture
        # condition is a boolean (the solve in the default float dtype, `capture_condition`), diffrax
        # sees it true at the start and takes no step; the float one of other dtypes could not
        # cross there, so it is tested here (one more trace of the bound: not in float64).
        if dtype != jnp.result_type(float):
            go = go & ~_certain_capture(bound, phase, y)
        # The force turns attractive at once where the rebound speed at which it would vanish is
        # below the solve's resolution (the slack): phase 2 then ends where it starts.
        slack = attraction_slack(options, dtype)
        turns_at_once = go & (phase == 2) & (problem.attraction_margin(y[1], y[2], slack) <= 0)
        # Phase 3 separates where it starts where the turn was located at or past separation (a
        # nearly elastic rebound turns attractive within the root finder's tolerance of δ = 0:
        # in float32, the downcrossing of w = 0 it would wait for had already happened, and it
        # ran to the time budget, captured, with e = 0).
        separates_at_once = go & (phase == 3) & (y[1] <= 0)
        at_once = turns_at_once | separates_at_once
        end = _integrate(sens, bound, phase, s, y, S, go & ~at_once, options, dtype)
        mask = jnp.where(
            turns_at_once,
            jnp.array([True, False]),
            jnp.where(separates_at_once, jnp.array([False, True]), end.mask),
        )
        hit = jnp.any(mask)
        # (The force peak and maximum overlap can fall in one step, where the peak, listed first,
        # takes the event: the rate at the end says if it was both.)
        both = (phase == 0) & (end.y[2] <= 0)
        if k:
            # A force peak that falls on maximum overlap is differentiated as maximum overlap
            # (where the overlap does not move with the event's time; the peak's force does not
            # either, being a peak).
            which = jnp.where(both, jnp.array([False, True]), mask) & hit & ~at_once
            conditions = lambda problem: phase_conditions(problem, phase, slack)  # noqa: E731
            jac = sens.at_event(conditions, which, end.s, end.y, end.S)
            # (A phase that does not run records the state it was handed, and its derivative.)
            jacs = jacs.at[phase].set(jnp.where(go, jac, jacs[jnp.maximum(phase - 1, 0)]))
        # Whether the next phase runs.
        skip_next = (phase == 0) & (mask[1] | both)
        attracted = jnp.where(phase == 2, mask[0], attracted)
        go_next = jnp.select(
            [phase == 0, phase == 1, phase == 2], [hit & ~skip_next, hit | at_max, mask[0]], False
        )
        at_max = jnp.where(phase == 0, hit & skip_next, at_max)
        y_rec = jnp.where(go, end.y, y)
        return (
            jnp.where(go, end.s, s),
            y_rec,
            jnp.where(go, end.S, S),
            go_next & ~end.failed,
            points.at[phase].set(y_rec),
            jacs,
            fired.at[phase].set(hit),
            steps + end.steps,
            at_max,
            attracted,
            exhausted | end.failed,
        )

    start = jnp.array([0.0, 0.0, 1.0], dtype)
    false = jnp.array(False)
    init = (
        jnp.zeros((), dtype),
        start,
        jnp.zeros((3, k), dtype),
        jnp.array(True),
        jnp.tile(start, (4, 1)),
        jnp.zeros((4, 3, k), dtype),
        jnp.zeros(4, bool),
        jnp.zeros((), jnp.int32),
        false,
        false,
        false,
    )
    out = jax.lax.fori_loop(0, 4, phase_solve, init)
    _, _, _, _, points, jacs, fired, steps, at_max, attracted, exhausted = out
    ends = PhaseEnds(points, fired, at_max, attracted, exhausted, steps)
    return ends, jacs


def _turn_uncertainty(problem: Scaled, y, slack):
    """How far the slack moves the time of the turn to attraction at the state y (phase 2's end):
    the margin's change with the slack over its rate of change in time. Never differentiated."""
    y = jax.lax.stop_gradient(y)
    _, w, z = y
    margin = lambda w, z, slack: problem.attraction_margin(w, z, slack)  # noqa: E731
    direction = problem.field(None, y)
    _, rate = jax.jvp(margin, (w, z, slack), (direction[1], direction[2], jnp.zeros_like(slack)))
    _, shift = jax.jvp(margin, (w, z, slack), (jnp.zeros_like(w), jnp.zeros_like(z), jnp.ones_like(slack)))
    dt_ds = direction[0]
    return jnp.abs(shift * slack / jnp.where(rate == 0, 1e-300, rate)) * dt_ds


def normal_outcome(problem: Scaled, ends: PhaseEnds, points, atol) -> ScaledCollision:
    """The dimensionless outcome from the phase ends of a collision (differentiable in `points`
    and in the problem's parameters). Every float field is NaN where a phase was exhausted.

    The repulsive phase ends where the force first turns attractive (or at separation): phase 2
    always ends at its event, at any damping, since on the way out the rebound speed grows
    while the force is repulsive and the force vanishes on a creep curve that falls to 0 with
    the overlap. So the fields of the repulsive phase (the no-attraction restitution, the
    repulsive time and impulse) and of the compression are answers for a captured collision too;
    a captured one ends at rest (it never returns to δ = 0 within the time budget, or creeps back
    slower than the solve resolves), so its attractive impulse is what stops its rebound, its
    restitution 0 and its contact time NaN (it has none)."""
    fired = ends.fired
    compressed = fired[1] | ends.at_max
    y0, y1, y2, y3 = points
    released = fired[2] & compressed  # the repulsive phase ended, at its event
    attracted = released & ends.attracted
    t_end = jnp.where(attracted, y3[0], y2[0])
    # The models only dissipate (the dashpot force opposes the motion), so at separation and at
    # the turn to attraction -1 ≤ u ≤ 0 holds exactly; the clip keeps the integration error
    # (about 1e-8 at the defaults) from taking a nearly elastic restitution above 1, or a barely
    # separating one below 0.
    u_end = jnp.clip(problem.rate(jnp.where(attracted, y3[2], y2[2]))[0], -1.0, 0.0)
    # A crossing at a speed below the solve's resolution is the numerical end of an overlap that
    # creeps towards 0 (over-damped), not a rebound.
    resolved = -u_end > 100 * atol
    separated = ((released & ~attracted) | (attracted & fired[3])) & resolved & ~ends.exhausted
    e = jnp.where(separated, -u_end, 0.0)
    # Where the force turned attractive, the time of the turn is known to about the slack's shift
    # of it (`Scaled.attraction_margin`); where that exceeds 1e-6 of the repulsive time (a heavily
    # damped rebound creeping along the curve where the force vanishes, whose speed barely
    # changes there), the repulsive time is not resolved: NaN. (Its speed there is.)
    turned = released & ends.attracted
    resolved_turn = ~turned | (_turn_uncertainty(problem, y2, atol) <= 1e-6 * y2[0])
    # The rebound speed where the repulsive phase ended.
    # (0 - x, not -x: a rebound that turns attractive at once is 0, not -0.)
    e_rep = 0.0 - jnp.clip(problem.rate(y2[2])[0], -1.0, 0.0)
    forces = jnp.stack([problem.force(y[1], y[2]) for y in (jnp.array([0.0, 0.0, 1.0]), y0, y1)])
    # The largest, chosen by its index, so that its derivative is the chosen one's. (`jnp.max`'s
    # derivative finds the chosen entry by equality with the maximum; XLA computes the two in
    # different loops, and under `vmap` a last bit between them made a zero derivative.)
    max_force = forces[jnp.argmax(jax.lax.stop_gradient(forces))]
    nan = lambda x: jnp.where(ends.exhausted, jnp.nan, x)  # noqa: E731
    # (Not reached only where the repulsive phase outlasted the time budget.)
    repulsive = lambda x: nan(jnp.where(released, x, jnp.nan))  # noqa: E731
    outcome = jnp.where(
        ends.exhausted, Outcome.EXHAUSTED, jnp.where(separated, Outcome.SEPARATED, Outcome.CAPTURED)
    )
    return ScaledCollision(
        restitution=nan(e),
        restitution_no_attraction=repulsive(e_rep),
        contact_time=nan(jnp.where(separated, t_end, jnp.nan)),
        repulsive_time=repulsive(jnp.where(resolved_turn, y2[0], jnp.nan)),
        max_overlap=nan(problem.overlap(y1[1])),
        max_force=nan(max_force),
        impulse_repulsive=repulsive(1.0 + e_rep),
        # ≥ 0 exactly (the attraction slows the rebound); the clip keeps the integration error of a
        # creeping, barely attracted overlap from making it slightly negative.
        impulse_attractive=repulsive(jnp.maximum(e_rep - e, 0.0)),
        separated=separated,
        outcome=outcome.astype(jnp.int32),
        num_steps=ends.steps,
    )


@eqx.filter_custom_jvp
def _solve(problem, options, dtype):
    ends, _ = _run(problem, options, dtype, ())
    _, atol, _ = options.tolerances(dtype)
    return normal_outcome(problem, ends, ends.points, atol)


@_solve.def_jvp
def _solve_jvp(primals, tangents, dtype):
    problem, options = primals
    t_problem = tangents[0]
    names = tuple(n for n in PARAMETERS if t_problem is not None and getattr(t_problem, n, None) is not None)
    _, atol, _ = options.tolerances(dtype)
    if not names:
        ends, _ = _run(problem, options, dtype, ())
        return normal_outcome(problem, ends, ends.points, atol), None
    # The solve is not differentiated again (its inputs are cut from any outer derivative), and an
    # outer derivative reaches `first_order_only` through the tangent instead, and raises.
    cut = jax.tree.map(lambda x: jax.lax.stop_gradient(x) if eqx.is_array(x) else x, problem)
    ends, jacs = _run(cut, options, dtype, names)
    p_dot = jnp.stack([jnp.asarray(getattr(t_problem, n), dtype) for n in names])
    p = jnp.stack([jnp.asarray(getattr(problem, n), dtype) for n in names])
    p_dot = p_dot * first_order_only(jnp.ones_like(p) + 0.0 * p)

    # The tangents come from the outcome of the ends taken as not exhausted: the `where` that
    # masks an exhausted solve's values would, transposed in reverse mode, drop the NaN factor
    # below.
    unmasked = dataclasses.replace(ends, exhausted=jnp.zeros_like(ends.exhausted))

    def outcome(points, p):
        rebuilt = dataclasses.replace(problem, **{n: p[i] for i, n in enumerate(names)})
        return normal_outcome(rebuilt, unmasked, points, atol)

    _, t_out = jax.jvp(outcome, (ends.points, p), (jacs @ p_dot, p_dot))
    out = normal_outcome(problem, ends, ends.points, atol)
    # No derivative where a solve failed, or where the sensitivities overflowed.
    # (A factor, not a `where`, so that reverse mode, which transposes this linear map, gives NaN
    # too.)
    failed = jnp.where(ends.exhausted | ~jnp.all(jnp.isfinite(jacs)), jnp.nan, 1.0)
    t_out = dataclasses.replace(t_out, separated=None, outcome=None, num_steps=None)
    return out, jax.tree.map(lambda t: t * failed, t_out)


def solve_scaled(problem: Scaled, options: SolverOptions, dtype) -> ScaledCollision:
    """Solve one dimensionless collision (see the module docstring), differentiably in the
    problem's Λ and exponents by exact forward sensitivities.

    **Arguments:**

    - `problem`: the [`Scaled`][jaxcontact.Scaled] problem (dimensionless).
    - `options`: [`SolverOptions`][jaxcontact.SolverOptions] with traced tolerances (`.traced`).
    - `dtype`: the floating dtype of the computation.

    **Returns:**

    A [`ScaledCollision`][jaxcontact.ScaledCollision] (times in T, overlap in D, force in
    m*·v0²/D, impulses in m*·v0).
    """
    return _solve(problem, options, dtype=dtype)
