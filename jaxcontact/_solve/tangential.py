"""The dimensionless oblique problem: the normal problem ([`Scaled`][jaxcontact.Scaled]) and a
tangential spring with a dashpot and Coulomb's limit on the contact point's slip, in the variables
of the solve with smooth ends (docs/oblique.md).

With the normal scales D, T = D/v0 and m*·v0²/D (v0 the normal approach speed), the slip velocity
of the contact point is us (in v0), the tangential impulse J (in m*·v0) and us = us0 + χ·J, with
χ = m*/m_t = 1 + m*·Σ Rᵢ²/Iᵢ (7/2 for solid spheres). The tangential history h obeys, in stick,

    dh/dt = a^mA·us,   ft = -κ·a^mB·h - xt·Λ·ξ^β·sign(us)|us|^γ,

with a = √ξ the contact radius (in √(R*·D)) and (mA, mB) those of the variant, on loading (the
overlap growing) and unloading (`POWERS`): LAMMPS's `mindlin` (the displacement), `mindlin/force`
(the force, incremented), `mindlin_rescale` and `mindlin_rescale/force` (the same, the history
scaled with a as the contact unloads: Thornton's consistent unloading), and `linear_history`
(a constant stiffness, a ≡ 1). In slip the force is ft = σ·μ·|f| (f the whole normal force,
spring and dashpot) and h follows from it.

**Rolling resistance** (LAMMPS's `sds`, where `rolling_mu` is given) is a second such channel, on
the rolling velocity vr = R*·(ω_b - ω_a) (in v0; with the spins signed as for the slip) and its
impulse Jr (in m*·v0): in stick dhr/dt = vr and fr = -κr·hr - Γr·vr, in slip fr = σr·μr·|f|,
with its own mode. Its torque R*·n×fr (on a; b takes the opposite) moves no centre, and both
impulses move both velocities:

    us = us0 + χ·J + χsr·Jr,   vr = vr0 + χsr·J + χrr·Jr,

with χsr = -m*·R*·(R_a/I_a - R_b/I_b) and χrr = m*·R*²·(1/I_a + 1/I_b) (`Bodies`). The state
is then (t, w, z, h, J, hr, Jr).
"""

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike

from .._physics.friction import TANGENTIAL
from .._util.powers import signed_power
from .problem import overlap_power, Scaled

# The powers (mA, mB) of the contact radius in dh/dt = a^mA·us and in the elastic force
# -κ·a^mB·h, on loading and on unloading. For the rescaled variants the unloading history is the
# loading one over a (h → h/a at maximum overlap): `mindlin_rescale`'s displacement ζ is then
# ζ/a, with dζ/dt = us + ζ·ȧ/a (LAMMPS scales ζ by a/a_prev as a decreases), and
# `mindlin_rescale/force`'s force F is F/a, with dF/dt = -κ·a·us + F·ȧ/a.
POWERS = {
    "mindlin": ((0, 1), (0, 1)),
    "mindlin/force": ((1, 0), (1, 0)),
    "mindlin_rescale": ((0, 1), (-1, 2)),
    "mindlin_rescale/force": ((1, 0), (0, 1)),
    "linear_history": ((0, 0), (0, 0)),
}

# The same as an array (variant, loading/unloading, mA/mB), for a variant given as a traced index.
POWER_TABLE = tuple(POWERS[name] for name in TANGENTIAL)
TRACED = "traced"

NORMAL_PARAMETERS = ("lam", "alpha", "beta", "gamma")
TANGENTIAL_PARAMETERS = ("mu", "kappa", "damping", "slip")
ROLLING_PARAMETERS = (
    "rolling_mu",
    "rolling_kappa",
    "rolling_damping",
    "rolling_slip",
    "coupling",
    "rolling_chi",
)


class Mode(eqx.Module):
    """The discrete state of a segment of the solve: the normal phase (0-3, see `phases.py`),
    whether the contact sticks, and the direction σ = ±1 of the friction force in slip; the same
    two for the rolling resistance (unused without it)."""

    phase: Array
    stick: Array
    sigma: Array
    rolling_stick: Array
    rolling_sigma: Array


