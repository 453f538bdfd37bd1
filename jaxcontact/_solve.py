"""The dimensionless solve: one normal collision as a chain of diffrax solves with smooth ends, and
its exact derivatives by forward sensitivities.

With D = (m*·v0²/K)^(1/(1+α)) and T = D/v0, the overlap ξ = δ/D and its rate u = ξ' = v/v0 obey
(docs: "Scaling")

    ξ'' = -f(ξ, u),   f = max(ξ,0)^α + Λ·max(ξ,0)^β·sign(u)|u|^γ,   ξ(0) = 0, u(0) = 1,
    Λ = C·D^(1+β)·v0^(γ-2)/m*.

**Smooth ends.** With β < 1 (Kuwabara-Kono's δ^(1/2), Tsuji's δ^(1/4)) or α < 2 the field is not
smooth at ξ = 0: the tangent equation's coefficient β·ξ^(β-1) is singular at first touch and at
separation. A step-size controller that sees only the state does not control the tangent's error
there, and derivatives through such a solve are off by up to 2% (measured at commit a8dbf20,
not shrinking with rtol). So neither end is integrated in time. Near each end (ξ < `XI_SWITCH` =
0.05) the independent variable is w = ξ^(1/q), with ξ = w^q:

    dt/dw = q·w^(q-1)/u,   du/dw = -f(w^q, u)·dt/dw,

where q (see `ends_power`) makes every power of ξ a polynomial in w: q = 4 for Tsuji (β = 1/4),
2 for Hertz, Kuwabara-Kono, Lee-Herrmann and the non-Newtonian dashpot, 1 for the linear
spring-dashpot, and 4 for a `PowerLaw` whose exponents are arrays (exact for every exponent of the
named models; for others it reduces the singularity of ξ^β to w^(4β)). Separation is then the
known endpoint w = 0, not an event. A w-segment hands over to time when the rate gets small
relative to the force (`q·|f|·ξ > u²` on the way in, or not yet `u² ≥ 2q·|f|·ξ` on the way out),
whichever comes first with ξ = 0.05: so a collision damped enough to turn before ξ = 0.05 turns in
time, and an over-damped overlap that creeps towards 0 stays in time and is flagged (its crossing
speed is below the resolution), or, in a w-segment, is stopped when |u| falls below it.

**The turn.** Maximum compression, u = 0, where |u|^γ with γ < 1 is not smooth, is a segment
boundary: no segment integrates across it.

**Segments.** Eight segments of one compiled `diffeqsolve` run in a `lax.fori_loop` (the segment
index is not batched, so `lax.switch` evaluates only its own field and conditions), each ended by a
`diffrax.Event` located by `SafeNewton`, or by its endpoint; a segment that does not apply
integrates nothing. In order: the entry in w (0: to the first force peak or the hand-over; 1: on to
the hand-over), in time to maximum overlap (2: to the first force peak or maximum overlap; 3: on to
maximum overlap), in time on the way out (4: to the force turning attractive or the hand-over;
5: after attraction, to the hand-over, or to separation in time), and the exit in w (6: to the
force turning attractive, or to w = 0; 7: after attraction, to w = 0).

**Derivatives.** [`solve_scaled`][jaxcontact.solve_scaled] has a `jax.custom_jvp`. Its rule runs the
same segments with the forward sensitivities S = ∂y/∂p in the state (p: Λ, and the exponents that
carry a tangent), S' = f_y·S + f_p, in the step-size controller's norm, and applies at each event
the event-time sensitivity ds*/dp = -(g_y·S + g_p)/(g_s + g_y·f). It returns the Jacobian of
every segment end; the output tangent is that Jacobian times the input tangent, a linear map that
JAX transposes for reverse mode. So `jax.jvp`, `jax.jacfwd`, `jax.vjp` and `jax.grad` all work and
agree, with no adjoint to choose, and the traced graph is one augmented solve instead of the JVPs of
diffrax's loops and root finders. Second derivatives raise an error.
"""

import dataclasses
import warnings

import diffrax
import equinox as eqx
import jax
from jax.extend.core import Primitive
from jax.interpreters import ad, batching, mlir
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from ._models import power, signed_power
from ._root import SafeNewton
from ._validation import check_positive

