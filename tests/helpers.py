"""Independent references for the tests: closed forms, and a scipy `solve_ivp` solve of the same
equation of motion written from docs/equations.md, sharing no code with jaxcontact."""

import dataclasses
import math
import os
import pathlib

import diffrax
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar
from scipy.special import gamma as gamma_fn

# Shared solver settings, so that tests reuse compiled functions (one compile per model class and
# shape). Tight: float64 at rtol 1e-12.
TIGHT = dict(rtol=1e-12, atol=1e-14, max_steps=4096, solver=diffrax.Tsit5())
VELOCITIES = np.array([0.05, 0.8, 1.6, 2.6])
# The float fields of a `Collision`.
FLOAT_FIELDS = (
    "restitution",
    "restitution_no_attraction",
    "contact_time",
    "repulsive_time",
    "max_overlap",
    "max_force",
    "impulse_repulsive",
    "impulse_attractive",
)
V0 = np.linspace(0.8, 2.6, 12)  # the paper's particle/wall range, 12 points


def hertz_contact_time_factor() -> float:
    """t_c·v0/δ_max for an elastic Hertz impact: 2∫₀¹(1 - x^{5/2})^{-1/2}dx = (4/5)√π Γ(2/5)/Γ(9/10)."""
    return 0.8 * math.sqrt(math.pi) * gamma_fn(0.4) / gamma_fn(0.9)


@dataclasses.dataclass
class Reference:
    """A collision by scipy, in SI units. `separated`: δ returned to 0 within the time budget;
    `final_speed`: the outward rate |v| when the integration ended (at separation, or at the end
    of the budget). A collision that does not separate has `restitution` 0 and `contact_time`
    NaN, and its `impulse_attractive` is ∫F dt from the force's turn to the end of the budget."""

    restitution: float
    restitution_no_attraction: float
    contact_time: float
    repulsive_time: float
    max_overlap: float
    max_force: float
    impulse_repulsive: float
    impulse_attractive: float
    separated: bool = True
    final_speed: float = math.nan


