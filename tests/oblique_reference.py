"""An independent reference for oblique impacts: the dimensionless normal motion and LAMMPS's
tangential models (docs/oblique.md) written afresh in the time τ, solved by scipy's `solve_ivp`
from event to event, sharing no code with jaxcontact.

State (ξ, u, h, J): the overlap and its rate (in D and v0), the tangential history and impulse.
us = us0 + χ·J. In stick dh/dτ = A·us and ft = -κ·B·h - xt·Λ·ξ^β·us (γ = 1 for a dashpot
here), with A, B powers of a = √ξ per variant; in slip ft = σ·μ·|f|. Events: maximum overlap
(u = 0), the force turning attractive (f = 0, on the way out), separation (ξ = 0), and the
transitions (|ft| = μ|f|; the plastic slip rate falling to 0)."""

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
class ObliqueReference:
    restitution: float
    impulse: float
    slip_end: float
    stick_time: float
    slip_time: float
    transitions: int


def oblique_reference(alpha, beta, lam, mu, kappa, xt, us0, chi, variant, rtol=1e-11) -> ObliqueReference:
    """The dimensionless oblique impact (γ = 1) by scipy (DOP853 from event to event)."""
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

    def tangential(y, stick, sigma, unloading, attractive):
        xi, u, h, J = y
        us = us0 + chi * J
        f = normal(xi, u)
        fabs = -f if attractive else f
        mA, mB = powers(unloading)
        a = radius(xi)
        elastic = -kappa * a**mB * h
        ft = elastic - drag(xi, us) if stick else sigma * mu * fabs
        dh = max(a, 1e-150) ** mA * us if stick else 0.0  # (a^-1: integrable at separation)
        return f, fabs, ft, dh, us, elastic

    def rhs(t, y, stick, sigma, unloading, attractive):
        f, _, ft, dh, _, _ = tangential(y, stick, sigma, unloading, attractive)
        return [y[1], -f, dh, ft]

    def carried_history(y, sigma, unloading, attractive):
        """The history whose spring carries the slip force σ·μ|f| + the dashpot's."""
        xi, u, _, J = y
        f = normal(xi, u)
        fabs = -f if attractive else f
        _, mB = powers(unloading)
        return -(sigma * mu * fabs + drag(xi, us0 + chi * J)) / (kappa * radius(xi) ** mB)

    def slip_rate(y, sigma, unloading, attractive):
        """σ·(the elastic force's rate under stick's law - the rate of the force it carries)."""
        xi, u, _, J = y
        if xi <= 0:
            return 1.0
        us = us0 + chi * J
        f = normal(xi, u)
        sign = -1.0 if attractive else 1.0
        mA, mB = powers(unloading)
        a = radius(xi)
        carried = sigma * mu * sign * f + drag(xi, us)
        h = -carried / (kappa * a**mB)
        dxi, du = u, -f
        df = alpha * xi ** (alpha - 1) * dxi + lam * (beta * xi ** (beta - 1) * dxi * u + xi**beta * du)
        dus = chi * sigma * mu * sign * f
        ddrag = xt * lam * (beta * xi ** (beta - 1) * dxi * us + xi**beta * dus)
        da_over_a = 0.0 if linear else 0.5 * dxi / xi
        elastic_rate = -kappa * (mB * a**mB * da_over_a * h + a ** (mA + mB) * us)
        return sigma * (elastic_rate - (sigma * mu * sign * df + ddrag))

    # First touch: stick or slip from |ft|/(μ·f) a moment after touch (the series of the
    # motion to first order in τ: ξ = τ, u = 1, us = us0, h = us0·∫a^mA dτ).
    tau = 1e-9
    mA, mB = load
    h0 = us0 * tau ** (1 + 0.5 * mA) / (1 + 0.5 * mA) if not linear else us0 * tau
    y0 = np.array([tau, 1.0, h0, 0.0])
    ft0 = -kappa * radius(tau) ** mB * h0 - drag(tau, us0)
    ratio = ft0 / (mu * normal(tau, 1.0)) if mu > 0 else math.copysign(math.inf, ft0) if ft0 else 0.0
    stick = abs(ratio) < 1.0
    sigma = 1.0 if ratio > 0 else -1.0
    unloading, attractive = False, False
    t, y = tau, y0
    times = [tau, 0.0] if stick else [0.0, tau]
    transitions = 0
    for _ in range(64):
        args = (stick, sigma, unloading, attractive)

        def limit_plus(t, y, *a):
            _, fabs, ft, *_ = tangential(y, *a)
            return mu * fabs - ft

        def limit_minus(t, y, *a):
            _, fabs, ft, *_ = tangential(y, *a)
            return mu * fabs + ft

        def slip_ends(t, y, *a):
            return slip_rate(y, a[1], a[2], a[3])

        def turn(t, y, *a):
            return y[1]

        def attraction(t, y, *a):
            return normal(y[0], y[1])

        def separation(t, y, *a):
            return y[0]

        events = []
        if stick:
            events += [("plus", limit_plus), ("minus", limit_minus)]
        else:
            events += [("stick", slip_ends)]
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
            y = sol.y[:, -1]
            return ObliqueReference(-y[1], y[3], us0 + chi * y[3], times[0], times[1], transitions)
        if not hits:
            raise RuntimeError(f"the reference solve ended without an event: {sol.message}")
        t_new, name, i = min(hits)
        y_new = sol.y_events[i][0]
        times[0 if stick else 1] += t_new - t
        t, y = t_new, y_new.copy()
        if name == "separation":
            return ObliqueReference(-y[1], y[3], us0 + chi * y[3], times[0], times[1], transitions)
        if name == "turn":
            unloading = True
            if load != unload:
                y[2] = y[2] / radius(y[0])
        elif name == "attraction":
            attractive = True
            # At the turn to attraction |f| = 0 and starts to grow: a slip that would unload
            # stops here (`slip_rate` < 0 at the start of the attractive phase).
            if not stick and slip_rate(y, sigma, unloading, True) < 0:
                stick, transitions = True, transitions + 1
                y[2] = carried_history(y, sigma, unloading, True)
        elif name in ("plus", "minus"):
            stick, sigma, transitions = False, (1.0 if name == "plus" else -1.0), transitions + 1
        elif name == "stick":
            stick, transitions = True, transitions + 1
            y[2] = carried_history(y, sigma, unloading, attractive)
        # Below ξ = 1e-10 on the way out the modes may alternate without end as the force
        # vanishes (jaxcontact holds the mode there): go on to separation in this one.
        if unloading and y[0] < 1e-10:
            stick_held = stick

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
                args=(stick_held, sigma, unloading, attractive),
            )
            t_new, y_new = sol.t_events[0][0], sol.y_events[0][0]
            times[0 if stick else 1] += t_new - t
            return ObliqueReference(
                -y_new[1], y_new[3], us0 + chi * y_new[3], times[0], times[1], transitions
            )
    raise RuntimeError("more than 64 segments")
