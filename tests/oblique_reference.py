"""An independent reference for oblique impacts: the dimensionless normal motion and LAMMPS's
tangential models (docs/oblique.md) written afresh in the time τ, solved by scipy's `solve_ivp`
from event to event, sharing no code with jaxcontact.

State (ξ, u, h, J): the overlap and its rate (in D and v0), the tangential history and impulse.
us = us0 + χ·J. In stick dh/dτ = A·us and ft = -κ·B·h - xt·Λ·ξ^β·us (γ = 1 for a dashpot
here), with A, B powers of a = √ξ per variant; in slip ft = σ·μ·|f|. Events: maximum overlap
(u = 0), the force turning attractive (f = 0, on the way out), separation (ξ = 0), and the
transitions (|ft| = μ|f|; the plastic slip rate falling to 0).

With `rolling` (LAMMPS's SDS rolling resistance), the state gains (hr, Jr): in stick
dhr/dτ = vr and fr = -κr·hr - Γr·vr, in slip fr = σr·μr·|f|, with vr = vr0 + χsr·J + χrr·Jr
and us = us0 + χ·J + χsr·Jr, and its own two transitions (the same as the sliding ones)."""

import dataclasses
import math

import numpy as np
from scipy.integrate import solve_ivp

# (A, B) as functions of a, on loading and on unloading, for each variant (LAMMPS's
# gran_sub_mod_tangential: mindlin's history is the displacement, /force's the force, and the
# rescaled ones scale it by a/a_prev as a falls; unloading, the rescaled ones carry h/a).
VARIANTS = {
    "mindlin": ((0, 1), (0, 1)),
    "mindlin/force": ((1, 0), (1, 0)),
    "mindlin_rescale": ((0, 1), (-1, 2)),
    "mindlin_rescale/force": ((1, 0), (0, 1)),
    "linear_history": ((0, 0), (0, 0)),
}


@dataclasses.dataclass
class Rolling:
    """The rolling resistance's dimensionless μr, κr, Γr, vr0, χsr and χrr."""

    mu: float
    kappa: float
    damping: float
    slip: float
    coupling: float
    chi: float