def reference_collision(
    mass,
    stiffness,
    damping,
    alpha,
    beta,
    gamma,
    v0,
    rtol=1e-12,
    budget=1e3,
    method="DOP853",
    repulsive_only=False,
) -> Reference:
    """Solve m δ'' = -K max(δ,0)^α - C max(δ,0)^β sign(v)|v|^γ (SI units) with scipy (`method`:
    DOP853, or Radau for stiff, heavily damped collisions), integrating ∫F dt as a third state,
    with events at maximum overlap, at the force turning attractive and at separation, for
    `budget` times the time scale T = D/v0 (D = (m v0²/K)^(1/(1+α)); jaxcontact's
    `max_scaled_time`). Collisions that do not separate within it are integrated to its end.
    `repulsive_only`: stop where the force turns attractive (heavily damped collisions, whose slow
    attractive creep scipy takes minutes over): the fields of the repulsive phase only, the others
    NaN, and `separated` False unless it separated first."""

    def force(d, v):
        dp = max(d, 0.0)
        damp_pos = 1.0 if beta == 0 else dp**beta
        return -(stiffness * dp**alpha + damping * damp_pos * math.copysign(abs(v) ** gamma, v))

    def rhs(t, y):
        f = force(y[0], y[1])
        return [y[1], f / mass, f]

    def separation(t, y):
        return y[0]

    separation.terminal = True
    separation.direction = -1

    def attraction(t, y):
        # The force divided by δ^β: it changes sign once, where F itself touches zero twice near
        # separation (and scipy, checking signs at step ends, can miss the hump between).
        dp = max(y[0], 0.0)
        return -(stiffness * dp ** (alpha - beta) + damping * math.copysign(abs(y[1]) ** gamma, y[1]))

    attraction.direction = 1
    attraction.terminal = repulsive_only

    def turning(t, y):
        return y[1]

    turning.direction = -1

    scale_t = (mass * v0**2 / stiffness) ** (1 / (1 + alpha)) / v0
    sol = solve_ivp(
        rhs,
        (0.0, budget * scale_t),
        [0.0, v0, 0.0],
        method=method,
        rtol=rtol,
        atol=[1e-14 * v0 * scale_t, 1e-14 * v0, 1e-16],
        events=[separation, attraction, turning],
        dense_output=True,
    )
    assert sol.status in (0, 1), f"reference collision failed: {sol.message}"
    separated = sol.status == 1 and len(sol.t_events[0]) > 0
    stopped = sol.status == 1 and not separated  # at the turn (`repulsive_only`)
    t_end, y_end = (sol.t_events[0][0], sol.y_events[0][0]) if separated else (sol.t[-1], sol.y[:, -1])
    if len(sol.t_events[1]):
        t_rep, y_rep = sol.t_events[1][0], sol.y_events[1][0]
    else:
        assert separated, "reference collision: the force never turned attractive"
        t_rep, y_rep = t_end, y_end
    # (Maximum overlap; where the force turns attractive at once after it, as a nearly constant
    # dashpot force |v|^0.05 does, scipy may locate the turn to attraction first: the two coincide.)
    turned = len(sol.t_events[2]) > 0
    t_turn = sol.t_events[2][0] if turned else t_rep
    # The largest repulsive force: a fine grid over the compression, then a bounded refinement.
    grid = np.linspace(0.0, t_turn, 4001)
    mags = np.array([-force(*sol.sol(t)[:2]) for t in grid])
    i = int(np.argmax(mags))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = max(mags[i], mags[0])
    if 0 < i < len(grid) - 1:
        res = minimize_scalar(
            lambda t: force(*sol.sol(t)[:2]), bounds=(lo, hi), method="bounded", options={"xatol": 1e-16}
        )
        best = max(best, -res.fun)
    return Reference(
        restitution=-y_end[1] / v0 if separated else math.nan if stopped else 0.0,
        restitution_no_attraction=-y_rep[1] / v0,
        contact_time=t_end if separated else math.nan,
        repulsive_time=t_rep,
        max_overlap=sol.y_events[2][0][0] if turned else y_rep[0],
        max_force=best,
        impulse_repulsive=-y_rep[2],
        impulse_attractive=math.nan if stopped else y_end[2] - y_rep[2],
        separated=bool(separated),
        final_speed=abs(float(y_end[1])),
    )


def hertz_stiffness(contact) -> float:
    """4/3 E* √R*, in N m^-3/2, from the contact's fields."""
    return 4.0 / 3.0 * float(contact.modulus) * math.sqrt(float(contact.radius))


def effective(a, b=None):
    """(m*, R*, E*) of two spheres given as (E, ν, ρ, R) tuples, or of a sphere on a wall (b = (E, ν))."""
    ea, nua, rhoa, ra = a
    ma = rhoa * 4 / 3 * math.pi * ra**3
    if len(b) == 2:
        eb, nub = b
        return ma, ra, 1 / ((1 - nua**2) / ea + (1 - nub**2) / eb)
    eb, nub, rhob, rb = b
    mb = rhob * 4 / 3 * math.pi * rb**3
    return ma * mb / (ma + mb), ra * rb / (ra + rb), 1 / ((1 - nua**2) / ea + (1 - nub**2) / eb)


def check_recovery(table3, method):
    """Fit all eleven Table 3 materials in one batch (datasets of different lengths) from a far start,
    and check that the parameters are recovered to 1e-4 and the record is consistent."""
    import jaxcontact as jc

    abbrs = list(table3)
    # Datasets of different lengths (padded and masked inside): drop 0-2 high-velocity points.
    lengths = [12 - (i % 3) for i in range(len(abbrs))]
    cal = jc.calibrate_batch(
        jc.NonNewtonianDashpot(1e4, 1.0),
        [table3[a][0] for a in abbrs],
        [V0[:k] for k in lengths],
        [table3[a][2][:k] for a in abbrs for k in [lengths[abbrs.index(a)]]],
        method=method,
    )
    assert len(cal) == len(abbrs)
    for i, abbr in enumerate(abbrs):
        fit = cal[i]
        true = table3[abbr][1]
        assert bool(fit.converged), (abbr, fit.reason)
        mu, n = fit.parameters()["mu"][0], fit.parameters()["n"][0]
        assert abs(mu / true.mu - 1) < 1e-4, (abbr, mu, true.mu)
        assert abs(n / true.n - 1) < 1e-4, (abbr, n, true.n)
        k = lengths[i]
        assert np.asarray(fit.mask).sum() == k
        assert np.all(np.asarray(fit.residuals)[k:] == 0)
        assert float(fit.rms) < 1e-6
        assert isinstance(fit.model, jc.NonNewtonianDashpot)


