"""The route a user would write without jaxcontact: scipy `solve_ivp` with a terminal event at
separation, for the non-Newtonian dashpot m*·δ'' = -K·max(δ,0)^{3/2} - C·max(δ,0)·sign(v)|v|^n
(SI units). Shared by the benchmarks."""

import math

from scipy.integrate import solve_ivp


def restitution(mass, stiffness, damping, n, v0, method="DOP853", rtol=1e-10):
    """(e, right-hand-side evaluations) of one collision at v0 (m/s); mass in kg, stiffness K in
    N m^-3/2, damping C in N m^-1 (m/s)^-n. atol is rtol/100 of the overlap and velocity scales."""

    def rhs(t, y):
        d = max(y[0], 0.0)
        return [y[1], -(stiffness * d**1.5 + damping * d * math.copysign(abs(y[1]) ** n, y[1])) / mass]

    def separation(t, y):
        return y[0]

    separation.terminal, separation.direction = True, -1
    scale = (mass * v0**2 / stiffness) ** 0.4
    sol = solve_ivp(
        rhs,
        (0.0, 100 * scale / v0),
        [0.0, v0],
        method=method,
        rtol=rtol,
        atol=[rtol * 1e-2 * scale, rtol * 1e-2 * v0],
        events=separation,
    )
    e = -sol.y_events[0][0][1] / v0 if sol.y_events[0].size else 0.0
    return e, sol.nfev