# No rolling resistance: a channel that slips with μr = 0 throughout (fr = 0, no events).
NO_ROLLING = Rolling(0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


@dataclasses.dataclass
class ObliqueReference:
    restitution: float
    impulse: float
    slip_end: float
    stick_time: float
    slip_time: float
    transitions: int
    rolling_impulse: float = 0.0


def oblique_reference(
    alpha, beta, lam, mu, kappa, xt, us0, chi, variant, rtol=1e-11, rolling=None
) -> ObliqueReference:
    """The dimensionless oblique impact (γ = 1) by scipy (DOP853 from event to event), with the
    rolling resistance `rolling` (a `Rolling`, or None)."""
    with_rolling = rolling is not None
    roll = rolling if with_rolling else NO_ROLLING
    (load, unload) = VARIANTS[variant]
    linear = variant == "linear_history"

    def radius(xi):
        return 1.0 if linear else math.sqrt(max(xi, 0.0))

    def powers(unloading):
        return unload if unloading else load

    def normal(xi, u):
        xi = max(xi, 0.0)
        return xi**alpha + lam * xi**beta * u

    def drag(xi, us):
        return xt * lam * max(xi, 0.0) ** beta * us

    # Without the rolling resistance the state is (ξ, u, h, J): two more components that do not
    # move would lower the step-size control's RMS error norm, and so its accuracy.
    size = 6 if with_rolling else 4

    def slip_of(y):
        return us0 + chi * y[3] + (roll.coupling * y[5] if with_rolling else 0.0)

    def rolling_of(y):
        return roll.slip + roll.coupling * y[3] + roll.chi * y[5]

    def rolling_force(y, rstick, rsigma, attractive):
        """(fr, the rolling spring's force under stick's law - its dashpot's, vr)."""
        f = normal(y[0], y[1])
        fabs = -f if attractive else f
        if not with_rolling:
            return 0.0, 0.0, 0.0, fabs
        vr = rolling_of(y)
        stuck = -roll.kappa * y[4] - roll.damping * vr
        return (stuck if rstick else rsigma * roll.mu * fabs), stuck, vr, fabs

    def tangential(y, stick, sigma, unloading, attractive):
        xi, u, h = y[0], y[1], y[2]
        us = slip_of(y)
        f = normal(xi, u)
        fabs = -f if attractive else f
        mA, mB = powers(unloading)
        a = radius(xi)
        elastic = -kappa * a**mB * h
        ft = elastic - drag(xi, us) if stick else sigma * mu * fabs
        dh = max(a, 1e-150) ** mA * us if stick else 0.0  # (a^-1: integrable at separation)
        return f, fabs, ft, dh, us, elastic

    def rhs(t, y, stick, sigma, unloading, attractive, rstick, rsigma):
        f, _, ft, dh, _, _ = tangential(y, stick, sigma, unloading, attractive)
        fr, _, vr, _ = rolling_force(y, rstick, rsigma, attractive)
        return [y[1], -f, dh, ft, vr if rstick else 0.0, fr][:size]

    def carried_history(y, sigma, unloading, attractive):
        """The history whose spring carries the slip force σ·μ|f| + the dashpot's."""
        xi, u = y[0], y[1]
        f = normal(xi, u)
        fabs = -f if attractive else f
        _, mB = powers(unloading)
        return -(sigma * mu * fabs + drag(xi, slip_of(y))) / (kappa * radius(xi) ** mB)

    def rolling_carried_history(y, rsigma, attractive):
        _, _, vr, fabs = rolling_force(y, True, rsigma, attractive)
        return -(rsigma * roll.mu * fabs + roll.damping * vr) / roll.kappa

    def motion_rates(y, args):
        """(dξ, du, df, dus, dvr): the rates along the motion in the mode `args`."""
        stick, sigma, unloading, attractive, rstick, rsigma = args
        xi, u = y[0], y[1]
        f = normal(xi, u)
        _, _, ft, _, _, _ = tangential(y, stick, sigma, unloading, attractive)
        fr, _, _, _ = rolling_force(y, rstick, rsigma, attractive)
        dxi, du = u, -f
        df = alpha * xi ** (alpha - 1) * dxi + lam * (beta * xi ** (beta - 1) * dxi * u + xi**beta * du)
        return dxi, du, df, chi * ft + roll.coupling * fr, roll.coupling * ft + roll.chi * fr

    def slip_rate(y, args):
        """σ·(the elastic force's rate under stick's law - the rate of the force it carries)."""
        _, sigma, unloading, attractive, _, _ = args
        xi, u = y[0], y[1]
        if xi <= 0:
            return 1.0
        us = slip_of(y)
        f = normal(xi, u)
        sign = -1.0 if attractive else 1.0
        mA, mB = powers(unloading)
        a = radius(xi)
        carried = sigma * mu * sign * f + drag(xi, us)
        h = -carried / (kappa * a**mB)
        dxi, _, df, dus, _ = motion_rates(y, args)
        ddrag = xt * lam * (beta * xi ** (beta - 1) * dxi * us + xi**beta * dus)
        da_over_a = 0.0 if linear else 0.5 * dxi / xi
        elastic_rate = -kappa * (mB * a**mB * da_over_a * h + a ** (mA + mB) * us)
        return sigma * (elastic_rate - (sigma * mu * sign * df + ddrag))

    def rolling_slip_rate(y, args):
        """σr·(the rolling spring's rate under stick's law - the rate of the force it carries)."""
        attractive, rsigma = args[3], args[5]
        if y[0] <= 0:
            return 1.0
        sign = -1.0 if attractive else 1.0
        _, _, df, _, dvr = motion_rates(y, args)
        vr = rolling_of(y)
        return rsigma * (-roll.kappa * vr - (rsigma * roll.mu * sign * df + roll.damping * dvr))

    # First touch: stick or slip from |ft|/(μ·f) a moment after touch (the series of the
    # motion to first order in τ: ξ = τ, u = 1, us = us0, h = us0·∫a^mA dτ); the same for the
    # rolling resistance (hr = vr0·τ).
    tau = 1e-9
    mA, mB = load
    h0 = us0 * tau ** (1 + 0.5 * mA) / (1 + 0.5 * mA) if not linear else us0 * tau
    y0 = np.array([tau, 1.0, h0, 0.0, roll.slip * tau, 0.0])[:size]
    ft0 = -kappa * radius(tau) ** mB * h0 - drag(tau, us0)
    stick, sigma = _start(ft0, mu * normal(tau, 1.0))
    rstick, rsigma = True, 1.0
    if with_rolling:
        fr0 = -roll.kappa * roll.slip * tau - roll.damping * roll.slip
        rstick, rsigma = _start(fr0, roll.mu * normal(tau, 1.0))
    else:
        rstick = False  # NO_ROLLING: fr = 0 throughout
    unloading, attractive = False, False
    t, y = tau, y0
    times = [tau, 0.0] if stick else [0.0, tau]
    transitions = 0
    if with_rolling and not rstick and rolling_slip_rate(y, (stick, sigma, False, False, False, rsigma)) < 0:
        # The rolling dashpot's force -Γr·vr0 is above the limit at touch, but the limit grows
        # faster than the spring would (like Λ·ξ^β, β < 1): the slip ends at once, where the
        # limit is 0 and the spring carries the dashpot's force (hr = -Γr·vr0/κr at touch).
        rstick, transitions = True, 1
        y[4] = -roll.damping * roll.slip / roll.kappa + roll.slip * tau

    def result(y):
        rolling_impulse = y[5] if with_rolling else 0.0
        return ObliqueReference(-y[1], y[3], slip_of(y), times[0], times[1], transitions, rolling_impulse)

    for _ in range(64):
        args = (stick, sigma, unloading, attractive, rstick, rsigma)

        def limit_plus(t, y, *a):
            _, fabs, ft, *_ = tangential(y, *a[:4])
            return mu * fabs - ft

        def limit_minus(t, y, *a):
            _, fabs, ft, *_ = tangential(y, *a[:4])
            return mu * fabs + ft

        def slip_ends(t, y, *a):
            return slip_rate(y, a)

        def rolling_plus(t, y, *a):
            _, stuck, _, fabs = rolling_force(y, True, 1.0, a[3])
            return roll.mu * fabs - stuck

        def rolling_minus(t, y, *a):
            _, stuck, _, fabs = rolling_force(y, True, 1.0, a[3])
            return roll.mu * fabs + stuck

        def rolling_ends(t, y, *a):
            return rolling_slip_rate(y, a)

        def turn(t, y, *a):
            return y[1]

        def attraction(t, y, *a):
            # f/ξ^β: the same root, and negative up to and past separation (where f itself is
            # 0), so that a step over both the root and separation still sees the crossing.
            if lam > 0 and beta <= alpha:
                return max(y[0], 0.0) ** (alpha - beta) + lam * y[1]
            return normal(y[0], y[1])

        def separation(t, y, *a):
            return y[0]

        events = []
        if stick:
            events += [("plus", limit_plus), ("minus", limit_minus)]
        else:
            events += [("stick", slip_ends)]
        if with_rolling and rstick:
            events += [("rolling plus", rolling_plus), ("rolling minus", rolling_minus)]
        elif with_rolling:
            events += [("rolling stick", rolling_ends)]
        if not unloading:
            events.append(("turn", turn))
        elif not attractive:
            events.append(("attraction", attraction))
        if unloading:
            events.append(("separation", separation))
        fns = []
        for _, g in events:
            g.terminal, g.direction = True, -1
            fns.append(g)
        sol = solve_ivp(
            rhs, (t, t + 100.0), y, method="DOP853", rtol=rtol, atol=rtol * 1e-3, events=fns, args=args
        )
        hits = [(sol.t_events[i][0], name, i) for i, (name, _) in enumerate(events) if len(sol.t_events[i])]
        if not hits and unloading and sol.y[0, -1] < 1e-9:
            # `mindlin_rescale`'s dh/dτ = us/a is integrable but unbounded at separation, and
            # DOP853 stops short of it (at ξ ~ 1e-14): what is left of the contact lasts
            # ξ/|u| ~ 1e-14 T, with a force below μ·|f| ~ 1e-20.
            times[0 if stick else 1] += sol.t[-1] - t
            return result(sol.y[:, -1])
        if not hits:
            raise RuntimeError(f"the reference solve ended without an event: {sol.message}")
        t_new, name, i = min(hits)
        y_new = sol.y_events[i][0]
        times[0 if stick else 1] += t_new - t
        t, y = t_new, y_new.copy()
        if name == "separation":
            return result(y)
        if name == "turn":
            unloading = True
            if load != unload:
                y[2] = y[2] / radius(y[0])
        elif name == "attraction":
            attractive = True
            # At the turn to attraction |f| = 0 and starts to grow: a slip that would unload
            # stops here (its slip rate < 0 at the start of the attractive phase).
            turned = (stick, sigma, unloading, True, rstick, rsigma)
            if not stick and slip_rate(y, turned) < 0:
                stick, transitions = True, transitions + 1
                y[2] = carried_history(y, sigma, unloading, True)
            if with_rolling and not rstick and rolling_slip_rate(y, turned) < 0:
                rstick, transitions = True, transitions + 1
                y[4] = rolling_carried_history(y, rsigma, True)
        elif name in ("plus", "minus"):
            stick, sigma, transitions = False, (1.0 if name == "plus" else -1.0), transitions + 1
        elif name == "stick":
            stick, transitions = True, transitions + 1
            y[2] = carried_history(y, sigma, unloading, attractive)
        elif name in ("rolling plus", "rolling minus"):
            rstick, rsigma, transitions = False, (1.0 if name == "rolling plus" else -1.0), transitions + 1
        elif name == "rolling stick":
            rstick, transitions = True, transitions + 1
            y[4] = rolling_carried_history(y, rsigma, attractive)
        # Below ξ = 1e-10 on the way out the modes may alternate without end as the force
        # vanishes (jaxcontact holds the mode there): go on to separation in this one.
        if unloading and y[0] < 1e-10:

            def separation_only(t, y, *a):
                return y[0]

            separation_only.terminal, separation_only.direction = True, -1
            sol = solve_ivp(
                rhs,
                (t, t + 100.0),
                y,
                method="DOP853",
                rtol=rtol,
                atol=rtol * 1e-3,
                events=[separation_only],
                args=(stick, sigma, unloading, attractive, rstick, rsigma),
            )
            t_new, y_new = sol.t_events[0][0], sol.y_events[0][0]
            times[0 if stick else 1] += t_new - t
            return result(y_new)
    raise RuntimeError("more than 64 segments")


def _start(force, limit):
    """(stick, σ) from a force and its limit a moment after touch."""
    if limit > 0:
        ratio = force / limit
    else:
        ratio = math.copysign(math.inf, force) if force else 0.0
    return abs(ratio) < 1.0, (1.0 if ratio > 0 else -1.0)