class ScaledOblique(eqx.Module):
    """The dimensionless oblique problem (all dimensionless): the normal problem, Coulomb's μ,
    the tangential stiffness group κ, the tangential damping ratio xt, the initial slip us0 and
    the inertia ratio χ, with the tangential variant (`TANGENTIAL`).

    The state is (t, w, z, h, J): the normal problem's (t, w, z), the tangential history h and the
    tangential impulse J. With `tangential="traced"` the variant is `variant`, an index into
    `TANGENTIAL` that may be traced (one compiled solve for every variant, batched).

    With the rolling resistance (`rolling_mu` not None; all dimensionless): μr, the spring κr,
    the dashpot Γr, the initial rolling velocity vr0 and the couplings χsr, χrr (the module
    docstring); the state gains (hr, Jr).
    """

    normal: Scaled
    mu: ArrayLike
    kappa: ArrayLike
    damping: ArrayLike
    slip: ArrayLike
    chi: ArrayLike
    tangential: str = eqx.field(static=True)
    variant: ArrayLike | None = None
    rolling_mu: ArrayLike | None = None
    rolling_kappa: ArrayLike | None = None
    rolling_damping: ArrayLike | None = None
    rolling_slip: ArrayLike | None = None
    coupling: ArrayLike | None = None
    rolling_chi: ArrayLike | None = None

    def __check_init__(self):
        if self.tangential not in TANGENTIAL + (TRACED,):
            raise ValueError(f"unknown tangential model {self.tangential!r}")
        if self.tangential != "linear_history" and self.normal.q % 2:
            raise ValueError("a Mindlin spring needs the normal problem with `radius=True`")
        if (self.tangential == TRACED) != (self.variant is not None):
            raise ValueError(
                "`variant` is the index of a traced variant (tangential='traced'), and only that"
            )
        given = [getattr(self, n) is not None for n in ROLLING_PARAMETERS]
        if any(given) and not all(given):
            raise ValueError(f"the rolling resistance needs all of {', '.join(ROLLING_PARAMETERS)}")

    @property
    def rolling(self) -> bool:
        """Whether the rolling resistance acts (a Python bool: the state's size depends on it)."""
        return self.rolling_mu is not None

    @property
    def size(self) -> int:
        """The length of the state: 5, or 7 with the rolling resistance."""
        return 7 if self.rolling else 5

    def _traced_power(self, unloading, slot):
        """mA (`slot` 0) or mB (1) of a traced variant, on loading or unloading (int arrays)."""
        table = jnp.asarray(POWER_TABLE)[:, :, slot]
        return table[self.variant, jnp.asarray(unloading, jnp.int32)]

    @property
    def rescaled(self):
        """Whether the history is rescaled as the contact unloads (h → h/a at maximum overlap):
        a Python bool for a named variant, a traced one's array."""
        if self.tangential != TRACED:
            load, unload = POWERS[self.tangential]
            return load != unload
        table = jnp.asarray(POWER_TABLE)
        return jnp.any(table[self.variant, 0] != table[self.variant, 1])

    def with_parameters(self, **values) -> "ScaledOblique":
        """The problem with the parameters `values` (names of `NORMAL_PARAMETERS` and
        `TANGENTIAL_PARAMETERS`) replaced."""
        normal = {n: v for n, v in values.items() if n in NORMAL_PARAMETERS}
        rest = {n: v for n, v in values.items() if n not in NORMAL_PARAMETERS}
        return dataclasses.replace(self, normal=dataclasses.replace(self.normal, **normal), **rest)

    def _radius_power(self, w, phase, slot, extra=0):
        """a^m·w^extra with m = mA (`slot` 0) or mB (1) in `phase`: w^(m·q/2 + extra), a
        polynomial for the powers used here (q even for the Mindlin variants)."""
        q = self.normal.q

        def power(m):
            n = m * q // 2 + extra
            return w**n if n else jnp.ones_like(w)

        if self.tangential == TRACED:
            m = self._traced_power(phase >= 2, slot)
            value = jnp.zeros_like(w)
            for mm in (-1, 0, 1) if slot == 0 else (0, 1, 2):
                value = jnp.where(m == mm, power(mm), value)
            return value
        load, unload = (pair[slot] for pair in POWERS[self.tangential])
        if load == unload:
            return power(load)
        return jnp.where(phase >= 2, power(unload), power(load))

    def slip_velocity(self, y):
        """us = us0 + χ·J (+ χsr·Jr with the rolling resistance), in v0, at the state `y`."""
        us = self.slip + self.chi * y[4]
        return us + self.coupling * y[6] if self.rolling else us

    def rolling_velocity(self, y):
        """vr = vr0 + χsr·J + χrr·Jr (in v0) at the state `y` (with the rolling resistance)."""
        return self.rolling_slip + self.coupling * y[4] + self.rolling_chi * y[6]

    def rolling_elastic(self, y):
        """The rolling spring's force -κr·hr."""
        return -self.rolling_kappa * y[5]

    def rolling_drag(self, y):
        """The rolling dashpot's force Γr·vr."""
        return self.rolling_damping * self.rolling_velocity(y)

    def rolling_stuck(self, y):
        """The rolling force under stick's law, -κr·hr - Γr·vr."""
        return self.rolling_elastic(y) - self.rolling_drag(y)

    def drag(self, w, us):
        """The tangential dashpot's force xt·Λ·ξ^β·sign(us)|us|^γ (in m*·v0²/D)."""
        n = self.normal
        return self.damping * n.lam * overlap_power(w, n.q * n.beta) * signed_power(us, n.gamma)

    def elastic(self, w, h, phase):
        """The spring's force -κ·a^mB·h."""
        return -self.kappa * self._radius_power(w, phase, 1) * h

    def normal_magnitude(self, w, z, phase):
        """|f|: the normal force, repulsive up to the turn to attraction (phases 0-2), attractive
        after it (phase 3)."""
        f = self.normal.force(w, z)
        return jnp.where(phase >= 3, -f, f)

    def _parts(self, y, mode: Mode):
        """The unnormalised rates of the state, their inverse norm, and the forces."""
        n = self.normal
        w, z, h = y[1], y[2], y[3]
        dt, dw, dz = n.direction(w, z)
        inverse = n.arc_inverse(dt, dw, dz)
        us = self.slip_velocity(y)
        fabs = self.normal_magnitude(w, z, mode.phase)
        # a^mA·dt, dt = q·w^(q-1)·du/dz: a polynomial in w for q ≥ 2 (mA ≥ -1).
        _, slope = n.rate(z)
        a_dt = n.q * slope * self._radius_power(w, mode.phase, 0, n.q - 1)
        stuck = self.elastic(w, h, mode.phase) - self.drag(w, us)
        ft = jnp.where(mode.stick, stuck, mode.sigma * self.mu * fabs)
        dh = jnp.where(mode.stick, a_dt * us, 0.0)
        rates = [dt, dw, dz, dh, ft * dt]
        if self.rolling:
            rolling_stuck = self.rolling_stuck(y)
            fr = jnp.where(mode.rolling_stick, rolling_stuck, mode.rolling_sigma * self.rolling_mu * fabs)
            rates += [jnp.where(mode.rolling_stick, dt * self.rolling_velocity(y), 0.0), fr * dt]
        return jnp.stack(rates), inverse, stuck, fabs, a_dt, us

    def field(self, s, y, mode: Mode):
        """d(t, w, z, h, J)/ds in `mode`, s the normal problem's arc length."""
        rates, inverse, *_ = self._parts(y, mode)
        return rates * inverse

    def history_in_slip(self, y, phase, sigma):
        """The history h for which the spring carries the slip force: -κ·a^mB·h = σ·μ·|f| + the
        dashpot's force (LAMMPS's history in slip). 0 where a^mB = 0 (at touch)."""
        w, z = y[1], y[2]
        spring = self.kappa * self._radius_power(w, phase, 1)
        carried = sigma * self.mu * self.normal_magnitude(w, z, phase) + self.drag(w, self.slip_velocity(y))
        return jnp.where(spring == 0, 0.0, -carried / jnp.where(spring == 0, 1.0, spring))

    def rolling_history_in_slip(self, y, phase, sigma):
        """The rolling history hr for which the rolling spring carries the slip force:
        -κr·hr = σr·μr·|f| + Γr·vr."""
        carried = sigma * self.rolling_mu * self.normal_magnitude(y[1], y[2], phase) + self.rolling_drag(y)
        return -carried / self.rolling_kappa

    def conditions(self, y, mode: Mode):
        """The tangential event conditions in `mode`, each ending it where it falls to 0: two
        for the sliding friction, and two more for the rolling resistance where it acts.

        In stick, μ|f| ∓ ft: the force reaching Coulomb's limit in either direction. In slip,
        σ·(the rate of the elastic force under stick's law - the rate of the force it carries):
        the slip stops when the spring, no longer stretched by it, would unload below the limit
        (the other held at 1). Each is divided by the sum of its two terms' sizes, so that it
        lies in [-1, 1] with its sign and its root: the terms vanish together at touch and
        separation (like ξ^(3/2)), and the rates along s with du/dz at maximum overlap, where
        rounding would otherwise make crossings. The rolling resistance's are the same with
        (μr, fr, σr)."""
        rates, inverse, stuck, fabs, a_dt, us = self._parts(y, mode)
        h_slip = self.history_in_slip(y, mode.phase, mode.sigma)
        along = rates * inverse

        def spring(w, h):
            return self.elastic(w, h, mode.phase)

        # The elastic force's rate under stick's law, from the history that carries the slip
        # force, and the rate of that force itself, along the motion.
        _, stick_rate = jax.jvp(spring, (y[1], h_slip), (along[1], a_dt * us * inverse))

        def carried(yy):
            magnitude = self.normal_magnitude(yy[1], yy[2], mode.phase)
            forces = [mode.sigma * self.mu * magnitude + self.drag(yy[1], self.slip_velocity(yy))]
            if self.rolling:
                forces.append(mode.rolling_sigma * self.rolling_mu * magnitude + self.rolling_drag(yy))
            return jnp.stack(forces)

        _, carried_rates = jax.jvp(carried, (y.at[3].set(h_slip),), (along,))
        pair = _condition_pair(mode.stick, mode.sigma, self.mu * fabs, stuck, stick_rate, carried_rates[0])
        if not self.rolling:
            return pair
        # The rolling spring's rate under stick's law, -κr·vr·dτ/ds (hr does not enter the rest).
        rolling_stuck = self.rolling_stuck(y)
        rolling_rate = -self.rolling_kappa * self.rolling_velocity(y) * along[0]
        rolling = _condition_pair(
            mode.rolling_stick,
            mode.rolling_sigma,
            self.rolling_mu * fabs,
            rolling_stuck,
            rolling_rate,
            carried_rates[1],
        )
        return pair + rolling

    def start(self):
        """(stick, σ, rolling stick, σr) at first touch: from the limit of ft/(μ·f) as ξ → 0,
        where both vanish (Maw, Barber & Fawcett's ratio, for Hertz's spring κ·us0 against μ):
        stick where it is below 1 in size, else slip against it; the same for the rolling
        resistance (stick, σr = 1 without it)."""
        n = self.normal
        if self.tangential == TRACED:
            mA, mB = self._traced_power(False, 0), self._traced_power(False, 1)
        else:
            (mA, mB), _ = POWERS[self.tangential]
        # In stick from touch, ξ = τ and us = us0 to leading order: h = us0·τ^(1+mA/2)/(1+mA/2),
        # so the spring's force is -κ·us0·ξ^(1+(mA+mB)/2)/(1+mA/2); the dashpot's xt·Λ·ξ^β·s(us0);
        # the normal force ξ^α + Λ·ξ^β.
        us0 = jnp.asarray(self.slip)
        spring = (-self.kappa * us0 / (1.0 + 0.5 * mA), 1.0 + 0.5 * (mA + mB))
        drag = (-self.damping * n.lam * signed_power(us0, n.gamma), n.beta)
        stick, sigma = _start_mode(n, self.mu, (spring, drag))
        if not self.rolling:
            return stick, sigma, jnp.ones_like(stick), jnp.ones_like(sigma)
        rolling_stick, rolling_sigma, _ = self._rolling_start()
        return stick, sigma, rolling_stick, rolling_sigma

    def _rolling_start(self):
        """(stick, σr, hr) of the rolling resistance at first touch. Its spring's force is
        -κr·vr0·τ and its dashpot's -Γr·vr0: where the dashpot's is above the limit at touch (0)
        but the limit grows faster than the spring can follow (like ξ^p, 0 < p < 1, as with
        Kuwabara-Kono's δ^(1/2) dashpot), the slip ends at once, and the spring takes over the
        dashpot's force: stick from touch with hr = -Γr·vr0/κr. Otherwise hr = 0."""
        n = self.normal
        vr0 = jnp.asarray(self.rolling_slip)
        terms = ((-self.rolling_kappa * vr0, 1.0), (-self.rolling_damping * vr0, 0.0))
        stick, sigma = _start_mode(n, self.rolling_mu, terms)
        lowest = jnp.where(n.lam > 0, jnp.minimum(n.alpha, n.beta), n.alpha)
        at_once = ~stick & (lowest > 0) & (lowest < 1) & (self.rolling_damping * vr0 != 0)
        history = jnp.where(at_once, -self.rolling_damping * vr0 / self.rolling_kappa, 0.0)
        return stick | at_once, sigma, history

    def initial_state(self, dtype):
        """The state at first touch: (t, w, z) = (0, 0, 1), no history or impulse, but for the
        rolling history of `_rolling_start`."""
        y = jnp.zeros(self.size, dtype).at[2].set(1.0)
        return y.at[5].set(self._rolling_start()[2]) if self.rolling else y