XI_SWITCH = 0.05  # the overlap ξ = δ/D below which the ends are integrated in w = ξ^(1/q)
ENTRY, TIME, EXIT = 0, 1, 2  # the independent variable of a segment: w, t, -w
SEGMENT_MODES = (ENTRY, ENTRY, TIME, TIME, TIME, TIME, EXIT, EXIT)
PARAMETERS = ("lam", "alpha", "beta", "gamma")


class SolverOptions(eqx.Module):
    """How [`collide`][jaxcontact.collide] integrates. All tolerances refer to the dimensionless
    overlap ξ = δ/D and rate ξ' = v/v0, which are of order 1 during a collision (and, when
    differentiating, to their sensitivities).

    **Fields:**

    - `rtol`, `atol`: the step-size controller's tolerances; `None` picks 1e-8 / 1e-10 in float64
        and 1e-5 / 1e-7 in float32.
    - `solver`: a diffrax Runge-Kutta solver with dense output (default `diffrax.Dopri5()`).
    - `adjoint`: deprecated and ignored. Derivatives are exact forward sensitivities in every mode
        (`jax.grad`, `jax.vjp`, `jax.jacfwd`, `jax.jvp`); passing an adjoint warns.
    - `max_steps`: the step budget of each of the eight segments of a collision.
    - `max_scaled_time`: the time budget in units of T = D/v0 (an elastic Hertz contact lasts
        about 3.2 T).
    """

    rtol: float | None = None
    atol: float | None = None
    solver: diffrax.AbstractSolver = diffrax.Dopri5()
    adjoint: diffrax.AbstractAdjoint | None = None
    max_steps: int = 512
    max_scaled_time: float = 1e3

    def __check_init__(self):
        check_positive("rtol", self.rtol)
        check_positive("atol", self.atol)
        check_positive("max_scaled_time", self.max_scaled_time)
        if isinstance(self.max_steps, bool) or not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise ValueError(f"`max_steps` must be a positive integer, got {self.max_steps!r}")
        if not isinstance(self.solver, diffrax.AbstractSolver):
            raise TypeError(f"`solver` must be a diffrax solver, got {self.solver!r}")
        if self.adjoint is not None:
            if not isinstance(self.adjoint, diffrax.AbstractAdjoint):
                raise TypeError(f"`adjoint` must be a diffrax adjoint, got {self.adjoint!r}")
            warnings.warn(
                "`adjoint` is deprecated and ignored: collide's derivatives are exact forward "
                "sensitivities in every mode (jax.grad, jax.vjp, jax.jacfwd, jax.jvp); drop the argument",
                DeprecationWarning,
                stacklevel=4,
            )

    def tolerances(self, dtype) -> tuple:
        """(rtol, atol, root-finder tolerance) for computations in `dtype`."""
        double = jnp.finfo(dtype).bits == 64
        rtol = self.rtol if self.rtol is not None else (1e-8 if double else 1e-5)
        atol = self.atol if self.atol is not None else (1e-10 if double else 1e-7)
        root = jnp.maximum(jnp.minimum(rtol, atol) * 1e-2, 10 * jnp.finfo(dtype).eps)
        return rtol, atol, root

    def traced(self, dtype) -> "SolverOptions":
        """These options with the tolerances and the time budget as `dtype` arrays (defaults filled
        in), so that a jit-compiled solve does not recompile for new values of them."""
        rtol, atol, _ = self.tolerances(dtype)
        return dataclasses.replace(
            self,
            rtol=jnp.asarray(rtol, dtype),
            atol=jnp.asarray(atol, dtype),
            max_scaled_time=jnp.asarray(self.max_scaled_time, dtype),
            adjoint=None,
        )


def ends_power(alpha, beta) -> int:
    """The q of the end variable w = ξ^(1/q): the smallest of 1, 2, 4 for which q·α and q·β are
    whole numbers (so every power of ξ is a polynomial in w), and 4 for exponents that are arrays
    or that no such q makes whole."""
    if isinstance(alpha, (int, float)) and isinstance(beta, (int, float)):
        for q in (1, 2, 4):
            if float(q * alpha).is_integer() and float(q * beta).is_integer():
                return q
    return 4