def collision_invariants(out, mass, v0, stiffness, alpha) -> dict:
    """Counts of rows breaking each invariant a `Collision` must satisfy, whatever the input (SI
    units; arrays of one row per collision, none of them EXHAUSTED, INVALID or OUTSIDE_TABLE).
    Every count should be 0. Shared by the property tests and
    `benchmarks/physical_range_sweep.py`. A captured collision has every field finite but its
    contact time (NaN, checked by the callers) and maybe its repulsive time, e = 0, and the
    momentum identity with e = 0 (its attraction brings it to rest)."""
    names = [f.name for f in dataclasses.fields(out) if f.name not in ("separated", "num_steps", "outcome")]
    f = {name: np.asarray(getattr(out, name)) for name in names}
    separated = np.asarray(out.separated)
    e = f["restitution"]
    bound = (5.0 * mass * v0**2 / (4.0 * stiffness)) ** 0.4
    # (The repulsive time is NaN where the solve does not resolve the time of the force's turn,
    # heavily damped: docs/reliability.md.)
    finite = np.all([np.isfinite(x) for name, x in f.items() if "time" not in name], axis=0)
    change = (f["impulse_repulsive"] - f["impulse_attractive"]) / (mass * v0)
    return {
        "non-finite": int(np.sum(~finite | (separated & ~np.isfinite(f["contact_time"])))),
        "e outside [0, 1]": int(np.sum((e < 0) | (e > 1))),
        "e_rep outside [e, 1]": int(
            np.sum((f["restitution_no_attraction"] < e * (1 - 1e-12)) | (f["restitution_no_attraction"] > 1))
        ),
        "repulsive_time > contact_time": int(np.sum(f["repulsive_time"] > f["contact_time"] * (1 + 1e-12))),
        "max_force < 0": int(np.sum(f["max_force"] < 0)),
        "max_overlap above the elastic bound": int(
            np.sum((alpha == 1.5) & (f["max_overlap"] > bound * (1 + 1e-9)))
        ),
        "impulses negative": int(np.sum((f["impulse_repulsive"] < 0) | (f["impulse_attractive"] < 0))),
        "not separated but e != 0": int(np.sum(~separated & (e != 0))),
        "momentum identity off by > 1e-9 m*v0": int(np.sum(np.abs(change - (1 + e)) > 1e-9)),
    }


# The physical range of issue 6, as (name: (α, β, γ or None for the dashpot's n, share of rows)).
KINDS = {
    "nonnewtonian": (1.5, 1.0, None, 0.4),
    "kuwabara-kono": (1.5, 0.5, 1.0, 0.15),
    "tsuji": (1.5, 0.25, 1.0, 0.15),
    "lee-herrmann": (1.5, 0.0, 1.0, 0.15),
    "linear": (1.0, 0.0, 1.0, 0.15),
}