def _start_mode(n: Scaled, mu, terms):
    """(stick, σ) at first touch for a force that is the sum of `terms` (coefficient c, power p:
    c·ξ^p as ξ → 0) against the limit μ·(ξ^α + Λ·ξ^β): stick where the ratio's limit is below 1
    in size, else slip in the direction of the force."""
    lam_on = n.lam > 0
    lowest = jnp.where(lam_on, jnp.minimum(n.alpha, n.beta), n.alpha)
    below = jnp.where(n.alpha == lowest, 1.0, 0.0) + jnp.where(lam_on & (n.beta == lowest), n.lam, 0.0)
    first = jnp.min(jnp.stack([jnp.where(c != 0, p, jnp.inf) for c, p in terms]))
    above = sum(jnp.where((c != 0) & (p == first), c, 0.0) for c, p in terms)
    ratio = jnp.where(
        first > lowest,
        0.0,
        jnp.where(first < lowest, jnp.sign(above) * jnp.inf, above / (mu * below)),
    )
    slips = jnp.abs(ratio) > 1.0
    return ~slips, jnp.where(slips, jnp.sign(ratio), 1.0)


def _condition_pair(stick, sigma, limit, stuck, stick_rate, carried_rate):
    """One channel's two event conditions (see `ScaledOblique.conditions`): in stick, the force
    `stuck` reaching ±`limit`; in slip, the spring's rate under stick's law falling below the
    rate of the force it carries (the other held at 1)."""
    tiny = jnp.finfo(jnp.result_type(limit)).tiny
    unloads = sigma * (stick_rate - carried_rate) / (jnp.abs(stick_rate) + jnp.abs(carried_rate) + tiny)
    scale = limit + jnp.abs(stuck) + tiny
    one = jnp.where(stick, (limit - stuck) / scale, unloads)
    two = jnp.where(stick, (limit + stuck) / scale, jnp.ones_like(limit))
    return one, two