class Scaled(eqx.Module):
    """The dimensionless problem: the exponents α, β, γ and the group Λ (all dimensionless)."""

    alpha: ArrayLike
    beta: ArrayLike
    gamma: ArrayLike
    lam: Array

    @property
    def q(self) -> int:
        return ends_power(self.alpha, self.beta)

    def force(self, xi, u):
        """The dimensionless force f = -ξ'' (positive = repulsive)."""
        xi = jnp.maximum(xi, 0.0)
        return power(xi, self.alpha) + self.lam * power(xi, self.beta) * signed_power(u, self.gamma)

    def overlap(self, mode, s, y):
        """ξ: the state's in time, w^q from the independent variable in a w-segment."""
        w = jnp.where(mode == EXIT, -s, s)
        return jnp.where(mode == TIME, y[1], jnp.maximum(w, 0.0) ** self.q)

    def field(self, mode, s, y):
        """d(t, ξ, u)/ds for the segment's independent variable s: t, w or -w.

        (Written with `where`, not `lax.switch`: a conditional in each stage of each step costs
        more on a CPU than computing both forms, which XLA fuses into one loop.)
        """
        q = self.q
        u = y[2]
        time = mode == TIME
        sign = jnp.where(mode == EXIT, -1.0, 1.0)
        w = jnp.maximum(sign * s, 0.0)
        dxi = sign * q * w ** (q - 1)  # dξ/ds in a w-segment
        dt = jnp.where(time, 1.0, dxi / jnp.where(time, 1.0, u))
        xi = jnp.where(time, y[1], w**q)
        return jnp.stack([dt, jnp.where(time, u, dxi), -dt * self.force(xi, u)])

    def force_rate(self, xi, u):
        """df/dt along the flow at (ξ, u), ξ > 0: zero at a peak of the repulsive force."""
        f = lambda y: self.force(y[0], y[1])  # noqa: E731
        _, rate = jax.jvp(f, (jnp.stack([xi, u]),), (jnp.stack([u, -self.force(xi, u)]),))
        return rate

    def entry_force_rate(self, xi, u):
        """df/dt on the way in (u > 0) times ξ^(1-β), which is finite at first touch, where df/dt
        itself is not (for 0 < β < 1); df/dt itself where β = 0. Same sign as df/dt."""
        alpha, beta, gamma = self.alpha, self.beta, self.gamma
        f = self.force(xi, u)
        damping = -gamma * power(u, gamma - 1.0) * f
        plain = alpha * power(xi, alpha - 1.0) * u + self.lam * damping
        regular = alpha * power(xi, alpha - beta) * u + self.lam * (
            beta * power(u, gamma + 1.0) + xi * damping
        )
        if isinstance(beta, (int, float)):
            return regular if beta > 0 else plain
        return jnp.where(beta > 0, regular, plain)

    def attraction_margin(self, xi, u):
        """Positive while the force is repulsive on the way out, zero when it turns attractive.

        With β < α the force -ξ^β·(ξ^(α-β) - Λ|u|^γ) on the way out turns attractive when
        ξ = (Λ|u|^γ)^(1/(α-β)), always before ξ reaches 0 when Λ > 0. Written this way the
        condition is smooth in ξ, where the force itself is steep near separation. Held at 1
        (never firing) when Λ = 0.
        """
        threshold = power(self.lam, 1.0 / (self.alpha - self.beta))
        rebound = jnp.maximum(-u, 0.0)
        margin = xi - threshold * power(rebound, self.gamma / (self.alpha - self.beta))
        return jnp.where(self.lam > 0, margin, 1.0)

    def entry_switch(self, xi, u):
        """u² - q·f·ξ: the entry in w hands over to time when it falls to 0."""
        return u**2 - self.q * self.force(xi, u) * xi

    def exit_switch(self, xi, u):
        """Falls to 0 once ξ ≤ 0.05 with u² ≥ 2q·|f|·ξ, where the exit in w takes over."""
        f = self.force(xi, u)
        return jnp.maximum(xi - XI_SWITCH, (2.0 * self.q * f * xi) ** 2 - u**4)


