"""An independent numerical reference for Maw, Barber & Fawcett's elastic oblique impact of a sphere
on a plane with full partial-slip (Cattaneo-Mindlin) tangential traction, written for the tests and
sharing no code with jaxcontact.

**Sources.** N. Maw, J. R. Barber, J. N. Fawcett, *The oblique impact of elastic spheres*, Wear 38
(1976) 101-114 (MBF). V. L. Popov, M. Heß, *Method of Dimensionality Reduction in Contact Mechanics
and Friction*, Springer (2015) (MDR; chapter 4 for tangential contact): for axisymmetric profiles
the MDR is exact for arbitrary histories of normal and tangential loading within the
Cattaneo-Mindlin approximation (normal and tangential problems uncoupled), the approximation MBF
make.

**Model (SI units throughout).** The 3D contact is replaced by a 1D bed of independent springs at
`x` in `[-a, a]`, `a = √(R·d)`, `d` the normal overlap (m); by symmetry only `x ≥ 0` is kept, on a
midpoint grid of `n_springs` cells over `[0, x_max]`, `x_max` a little (`X_MARGIN`) above the
largest contact radius. The profile is `g(x) = x²/R`; a spring is in contact where
`u_z(x) = d - g(x) > 0`.

- Normal: force per unit length `E*·u_z`, so `F_N = 2·∫₀ᵃ E*·u_z dx = 4/3·E*·√R·d^(3/2)` (Hertz),
  with `E*` (Pa) Hertz's modulus.
- Tangential: spring displacement `u_x(x)` (m), force per unit length `4·G*·u_x`, so that the
  no-slip stiffness of the contact is `∫₋ₐᵃ 4·G* dx = 8·G*·a` (LAMMPS's `G*`,
  `1/G* = (2-ν₁)/G₁ + (2-ν₂)/G₂`). For a rigid tangential displacement increment `Δu` of the
  contact point, every spring in contact gets `u_x += Δu` and is then clipped to Coulomb's limit
  `|4·G*·u_x| ≤ μ·E*·u_z` (where it is clipped it slides). A spring out of contact has `u_x = 0`:
  one that leaves forgets its displacement, one that enters starts from 0 (and gets only the part
  of the step's `Δu` after its entry). The force on the sphere is `F_x = -2·∫₀ᵃ 4·G*·u_x dx`.

**Kinematics (2D).** The plane is below the sphere, normal `+y`. The contact point's (slip)
velocity is `u̇ = v_t + ω·R`; `m·v̇_t = F_x`, `I·ω̇ = R·F_x` with `I = K2·m·R²`, so that
`ü = F_x/m_t` with `m_t = m·K2/(1 + K2)`. With `v_t > 0` and `ω₀ = 0`, `ω` ends negative. The
normal motion `m·d̈ = -F_N`, `d(0) = 0`, `ḋ(0) = v_n`, is elastic and independent of the
tangential one: it is taken from Hertz's law, in the units `d_max` and `d_max/v_n`
(`ξ'' = -5/4·ξ^(3/2)`, `ξ(0) = 0`, `ξ'(0) = 1`) from one tight scipy `solve_ivp` (DOP853,
rtol 1e-13) shared by every impact, and ends at separation (`ξ` back to 0,
`t_c ≈ 2.9433·d_max/v_n`). The bed's own normal force enters through the limits `μ·E*·u_z` only.

**Time stepping.** A fixed step `Δt = t_c/n_steps`, velocity Verlet for the contact point:
`u̇ ← u̇ + Δt/2·F_x/m_t`, `Δu = Δt·u̇`, the bed updated to the step's end overlap (a spring that
enters during the step gets the fraction of `Δu` after its entry, from `d` linear in the step),
`u̇ ← u̇ + Δt/2·F_x/m_t`, and the impulse by the trapezoidal rule. Measured
(tests/test_mbf_reference.py): Ψ₂ converges at about second order in `Δt` and the spring spacing
together, and at the defaults (8000 steps, 1000 springs) is within about 1e-7 of its limit in
partial slip; under no slip, where springs leave contact with their displacement so that the force
steps as each leaves, the final slip velocity is within about 5e-6·v_s0.

**Normalised angles** (`chung_ooi_psi1`, `chung_ooi_psi2`): Chung & Ooi's (Granular Matter 13,
2011), used elsewhere in this repository: `Ψ₁ = v_t/(μ·v_n)` in (centre velocity; the contact
point's too where `ω₀ = 0`), `Ψ₂ = v_s,end/(μ·e·v_n)` out with `v_s,end = v_t + ω·R` at the end
(`e = 1` here). In the sliding regime `Ψ₂ = Ψ₁ - (1 + 1/K2)·(1 + e)` (`Ψ₁ - 7` for a solid
sphere). MBF's own angles are `ψ = (4·G*/E*)·Ψ` (`mbf_factor`; `4·G*/E* = 2(1-ν)/(2-ν)` for two
bodies of one material, or a sphere on a rigid plane), with `χ = (2·G*/E*)·(1 + 1/K2)
= (1-ν)/(2-ν)·(1 + 1/K2)` (`mbf_chi`): the impact slides from the start where `ψ₁ > 1` and
throughout where `ψ₁ ≥ 4χ - 1`, and there `ψ₂ = ψ₁ - 4χ`."""