def physical_rows(unit, kind) -> dict:
    """Rows of sphere-on-wall collisions over the whole physical range, from `unit` (shape (n, 6),
    values in [0, 1]) and `kind` (n indices into `KINDS`). SI units:

    - v0 log-uniform in [1e-4, 50] m/s, E* in [1e6, 1e12] Pa, R in [1e-5, 0.1] m, ρ in
      [100, 20000] kg/m³ (m* = ρ·4/3·π·R³);
    - the non-Newtonian dashpot: μ log-uniform in [1, 1e9], n uniform in [0.05, 3];
    - the other models: C from a dimensionless damping Λ log-uniform in [1e-4, 1e2] (docs/equations.md,
      "Scaling"), deep into the over-damped range; the linear spring takes the stiffness of the
      Hertz contact at its elastic maximum overlap.

    Returns a dict of float arrays: v0, mass, radius, modulus, alpha, beta, gamma, damping,
    stiffness (K), for `jc.PowerLaw(alpha, beta, gamma, damping, stiffness)`.
    """
    unit, kind = np.asarray(unit, float), np.asarray(kind)
    logu = lambda col, lo, hi: np.exp(np.log(lo) + unit[:, col] * np.log(hi / lo))  # noqa: E731
    params = np.array([KINDS[k][:3] for k in KINDS], dtype=float)[kind]
    alpha, beta, gamma = params.T
    nn = kind == list(KINDS).index("nonnewtonian")
    gamma = np.where(nn, 0.05 + 2.95 * unit[:, 5], 1.0)
    v0, modulus, radius, density = (
        logu(0, 1e-4, 50),
        logu(1, 1e6, 1e12),
        logu(2, 1e-5, 0.1),
        logu(3, 100, 2e4),
    )
    mass = density * 4.0 / 3.0 * np.pi * radius**3
    hertz = 4.0 / 3.0 * modulus * np.sqrt(radius)
    delta_h = (5.0 * mass * v0**2 / (4.0 * hertz)) ** 0.4
    stiffness = np.where(alpha == 1.0, hertz * np.sqrt(delta_h), hertz)
    length = (mass * v0**2 / stiffness) ** (1.0 / (1.0 + alpha))
    damping = logu(4, 1e-4, 1e2) * mass * v0 ** (2.0 - gamma) / length ** (1.0 + beta)
    damping = np.where(nn, 4.0 * np.pi * logu(4, 1.0, 1e9), damping)
    return dict(
        v0=v0, mass=mass, radius=radius, modulus=modulus, alpha=alpha, beta=beta, gamma=gamma,
        damping=damping, stiffness=stiffness,
    )  # fmt: skip


# The example scripts' subprocesses (calibration and softening before their LAMMPS runs) spend most
# of their time tracing and compiling, which JAX's persistent cache does not save: they get
# jaxcontact's own executable cache instead, one folder for this checkout, so that the settling and
# the hopper example share their calibration's executables. That cache writes nothing while JAX's
# is on, so their environment drops JAX's. It saves compile time; every result is still computed.
EXAMPLE_CACHE = pathlib.Path(__file__).resolve().parent.parent / ".pytest_cache" / "jaxcontact-examples"


def run_small_example(script: pathlib.Path, out: pathlib.Path) -> dict:
    """Run `script --small` (an example) into `out` in a subprocess whose environment has
    jaxcontact's executable cache in `EXAMPLE_CACHE` and not JAX's persistent cache; returns its
    `results.json`. Fails the test with the output's tail where the script fails."""
    import json
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if not (k.startswith("JAX_") and "CACHE" in k)}
    env["JAXCONTACT_CACHE_DIR"] = str(EXAMPLE_CACHE)
    proc = subprocess.run(
        [sys.executable, str(script), "--small", "--out", str(out), "--max-wait", "0"],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads((out / "results.json").read_text())


def generated_like(data, clean, noise: float, seed: int, source: str):
    """Measurements at `data`'s speed, angles, quantities and σ with values GENERATED: `clean` plus
    Gaussian noise of `noise` σ (seeded). Synthetic, not measurements."""
    import jaxcontact as jc

    rng = np.random.default_rng(seed)
    value = np.asarray(clean) + noise * np.asarray(data.sigma) * rng.standard_normal(np.size(clean))
    same = dict(speed=data.speed, angle=data.angle, quantity=data.quantity, sigma=data.sigma)
    return jc.ObliqueMeasurements(value=value, source=source, **same)


def central_columns(f, x, h=1e-6):
    """Central differences of `f` (rows of parameters `x`, shape (n, p), to outputs (n, ...)) in
    each column of `x`, with the step h·max(1, |x|): shape (n, ..., p)."""
    cols = []
    for i in range(x.shape[-1]):
        step = h * np.maximum(1.0, np.abs(x[:, i]))
        up, down = x.copy(), x.copy()
        up[:, i] += step
        down[:, i] -= step
        cols.append((np.asarray(f(up)) - np.asarray(f(down))) / (2 * step[:, None]))
    return np.stack(cols, axis=-1)