class ScaledCollision(eqx.Module):
    """The dimensionless outcome of [`solve_scaled`][jaxcontact.solve_scaled]: times in T, the
    overlap in D, the force in m*·v0²/D, impulses in m*·v0 (see [`Collision`][jaxcontact.Collision]
    for the meaning of each field)."""

    restitution: Float[Array, ""]
    restitution_no_attraction: Float[Array, ""]
    contact_time: Float[Array, ""]
    repulsive_time: Float[Array, ""]
    max_overlap: Float[Array, ""]
    max_force: Float[Array, ""]
    impulse_repulsive: Float[Array, ""]
    impulse_attractive: Float[Array, ""]
    separated: Bool[Array, ""]
    num_steps: Int[Array, ""]


class _Ends(eqx.Module):
    """The points (t, ξ, u) that make a collision's outcome, and what happened.

    `points` holds, in order, the first force peak (or maximum overlap, if earlier), maximum
    overlap, the force turning attractive, and separation; `last` is where the solve stopped.
    """

    points: Float[Array, "4 3"]
    last: Float[Array, "3"]
    peak: Bool[Array, ""]
    compressed: Bool[Array, ""]
    attracted: Bool[Array, ""]
    separated: Bool[Array, ""]
    steps: Int[Array, ""]


class _Carry(eqx.Module):
    """What one segment hands the next: the independent variable s and the mode it belongs to, the
    point (t, ξ, u) and, with sensitivities, its total derivative and that of s."""

    s: Array
    mode: Array
    point: Array
    jac: Array  # d(point)/dp, (3, k); k = 0 without sensitivities
    ds: Array  # ds/dp, (k,)
    running: Array  # neither separated nor out of budget
    peak: Array
    compressed: Array
    attracted: Array
    leaving: Array  # handed over (or to hand over) to the exit in w
    more_entry: Array  # the entry's first segment ended at a force peak
    separated: Array
    points: Array  # (4, 3)
    jacs: Array  # (4, 3, k)
    steps: Array


FIRST_KINDS = (0, 1, 2, 1, 3, 4, 5, 1)  # per segment: which of the first conditions applies
SECOND_KINDS = (0, 0, 1, 1, 2, 2, 3, 3)


def _conditions(problem, k, peak, attracted, t_max, u_min):
    """The two event conditions of segment `k` (a condition that does not apply is held at 1).

    The first marks what happens (a force peak, the force turning attractive, separation in
    time); the second ends the segment's variable (a hand-over between w and time, maximum
    overlap, or, in the exit, a creeping overlap or the time budget).
    """
    mode = jnp.asarray(SEGMENT_MODES)[k]
    first = [
        lambda xi, y: problem.entry_force_rate(xi, y[2]),
        lambda xi, y: jnp.ones_like(xi),
        lambda xi, y: jnp.where(peak, 1.0, problem.force_rate(xi, y[2])),
        lambda xi, y: problem.attraction_margin(xi, y[2]),
        lambda xi, y: xi,
        lambda xi, y: jnp.where(attracted, 1.0, problem.attraction_margin(xi, y[2])),
    ]
    second = [
        lambda xi, y: problem.entry_switch(xi, y[2]),
        lambda xi, y: y[2],
        lambda xi, y: problem.exit_switch(xi, y[2]),
        lambda xi, y: jnp.minimum(jnp.abs(y[2]) - u_min, t_max - y[0]),
    ]
    # diffrax pairs each condition with a Python 0.0 in a `lax.cond`, so the conditions must have
    # JAX's default float dtype: float64 under x64 even when the solve runs in float32.
    default = jnp.result_type(float)

    def make(kinds, branches):
        def condition(s, y):
            xi = problem.overlap(mode, s, y)
            return jax.lax.switch(jnp.asarray(kinds)[k], branches, xi, y).astype(default)

        return condition

    return make(FIRST_KINDS, first), make(SECOND_KINDS, second)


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
batching.primitive_batchers[_first_order_only_p] = lambda args, dims: (
    _first_order_only_p.bind(*args),
    dims[0],
)
ad.primitive_jvps[_first_order_only_p] = _no_second_derivative


def _first_order_only(x):
    """`x`, raising a clear error if it is differentiated (inside the derivative rule, that is a
    second derivative of the solve)."""
    return _first_order_only_p.bind(x)