import functools
import math
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

# x_max / (largest contact radius): the bed reaches a little beyond the contact.
X_MARGIN = 1.01


class MDRImpact(NamedTuple):
    """One oblique impact per element (arrays of shape `(batch,)`, SI units)."""

    vt: np.ndarray
    """Final tangential velocity of the centre (m/s)."""
    omega: np.ndarray
    """Final spin (rad/s)."""
    slip_velocity: np.ndarray
    """Final tangential velocity of the contact point, `vt + omega·R` (m/s)."""
    impulse: np.ndarray
    """Tangential impulse on the sphere, `J_t = ∫F_x dt` (N·s)."""
    contact_time: np.ndarray
    """Time from touch to separation (s)."""
    max_overlap: np.ndarray
    """Hertz's largest overlap `d_max` (m)."""
    gross_slip_fraction: np.ndarray
    """Fraction of the contact time during which every spring in contact slid (gross slip): of the
    (equal) time steps at whose end every spring in contact was clipped. A diagnostic, converging
    slower than the velocities."""
    stick_fraction: np.ndarray
    """Fraction of the contact time during which no spring slid (full stick), likewise; the rest
    of the time the contact is in partial slip."""


@functools.lru_cache(maxsize=1)
def _unit_hertz():
    """Hertz's elastic normal motion in the units `d_max` and `d_max/v_n`: `ξ'' = -5/4·ξ^(3/2)`,
    `ξ(0) = 0`, `ξ'(0) = 1`, to separation. Returns `(τ_c, dense solution)`."""

    def rhs(_, y):
        return [y[1], -1.25 * max(y[0], 0.0) ** 1.5]

    def separation(_, y):
        return y[0]

    separation.terminal = True
    separation.direction = -1
    tight = dict(method="DOP853", rtol=1e-13, atol=1e-15)
    sol = solve_ivp(rhs, (0.0, 4.0), [0.0, 1.0], events=separation, dense_output=True, **tight)
    return float(sol.t_events[0][0]), sol.sol


def hertz_max_overlap(radius, mass, e_star, vn):
    """Hertz's largest overlap (m): `d_max = (15·m·v_n²/(16·E*·√R))^(2/5)`."""
    return (15.0 * mass * vn**2 / (16.0 * e_star * np.sqrt(radius))) ** 0.4


def spring_grid(x_max, n_springs):
    """The bed's midpoint grid on `[0, x_max]` (m): `(x, Δx)`, `x` of shape `(..., n_springs)`."""
    x_max = np.asarray(x_max, dtype=float)
    dx = x_max / n_springs
    x = (np.arange(n_springs) + 0.5) * dx[..., None]
    return x, dx


def bed_normal_force(d, radius, e_star, n_springs=1000, x_max=None):
    """The bed's normal force (N) at overlap `d` (m), `2·Σ E*·max(d - x²/R, 0)·Δx`; `x_max`
    defaults to `X_MARGIN·√(R·d)`. Hertz's `4/3·E*·√R·d^(3/2)` to the grid's error."""
    d = np.asarray(d, dtype=float)
    if x_max is None:
        x_max = X_MARGIN * np.sqrt(radius * d)
    x, dx = spring_grid(np.broadcast_to(x_max, d.shape), n_springs)
    uz = np.maximum(d[..., None] - x**2 / radius, 0.0)
    return 2.0 * e_star * uz.sum(-1) * dx


def _bed_update(ux, increment, limit):
    """One rigid displacement increment for springs in contact: `u_x + increment`, clipped to
    `±limit` (m). Returns the new displacements and where they were clipped (slid)."""
    trial = ux + increment
    slid = np.abs(trial) >= limit
    return np.clip(trial, -limit, limit), slid


def quasi_static_tangential_force(u, d, radius, e_star, g_star, mu, n_springs=2000, x_max=None):
    """Cattaneo-Mindlin from the bed: at constant overlap `d` (m), the force (N) with which the bed
    resists a monotonically increasing rigid tangential displacement `u` (m, from 0; an array), i.e.
    `2·Σ 4·G*·u_x·Δx` (the force on the sphere is minus this). Springs are updated increment by
    increment as in an impact. Closed form: `μ·F_N·[1 - (1 - u/u*)^(3/2)]` below
    `u* = μ·E*·d/(4·G*)`, `μ·F_N` beyond."""
    u = np.asarray(u, dtype=float)
    if np.any(np.diff(u) < 0) or u[0] < 0:
        raise ValueError("u must increase monotonically from u >= 0")
    if x_max is None:
        x_max = X_MARGIN * math.sqrt(radius * d)
    x, dx = spring_grid(x_max, n_springs)
    uz = d - x**2 / radius
    inside = uz > 0
    limit = mu * e_star * uz[inside] / (4.0 * g_star)
    ux = np.zeros(limit.shape)
    out = np.empty(u.shape)
    previous = 0.0
    for i, ui in enumerate(u):
        ux, _ = _bed_update(ux, ui - previous, limit)
        previous = ui
        out[i] = 8.0 * g_star * ux.sum() * dx
    return out