def _run(problem: Scaled, options, dtype, names: tuple):
    """The eight segments. With `names` (parameters of `problem`), the sensitivities with respect
    to them too. Returns (`_Ends`, the Jacobians of its `points` and `last`, each (…, 3, k))."""
    sens = len(names) > 0
    rtol, atol, root_tol = options.tolerances(dtype)
    newton = SafeNewton(rtol=root_tol, atol=root_tol)
    t_max = jnp.asarray(options.max_scaled_time, dtype)
    u_min = 100 * atol  # the slowest rebound the solve resolves
    q = problem.q
    w_end = XI_SWITCH ** (1.0 / q)
    pvec = jnp.stack([jnp.asarray(getattr(problem, n), dtype) for n in names]) if sens else None
    eye = jnp.eye(len(names), dtype=dtype)

    def rebuild(p):
        return dataclasses.replace(problem, **{n: p[i] for i, n in enumerate(names)}) if sens else problem

    def segment(k, c: _Carry) -> _Carry:
        mode = jnp.asarray(SEGMENT_MODES)[k]
        t, xi, u = c.point
        conds = lambda p: _conditions(rebuild(p), k, c.peak, c.attracted, t_max, u_min)  # noqa: E731
        # Whether this segment runs.
        exit_now = problem.exit_switch(xi, u) <= 0
        creeping = jnp.abs(u) <= u_min
        go = jnp.select(
            [k == 0, k == 1, k == 2, k == 3, k == 4, k == 5, k == 6],
            [
                jnp.array(True),
                c.more_entry & (problem.entry_switch(xi, u) > 0) & (c.s < w_end),
                c.running,
                c.running & ~c.compressed,
                c.running & c.compressed,
                c.running & c.attracted & ~c.leaving & ~exit_now,
                c.running & (c.leaving | (c.attracted & exit_now)) & ~creeping,
            ],
            c.running & c.leaving & c.attracted & ~creeping,
        )
        leaving = c.leaving | ((k == 5) & c.running & c.attracted & exit_now)
        stuck = (k >= 6) & c.running & leaving & creeping  # a creeping overlap: not separated
        # Where it starts: s, and (with sensitivities) S = ∂y/∂p at fixed s.
        new_s = jnp.where(mode == TIME, t, -(jnp.maximum(xi, 0.0) ** (1.0 / q)))
        changes = mode != c.mode
        s0 = jnp.where(changes, new_s, c.s)
        s1 = jnp.where(go, jnp.select([mode == ENTRY, mode == TIME], [w_end, t_max], 0.0), s0)

        if sens:
            xi_safe = jnp.where(xi > 0, xi, 1.0)
            ds_new = jnp.where(mode == TIME, c.jac[0], -(xi_safe ** (1.0 / q - 1.0)) / q * c.jac[1])
            ds0 = jnp.where(changes, ds_new, c.ds)
            f0 = problem.field(mode, s0, c.point)
            y0 = (c.point, c.jac - jnp.outer(f0, ds0))

            def vector_field(s, state, args):
                y, S = state
                fn = lambda yy, pp: rebuild(pp).field(mode, s, yy)  # noqa: E731
                tangent = lambda Sj, ej: jax.jvp(fn, (y, pvec), (Sj, ej))[1]  # noqa: E731
                return fn(y, pvec), jax.vmap(tangent, in_axes=(1, 0), out_axes=1)(S, eye)

            wrap = lambda g: lambda t, y, args, **kw: g(t, y[0])  # noqa: E731
        else:
            y0 = c.point

            def vector_field(s, y, args):
                return problem.field(mode, s, y)

            wrap = lambda g: lambda t, y, args, **kw: g(t, y)  # noqa: E731

        events = tuple(wrap(g) for g in conds(pvec))
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(vector_field),
            options.solver,
            s0,
            s1,
            None,
            y0,
            saveat=diffrax.SaveAt(t1=True),
            stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol),
            event=diffrax.Event(events, newton, direction=False),
            max_steps=options.max_steps,
            throw=False,
        )
        s_end = sol.ts[-1]
        state = jax.tree.map(lambda a: a[-1], sol.ys)
        y_end = state[0] if sens else state
        # A segment that ends non-finite (a stiff, over-damped solve whose last, rejected step
        # overflowed) reports its start, with no event: the collision is then flagged as not
        # separated, with finite fields.
        finite = jnp.isfinite(s_end) & jnp.all(jnp.isfinite(y_end))
        mask = jnp.stack(sol.event_mask) & finite & go
        hit = jnp.any(mask)
        reached = go & finite & ~hit & (sol.result == diffrax.RESULTS.successful)
        s_end = jnp.where(finite & go, s_end, s0)
        y_end = jnp.where(finite & go, y_end, c.point)
        y_end = y_end.at[1].set(jnp.where(mode == TIME, y_end[1], problem.overlap(mode, s_end, y_end)))

        if sens:
            S_end = jnp.where(finite & go, state[1], y0[1])
            f_end = problem.field(mode, s_end, y_end)

            def slopes(g):
                """(∂g/∂y·S + ∂g/∂p, ∂g/∂s + ∂g/∂y·f) at the segment's end."""
                primals = (s_end, y_end, pvec)
                linear = lambda *t: jax.jvp(g, primals, t)[1]  # noqa: E731
                zero = jnp.zeros_like(s_end)
                across = jax.vmap(lambda Sj, ej: linear(zero, Sj, ej), in_axes=(1, 0))(S_end, eye)
                return across, linear(jnp.ones_like(s_end), f_end, jnp.zeros_like(pvec))

            rates = [slopes(g) for g in _conditions_p(conds)]
            num = sum(jnp.where(m, r[0], 0.0) for m, r in zip(mask, rates, strict=True))
            den = sum(jnp.where(m, r[1], 0.0) for m, r in zip(mask, rates, strict=True))
            ds_end = jnp.where(hit, -num / jnp.where(hit & (den != 0), den, 1.0), 0.0)
            jac_end = S_end + jnp.outer(f_end, ds_end)
            jac_end = jnp.where(go, jac_end, c.jac)
            ds_end = jnp.where(go, ds_end, c.ds)
        else:
            jac_end, ds_end = c.jac, c.ds

        a, b = mask[0], mask[1]
        # What the segment's end means.
        # (The force peak and maximum overlap can fall in one step, where the peak, listed
        # first, takes the event: the overlap rate at the end says whether it was both.)
        to_max = (k == 2) | (k == 3)
        new_max = go & to_max & (b | (a & (y_end[2] <= 0)))
        new_peak = go & ~c.peak & ((a & ((k == 0) | (k == 2))) | new_max)
        new_attraction = go & a & ((k == 4) | (k == 6))
        separated_in_time = go & a & (k == 5)
        separated_in_w = reached & (k >= 6)
        separated = separated_in_time | separated_in_w
        handed_over = go & b & ((k == 4) | (k == 5))
        # A time segment that reached its budget, or an exit that crept, is out of budget.
        out = (go & ~hit & (mode == TIME)) | (go & ~finite) | (go & (k >= 6) & b) | stuck

        def record(points, i, flag, value):
            return points.at[i].set(jnp.where(flag, value, points[i]))

        points, jacs = c.points, c.jacs
        for i, flag in enumerate([new_peak, new_max, new_attraction, separated]):
            points = record(points, i, flag, y_end)
            jacs = record(jacs, i, flag, jac_end)
        return _Carry(
            s=jnp.where(go, s_end, c.s),
            mode=jnp.where(go, mode, c.mode),
            point=jnp.where(go, y_end, c.point),
            jac=jac_end,
            ds=ds_end,
            running=c.running & ~out & ~separated,
            peak=c.peak | new_peak,
            compressed=c.compressed | new_max,
            attracted=c.attracted | new_attraction,
            leaving=leaving | handed_over,
            more_entry=jnp.where(k == 0, go & a, c.more_entry),
            separated=c.separated | separated,
            points=points,
            jacs=jacs,
            steps=c.steps + jnp.where(go, sol.stats["num_steps"], 0),
        )

    kk = len(names)
    false = jnp.array(False)
    start = jnp.array([0.0, 0.0, 1.0], dtype)
    init = _Carry(
        s=jnp.zeros((), dtype),
        mode=jnp.array(ENTRY),
        point=start,
        jac=jnp.zeros((3, kk), dtype),
        ds=jnp.zeros((kk,), dtype),
        running=jnp.array(True),
        peak=false,
        compressed=false,
        attracted=false,
        leaving=false,
        more_entry=false,
        separated=false,
        points=jnp.tile(start, (4, 1)),
        jacs=jnp.zeros((4, 3, kk), dtype),
        steps=jnp.zeros((), jnp.int32),
    )
    c = jax.lax.fori_loop(0, len(SEGMENT_MODES), segment, init)
    ends = _Ends(
        points=c.points,
        last=c.point,
        peak=c.peak,
        compressed=c.compressed,
        attracted=c.attracted,
        separated=c.separated,
        steps=c.steps,
    )
    return ends, c.jacs, c.jac