def simulate(radius, mass, e_star, g_star, mu, vn, vt, omega0=0.0, k2=0.4, n_steps=8000, n_springs=1000):
    """Elastic oblique impacts of spheres on a plane by the MDR bed (module docstring), batched.

    Arguments (SI, broadcast together to `(batch,)`): `radius` R (m), `mass` m (kg), `e_star` E*
    (Pa, Hertz's `F_N = 4/3·E*·√R·d^(3/2)`), `g_star` G* (Pa, LAMMPS's: `k_t = 8·G*·a`), `mu` the
    friction coefficient (`np.inf` for no slip), `vn` the normal impact speed (m/s, > 0), `vt` the
    centre's tangential velocity (m/s), `omega0` the spin (rad/s), `k2 = I/(m·R²)`. `n_steps` time
    steps over the contact and `n_springs` springs over `[0, X_MARGIN·√(R·d_max)]`.

    Returns an `MDRImpact` of final values."""
    radius, mass, e_star, g_star, mu, vn, vt, omega0, k2 = (
        np.atleast_1d(np.asarray(v, dtype=float))
        for v in np.broadcast_arrays(radius, mass, e_star, g_star, mu, vn, vt, omega0, k2)
    )
    if np.any(vn <= 0):
        raise ValueError("vn must be > 0")
    d_max = hertz_max_overlap(radius, mass, e_star, vn)
    tau_c, unit = _unit_hertz()
    xi = np.maximum(unit(np.linspace(0.0, tau_c, n_steps + 1))[0], 0.0)
    xi[0] = xi[-1] = 0.0
    # x/sqrt(R·d_max) of the springs: the same for every impact, and so is which are in contact,
    # d/d_max > (x/sqrt(R·d_max))², always a prefix of the grid.
    s2 = ((np.arange(n_springs) + 0.5) * (X_MARGIN / n_springs)) ** 2
    count = np.searchsorted(s2, xi, side="left")  # springs in contact at each step's end
    contact_time = tau_c * d_max / vn
    dt = contact_time / n_steps
    dx = X_MARGIN * np.sqrt(radius * d_max) / n_springs
    m_t = mass * k2 / (1.0 + k2)
    # Coulomb's limit on u_x per unit of ξ - s², (m): μ·E*·d_max/(4·G*).
    scale = (mu * e_star * d_max / (4.0 * g_star))[:, None]
    stiffness = 8.0 * g_star * dx  # force per metre of Σu_x (N/m)

    batch = vn.shape[0]
    ux = np.zeros((batch, n_springs))
    w = vt + omega0 * radius
    force = np.zeros(batch)
    impulse = np.zeros(batch)
    gross_steps = np.zeros(batch, dtype=int)
    stick_steps = np.zeros(batch, dtype=int)
    gross = np.zeros(batch, dtype=bool)
    stick = np.ones(batch, dtype=bool)
    for n in range(n_steps):
        k0, k1 = count[n], count[n + 1]
        w_half = w + 0.5 * dt * force / m_t
        du = (dt * w_half)[:, None]
        if k1 < k0:
            ux[:, k1:k0] = 0.0  # left contact: forgets
        if k1 > 0:
            h1 = xi[n + 1] - s2[:k1]
            increment = np.broadcast_to(du, (batch, k1))
            if k1 > k0:  # entered during the step: only the part of Δu after entry
                fraction = np.ones(k1)
                fraction[k0:] = h1[k0:] / (xi[n + 1] - xi[n])
                increment = du * fraction
            ux[:, :k1], slid = _bed_update(ux[:, :k1], increment, scale * h1)
            gross, stick = slid.all(axis=1), ~slid.any(axis=1)
        # (The last step, ending at separation, keeps the previous step's state.)
        new_force = -stiffness * ux[:, :k1].sum(axis=1)
        w = w_half + 0.5 * dt * new_force / m_t
        impulse += 0.5 * dt * (force + new_force)
        force = new_force
        gross_steps += gross
        stick_steps += stick

    vt_end = vt + impulse / mass
    omega_end = omega0 + radius * impulse / (k2 * mass * radius**2)
    return MDRImpact(
        vt=vt_end,
        omega=omega_end,
        slip_velocity=vt_end + omega_end * radius,
        impulse=impulse,
        contact_time=contact_time,
        max_overlap=d_max,
        gross_slip_fraction=gross_steps / n_steps,
        stick_fraction=stick_steps / n_steps,
    )


def chung_ooi_psi1(vt, vn, mu):
    """Chung & Ooi's normalised angle of incidence `Ψ₁ = v_t/(μ·v_n)`."""
    return np.asarray(vt) / (np.asarray(mu) * np.asarray(vn))


def chung_ooi_psi2(slip_end, vn, mu, e=1.0):
    """Chung & Ooi's normalised angle of rebound `Ψ₂ = v_s,end/(μ·e·v_n)`, `v_s,end = v_t + ω·R`
    the contact point's final tangential velocity (m/s)."""
    return np.asarray(slip_end) / (np.asarray(mu) * e * np.asarray(vn))


def mbf_factor(g_star, e_star):
    """MBF's `ψ = mbf_factor·Ψ`: `4·G*/E*`, the ratio of the no-slip tangential to the normal
    stiffness `8·G*·a / (2·E*·a)`, `2(1-ν)/(2-ν)` for one material (or a rigid plane)."""
    return 4.0 * np.asarray(g_star) / np.asarray(e_star)


def mbf_chi(g_star, e_star, k2=0.4):
    """MBF's `χ = (2·G*/E*)·(1 + 1/K2)`, `(1-ν)/(2-ν)·(1 + 1/K2)` for one material (or a rigid
    plane)."""
    return 2.0 * np.asarray(g_star) / np.asarray(e_star) * (1.0 + 1.0 / np.asarray(k2))