def _conditions_p(conds):
    """The conditions of `conds(p)` as functions of (s, y, p), for their derivatives in p."""
    return [lambda s, y, p, i=i: conds(p)[i](s, y) for i in range(2)]


def _outcome(problem: Scaled, ends: _Ends, points, last, atol) -> ScaledCollision:
    """The dimensionless outcome from the points of a collision (differentiable in `points`,
    `last` and the problem's parameters)."""
    peak, compressed, attraction, separation = points
    attracted = ends.attracted
    repulsion_ended = attracted | ends.separated
    rep = jnp.where(attracted, attraction, separation)
    end = jnp.where(ends.separated, separation, last)
    # The models only dissipate (the dashpot force opposes the motion), so at separation and at
    # the turn to attraction -1 ≤ u ≤ 0 holds exactly; the clip keeps the integration error
    # (about 1e-8 at the defaults) from taking a nearly elastic restitution above 1, or a barely
    # separating one below 0.
    u_end = jnp.clip(end[2], -1.0, 0.0)
    # A crossing at a speed below the solve's resolution is the numerical end of an overlap that
    # creeps towards 0 (over-damped), not a rebound.
    separated = ends.separated & (-u_end > 100 * atol)
    u_rep = jnp.where(repulsion_ended, jnp.clip(rep[2], -1.0, 0.0), last[2])
    t_end = end[0]
    peak = jnp.where(ends.peak, peak, last)
    compressed = jnp.where(ends.compressed, compressed, last)
    forces = jnp.stack([problem.force(0.0, 1.0), problem.force(peak[1], peak[2])])
    forces = jnp.concatenate([forces, problem.force(compressed[1], compressed[2])[None]])
    return ScaledCollision(
        restitution=jnp.where(separated, -u_end, 0.0),
        restitution_no_attraction=jnp.where(repulsion_ended, -u_rep, 0.0),
        contact_time=t_end,
        repulsive_time=jnp.where(repulsion_ended, rep[0], t_end),
        max_overlap=compressed[1],
        max_force=jnp.max(forces),
        impulse_repulsive=1.0 - u_rep,
        impulse_attractive=jnp.where(attracted, u_end - u_rep, 0.0),
        separated=separated,
        num_steps=ends.steps,
    )


@eqx.filter_custom_jvp
def _solve(problem, options, dtype):
    ends, _, _ = _run(problem, options, dtype, ())
    _, atol, _ = options.tolerances(dtype)
    return _outcome(problem, ends, ends.points, ends.last, atol)


@_solve.def_jvp
def _solve_jvp(primals, tangents, dtype):
    problem, options = primals
    t_problem = tangents[0]
    names = tuple(n for n in PARAMETERS if t_problem is not None and getattr(t_problem, n, None) is not None)
    _, atol, _ = options.tolerances(dtype)
    if not names:
        ends, _, _ = _run(problem, options, dtype, ())
        return _outcome(problem, ends, ends.points, ends.last, atol), None
    # The solve is not differentiated again (its inputs are cut from any outer derivative), and an
    # outer derivative reaches `_first_order_only` through the tangent instead, and raises.
    ends, jacs, jac = _run(jax.lax.stop_gradient(problem), options, dtype, names)
    p_dot = jnp.stack([jnp.asarray(getattr(t_problem, n), dtype) for n in names])
    p = jnp.stack([jnp.asarray(getattr(problem, n), dtype) for n in names])
    p_dot = p_dot * _first_order_only(jnp.ones_like(p) + 0.0 * p)

    def outcome(points, last, p):
        rebuilt = dataclasses.replace(problem, **{n: p[i] for i, n in enumerate(names)})
        return _outcome(rebuilt, ends, points, last, atol)

    out, t_out = jax.jvp(outcome, (ends.points, ends.last, p), (jacs @ p_dot, jac @ p_dot, p_dot))
    t_out = dataclasses.replace(t_out, separated=None, num_steps=None)
    return out, t_out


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
