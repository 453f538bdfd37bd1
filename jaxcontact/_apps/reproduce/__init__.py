"""Reproduce the paper: the computations behind Figs. 2 and 5-12 of Alizadeh, Bertrand & Chaouki
(2013), the claim each figure makes, the numbers we measure that test it, and a verdict.

`jaxcontact reproduce` calls [`reproduce`][]; `_report.py` renders the result as Markdown and HTML.

Every collision of a stage runs in one vmapped call: each model is written as the general
`PowerLaw` family with its exponents, stiffness and damping as arrays (`_Rows`), so one compilation
serves all models, materials and velocities. There are two such stages (before and after the KK/TS
stand-ins are calibrated), padded to one size so they share that compilation, one batched
calibration per stand-in model (KK and TS share a compilation too), and one batched trajectory call.

What the paper does not give is replaced by labelled assumptions (see [`ASSUMPTIONS`][]).
"""

from collections.abc import Callable
import csv
import dataclasses
import math
import pathlib
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from ..._collide import collide, trajectory
from ..._inference.calibrate import calibrate_batch, starting_model
from ..._physics.contact import Contact
from ..._physics.materials import assumed_materials, materials
from ..._physics.models import KuwabaraKono, NonNewtonianDashpot, PowerLaw, Tsuji
from ..._physics.paper import particle_particle_parameters, particle_wall_parameters
from ..._util.files import write_atomic

# What stands in for what the paper leaves out. Printed by the CLI and listed in the report.
ASSUMPTIONS = (
    "Particle/particle spheres (Figs. 2, 5, 6, 11, 12): the paper gives no sizes or elastic constants "
    "(it cites Kruggel-Emden et al. 2007). We assume 1-inch (25.4 mm) spheres; SS, BR and Al take the "
    "Table 1 constants of the same-named alloys, lead (LE) handbook values E = 16 GPa, nu = 0.44, "
    "rho = 11340 kg/m^3 (data/assumed_properties.csv).",
    "KK and TS parameters (Figs. 2, 5, 6, 11, 12): the paper does not give the ones it compared with. "
    "Our stand-ins are KK and TS damping constants calibrated (jaxcontact.calibrate_batch, minimising the "
    "paper's terminal-velocity misfit) to the non-Newtonian model's Table 2 restitution curve over the "
    "same velocity range, 12 points. For Fig. 2 "
    "they are calibrated to a single restitution level at v0 = 1 m/s.",
    "Lead's Table 2 velocity range has no lower end; we use 0.02 m/s (brass's).",
    "Polypropylene (Fig. 10): the paper gives 4 mm and about 48 HV but no elastic constants or density; "
    "we assume E = 1.5 GPa, nu = 0.42, rho = 905 kg/m^3.",
    "Fig. 2 and Fig. 11 velocities are not stated in the paper; we use 1 m/s (Fig. 2) and 0.5 m/s "
    "(Fig. 11, inside every Table 2 range).",
)


def reproduction_assumptions() -> tuple[str, ...]:
    """What [`reproduce`][] assumes where the paper gives nothing, one sentence each."""
    return ASSUMPTIONS


_FIG2_V0 = 1.0  # m/s (assumed)
_FIG2_LEVELS = (0.9, 0.7, 0.5, 0.3)
_FIG11_V0 = 0.5  # m/s (assumed)
_LE_VMIN = 0.02  # m/s (assumed)
_FIG8A_MU = (1e3, 1e4, 5e4, 1.35e5, 3e5, 1e6)
_FIG8B_N = (0.2, 0.4, 0.8, 1.0, 1.5, 1.72, 2.0, 2.5, 3.0)
_MODEL_STYLE = {"ours": dict(color="C0"), "KK": dict(color="C1", ls="--"), "TS": dict(color="C2", ls="-.")}


@dataclasses.dataclass
class Check:
    """One figure of the paper: its claim, what we measured, and our verdict.

    **Fields:**

    - `figure`: e.g. `"Fig. 7"`; `title`: what it shows.
    - `claim`: the paper's claim, in one line.
    - `measured`: (what, value) pairs, values as text with units.
    - `verdict`: `"agrees"`, `"differs"` or `"cannot be checked"`; `why`: the reason, in one line.
    - `assumptions`: which conclusions depend on [`ASSUMPTIONS`][] (empty if none).
    - `files`: the figure's PNG and data CSV, relative to the output folder.
    """

    figure: str
    title: str
    claim: str
    measured: list[tuple[str, str]]
    verdict: str
    why: str
    assumptions: str
    files: list[str]


@dataclasses.dataclass
class Reproduction:
    """The result of [`reproduce`][].

    **Fields:**

    - `checks`: one [`Check`][] per figure, in the paper's order.
    - `values`: the measured numbers behind the checks, by figure (floats and numpy arrays, SI units),
        for tests and further analysis.
    - `assumptions`: [`ASSUMPTIONS`][].
    - `out`: the output folder; `seconds`: the wall time taken.
    """

    checks: list[Check]
    values: dict
    assumptions: tuple[str, ...]
    out: pathlib.Path
    seconds: float


# ---------------------------------------------------------------------------------------------
# Batched evaluation


def _row(model, contact: Contact) -> tuple[float, ...]:
    """A model and contact as the eight numbers (α, β, γ, K, C, m*, R*, E*) of one batch row (SI)."""
    alpha, beta, gamma = model.exponents()
    return tuple(
        float(x)
        for x in (
            alpha,
            beta,
            gamma,
            model.stiffness(contact),
            model.damping_coefficient(contact),
            contact.mass,
            contact.radius,
            contact.modulus,
        )
    )


def _family(p):
    return PowerLaw(p[0], p[1], p[2], p[4], p[3]), Contact(p[5], p[6], p[7])


@eqx.filter_jit
def _collide_rows(params, v0):
    return jax.vmap(lambda p, v: collide(*_family(p), v))(params, v0)


@eqx.filter_jit
def _trajectory_rows(params, v0, n):
    return jax.vmap(lambda p, v: trajectory(*_family(p), v, n=n))(params, v0)


class _Rows:
    """Collisions requested under keys, run together in one vmapped call, padded to `size` rows."""

    def __init__(self):
        self.parts: list[tuple[object, tuple, np.ndarray]] = []

    def add(self, key, model, contact, v0):
        self.parts.append((key, _row(model, contact), np.atleast_1d(np.asarray(v0, float))))

    def __len__(self):
        return sum(v.size for _, _, v in self.parts)

    def _arrays(self, size):
        params = np.concatenate([np.tile(row, (v.size, 1)) for _, row, v in self.parts])
        v0 = np.concatenate([v for _, _, v in self.parts])
        pad = size - v0.size
        params = np.concatenate([params, np.tile(params[:1], (pad, 1))])
        return jnp.asarray(params, jnp.float64), jnp.asarray(np.concatenate([v0, np.full(pad, v0[0])]))

    def _split(self, fields: dict) -> dict:
        result, start = {}, 0
        for key, _, v in self.parts:
            result[key] = {k: x[start : start + v.size] for k, x in fields.items()} | {"v0": v}
            start += v.size
        return result

    def collide(self, size: int) -> dict:
        """Run every row in one call of `size` rows (padded), so equal sizes share a compilation."""
        return self._split(_numpy_fields(_collide_rows(*self._arrays(size))))

    def trajectories(self, n: int) -> dict:
        """The histories of every row (one velocity per key), `n` samples each."""
        params, v0 = self._arrays(len(self))
        parts = self._split(_numpy_fields(_trajectory_rows(params, v0, n)))
        return {key: {k: x[0] for k, x in part.items()} for key, part in parts.items()}


def _numpy_fields(module) -> dict:
    """An eqx.Module's fields as numpy arrays, by name."""
    return {f.name: np.asarray(getattr(module, f.name)) for f in dataclasses.fields(module)}


# ---------------------------------------------------------------------------------------------
# Small measurements


def _trend(v, e) -> float:
    """The sign of de/dv0 over the curve: +1 rising, -1 falling, 0 flat (|Δe| < 1e-6), nan if mixed."""
    d = np.diff(e)
    if np.max(np.abs(e - e[0])) < 1e-6:
        return 0.0
    if np.all(d < 1e-9):
        return -1.0
    if np.all(d > -1e-9):
        return 1.0
    return math.nan


def _word(sign) -> str:
    return {1.0: "rising", -1.0: "falling", 0.0: "flat"}.get(sign, "not monotone")


def _crossing(v, e1, e2) -> float:
    """The velocity (m/s) where two curves e1(v), e2(v) cross (linear interpolation), or nan."""
    d = e1 - e2
    i = np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:]))
    if i.size == 0:
        return math.nan
    i = i[0]
    return float(v[i] - d[i] * (v[i + 1] - v[i]) / (d[i + 1] - d[i]))


def _r_squared(v, e) -> float:
    fit = np.polyval(np.polyfit(v, e, 1), v)
    return float(1.0 - np.sum((e - fit) ** 2) / np.sum((e - np.mean(e)) ** 2))


# ---------------------------------------------------------------------------------------------
# Output helpers


def _write_csv(path: pathlib.Path, comment: str, columns: dict) -> None:
    names = list(columns)
    rows = zip(*[np.asarray(columns[k]).tolist() for k in names], strict=True)

    def write(f):
        for line in comment.splitlines():
            f.write(f"# {line}\n")
        w = csv.writer(f)
        w.writerow(names)
        w.writerows(rows)

    write_atomic(path, write)


def _long(curves: dict, fields: tuple[str, ...]) -> dict:
    """{series: result dict} -> columns series, v0_m_s, fields... (long format, for one CSV)."""
    cols = {"series": [], "v0_m_s": []} | {f: [] for f in fields}
    for name, res in curves.items():
        cols["series"] += [name] * res["v0"].size
        cols["v0_m_s"] += res["v0"].tolist()
        for f in fields:
            cols[f] += np.asarray(res[f]).tolist()
    return cols


# ---------------------------------------------------------------------------------------------
# The reproduction


def reproduce(out, *, points: int = 120, progress: Callable[[str], None] | None = None) -> Reproduction:
    """Compute every figure of the paper's results (Figs. 2, 5-12) from its tables, write the
    figures (PNG and SVG), their data (CSV) and the reports, and return what was measured.

    Needs float64 enabled (`jax.config.update("jax_enable_x64", True)`): the paper's claims are
    checked to 1e-6 and finer.

    **Arguments:**

    - `out`: the output folder. Written: `figures/fig*.png` (+ `.svg`), `data/fig*.csv`,
        `report.md` and `report.html` (self-contained, figures embedded).
    - `points`: velocities per curve.
    - `progress`: called with a line of text at each stage (default: print to stderr).

    **Returns:**

    A [`Reproduction`][]: one [`Check`][] per figure (claim, measured numbers, verdict) and the raw
    numbers behind them, in SI units.
    """
    from ..figures import panels
    from ..report import write_reports

    if not jax.config.jax_enable_x64:
        raise RuntimeError('reproduce needs float64: call jax.config.update("jax_enable_x64", True) first')
    if not isinstance(points, int) or points < 8:
        raise ValueError(f"`points` must be an integer ≥ 8, got {points!r}")
    say = progress or (lambda msg: print(msg, file=sys.stderr, flush=True))
    start = time.perf_counter()
    out = pathlib.Path(out)
    steps = 6
    stage = iter(range(1, steps + 1))

    def step(msg):
        say(f"[{next(stage)}/{steps}] {msg} ({time.perf_counter() - start:.0f} s elapsed)")

    # --- Materials, contacts, the tables -----------------------------------------------------
    table1, table2, table3 = materials(), particle_particle_parameters(), particle_wall_parameters()
    assumed_pp = assumed_materials("particle/particle")
    pp_material = assumed_materials("particle/wall")["PP"]
    plate = table1["SS"]
    pp = {k: Contact.sphere_sphere(assumed_pp[k], assumed_pp[k]) for k in ("SS", "BR", "LE", "Al")}
    wall = {k: Contact.sphere_wall(m, plate) for k, m in table1.items()}
    wall["PP"] = Contact.sphere_wall(pp_material, plate)
    ours_pp = {k: table2[k].model() for k in pp}
    ranges = {k: (table2[k].v_min or _LE_VMIN, table2[k].v_max) for k in pp}
    grid = {k: np.linspace(*ranges[k], points) for k in pp}
    fit_v = {k: np.linspace(*ranges[k], 12) for k in pp}
    v_wall = np.linspace(0.8, 2.6, points)
    v_wide = np.linspace(0.05, 3.0, points)
    v_invariance = np.geomspace(0.01, 10.0, 25)

    # --- Stage A: everything with the paper's own model -----------------------------------------
    step("non-Newtonian dashpot: Table 2 and Table 3 curves (one batched solve; compiles first)")
    a = _Rows()
    for k in pp:
        a.add(("fit", k), ours_pp[k], pp[k], fit_v[k])
        a.add(("pp", k), ours_pp[k], pp[k], grid[k])
    for k, contact in wall.items():
        a.add(("wall", k), table3[k].model(), contact, v_wide if k == "PP" else v_wall)
    for mu in _FIG8A_MU:
        a.add(("8a", mu), NonNewtonianDashpot(mu, 1.72), wall["LCS"], v_wide)
    for n in _FIG8B_N:
        a.add(("8b", n), NonNewtonianDashpot(1.35e5, n), wall["LCS"], v_wide)
    a.add(("invariance",), NonNewtonianDashpot(1.35e5, 0.4), wall["LCS"], v_invariance)

    # Stage B (below) has 8·points + 18 rows; both stages are padded to one size (one compilation).
    size = 128 * math.ceil(max(len(a), 8 * points + 18) / 128)
    res_a = a.collide(size)

    # --- KK and TS stand-ins ----------------------------------------------------------------
    step("KK and TS stand-ins: calibrated to our model's Table 2 curves (batched Levenberg-Marquardt)")
    ss = pp["SS"]
    datasets = [(pp[k], fit_v[k], res_a[("fit", k)]["restitution"]) for k in pp]
    datasets += [(ss, np.array([_FIG2_V0]), np.array([e])) for e in _FIG2_LEVELS]
    stand_in, fits = {}, {}
    for name, cls in (("KK", KuwabaraKono), ("TS", Tsuji)):
        cal = calibrate_batch(
            [starting_model(cls, c, v, e) for c, v, e in datasets],
            [c for c, _, _ in datasets],
            [v for _, v, _ in datasets],
            [e for _, _, e in datasets],
            method="lm",
            # Tight (the tolerances are traced, so this costs steps, not a compilation): Tsuji's
            # fitted damping then matches its closed form to 1e-8.
            tol=1e-10,
            rtol=1e-11,
            atol=1e-13,
        )
        fits[name] = cal
        for i, key in enumerate(list(pp) + [("fig2", e) for e in _FIG2_LEVELS]):
            stand_in[name, key] = cal[i].model

    # --- Stage B: KK and TS curves, Fig. 2 and Fig. 11 scalars -----------------------------------
    step("KK and TS curves and the Fig. 2 / Fig. 11 collisions (same compiled solve)")
    elastic = PowerLaw(1.5, 0.5, 1.0, 0.0)  # e = 1 in Fig. 2: the Hertz contact both models share
    # The single collisions of Figs. 2 and 11: their scalars come from the collide call, their
    # histories from the trajectory call.
    singles = [
        (("fig2", name, e), stand_in[name, ("fig2", e)], ss, _FIG2_V0)
        for name in ("KK", "TS")
        for e in _FIG2_LEVELS
    ]
    singles.append((("fig2", "elastic"), elastic, ss, _FIG2_V0))
    for k in ("SS", "BR", "LE"):
        for name, model in (("ours", ours_pp[k]), ("KK", stand_in["KK", k]), ("TS", stand_in["TS", k])):
            singles.append((("fig11", name, k), model, pp[k], _FIG11_V0))
    b = _Rows()
    for k in pp:
        for name in ("KK", "TS"):
            b.add(("pp", name, k), stand_in[name, k], pp[k], grid[k])
    t = _Rows()
    for row in singles:
        b.add(*row)
        t.add(*row)
    assert len(b) == 8 * points + 18
    res_b = b.collide(size)

    step("force, overlap and velocity histories for Figs. 2 and 11 (one batched call)")
    traj = t.trajectories(600)

    # --- Measurements, figures, data ---------------------------------------------------------
    step("measuring the claims and drawing the figures")
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "data").mkdir(parents=True, exist_ok=True)
    checks, values = [], {}
    assumed_note = (
        "Particle/particle sphere properties and the KK/TS parameters are ASSUMPTIONS (see report)."
    )

    def files(stem):
        return [f"figures/{stem}.png", f"data/{stem}.csv"]

    def model_curves(k):
        return {"ours": res_a[("pp", k)], "KK": res_b[("pp", "KK", k)], "TS": res_b[("pp", "TS", k)]}

    # Fig. 2 -------------------------------------------------------------------------------
    def fig2(results, name, e):
        """The Fig. 2 collision of model `name` at restitution level `e` (e = 1: the elastic one)."""
        return results[("fig2", "elastic")] if e == 1.0 else results[("fig2", name, e)]

    f2 = {}
    for name in ("KK", "TS"):
        for e in (1.0,) + _FIG2_LEVELS:
            r, h = fig2(res_b, name, e), fig2(traj, name, e)
            tc, tr = float(r["contact_time"][0]), float(r["repulsive_time"][0])
            peak = float(h["t"][np.argmin(h["force"])])
            f2[name, e] = dict(
                restitution=float(r["restitution"][0]),
                attractive_fraction=(tc - tr) / tc,
                impulse_ratio=float(r["impulse_attractive"][0] / r["impulse_repulsive"][0]),
                peak_time_fraction=peak / tc,
                damping=float(stand_in[name, ("fig2", e)].damping) if e != 1.0 else 0.0,
            )
    values["fig2"] = {f"{n} e={e}": v for (n, e), v in f2.items()}
    values["fig2"]["TS closed form"] = {e: float(Tsuji.from_restitution(e, ss).damping) for e in _FIG2_LEVELS}
    specs = []
    for name in ("KK", "TS"):
        lines = []
        for i, e in enumerate((1.0,) + _FIG2_LEVELS):
            h = fig2(traj, name, e)
            lines.append(dict(x=h["t"] * 1e6, y=-h["force"] / 1e3, label=f"e = {e:g}", color=f"C{i}"))
        specs.append(
            dict(
                title=f"({'ab'[name == 'TS']}) {'Kuwabara-Kono' if name == 'KK' else 'Tsuji'}",
                xlabel="time since first contact (µs)",
                ylabel="repulsive force -F (kN)",
                lines=lines,
                hlines=[(0.0, None)],
            )
        )
    panels(
        out / "figures/fig02.png",
        specs,
        title=f"Fig. 2: contact force against time, KK and TS, SS spheres at v0 = {_FIG2_V0} m/s",
        note="Particle/particle: assumed 25.4 mm SS spheres; KK/TS damping calibrated to each restitution "
        "level at v0 = 1 m/s (assumptions). Negative values of -F are attractive.",
    )
    levels = [(n, e) for n in ("KK", "TS") for e in (1.0,) + _FIG2_LEVELS]
    _write_csv(
        out / "data/fig02.csv",
        "Fig. 2: force histories (SI). Assumed sphere properties and KK/TS damping (see report).",
        {
            "series": [f"{n} e={e:g}" for n, e in levels for _ in range(600)],
            "t_s": np.concatenate([fig2(traj, n, e)["t"] for n, e in levels]),
            "force_N": np.concatenate([fig2(traj, n, e)["force"] for n, e in levels]),
        },
    )
    fractions = {n: [f2[n, e]["attractive_fraction"] for e in (1.0,) + _FIG2_LEVELS] for n in ("KK", "TS")}
    ok2 = all(
        fr[0] == 0 and all(x > 0 for x in fr[1:]) and np.all(np.diff(fr) > 0) for fr in fractions.values()
    )
    checks.append(
        Check(
            "Fig. 2",
            "contact force against time for KK and TS at several restitution levels",
            "For e = 1 the force profile is symmetric; for e < 1 it is not, and KK and TS turn the force "
            "attractive at the end of the contact.",
            [
                (
                    f"{n}: fraction of the contact with attractive force, e = 1, "
                    f"{', '.join(map(str, _FIG2_LEVELS))}",
                    ", ".join(f"{x:.3f}" for x in fractions[n]),
                )
                for n in ("KK", "TS")
            ]
            + [
                (
                    f"{n}: time of peak force / contact time, same levels",
                    ", ".join(f"{f2[n, e]['peak_time_fraction']:.3f}" for e in (1.0,) + _FIG2_LEVELS),
                )
                for n in ("KK", "TS")
            ]
            + [
                (
                    "TS: calibrated damping / Tsuji's closed form α_d·√(m*K), e = "
                    + ", ".join(map(str, _FIG2_LEVELS)),
                    ", ".join(
                        f"{f2['TS', e]['damping'] / values['fig2']['TS closed form'][e]:.6f}"
                        for e in _FIG2_LEVELS
                    ),
                )
            ]
            + [
                (
                    f"{n}: attractive / repulsive impulse, same levels",
                    ", ".join(f"{f2[n, e]['impulse_ratio']:.4f}" for e in (1.0,) + _FIG2_LEVELS),
                )
                for n in ("KK", "TS")
            ],
            "agrees" if ok2 else "differs",
            "The elastic contact (e = 1) never attracts and peaks at half its duration; every damped "
            "level attracts at the end, more so as e falls."
            if ok2
            else "The attractive fraction does not grow monotonically as e falls (see numbers).",
            "The fractions depend on e and the model only, not on the assumed sphere properties (scaling).",
            files("fig02"),
        )
    )

    # Fig. 5 -------------------------------------------------------------------------------
    values["fig5"], specs = {}, []
    for i, k in enumerate(("SS", "BR", "LE")):
        curves = model_curves(k)
        e_ours = curves["ours"]["restitution"]
        values["fig5"][k] = dict(
            trend_ours=_trend(grid[k], e_ours),
            ts_spread=float(np.ptp(curves["TS"]["restitution"])),
            kk_rms=float(np.sqrt(np.mean((curves["KK"]["restitution"] - e_ours) ** 2))),
            ts_rms=float(np.sqrt(np.mean((curves["TS"]["restitution"] - e_ours) ** 2))),
            kk_damping=float(stand_in["KK", k].damping),
            ts_damping=float(stand_in["TS", k].damping),
        )
        specs.append(
            dict(
                title=f"({'abc'[i]}) {table2[k].name}: mu = {table2[k].mu:.3g}, n = {table2[k].n}",
                xlabel="impact velocity $v_0$ (m/s)",
                ylabel="coefficient of restitution $e$ (-)",
                lines=[
                    dict(x=grid[k], y=c["restitution"], label=name, **_MODEL_STYLE[name])
                    for name, c in curves.items()
                ],
            )
        )
    panels(
        out / "figures/fig05.png",
        specs,
        title="Fig. 5: restitution against v0, particle/particle (ours: Table 2; KK, TS: stand-ins)",
        note=assumed_note
        + " The paper's experimental points (Stevens & Hrenya 2005; Goldsmith 1960) are not in "
        "the paper and are not shown.",
    )
    _write_csv(
        out / "data/fig05.csv",
        "Fig. 5: restitution, particle/particle. Assumed sphere properties; KK/TS are calibrated stand-ins.",
        _long(
            {f"{k} {n}": c for k in ("SS", "BR", "LE") for n, c in model_curves(k).items()},
            ("restitution",),
        ),
    )
    v5 = values["fig5"]
    checks.append(
        Check(
            "Fig. 5",
            "restitution against v0, particle/particle, SS, BR and LE",
            "Our model (Table 2) follows the measured restitution; TS fails to predict its trend and KK fits "
            "less well.",
            [
                (
                    f"{k}: trend of ours / TS spread over the range / RMS(KK - ours) / RMS(TS - ours)",
                    f"{_word(v5[k]['trend_ours'])} / {v5[k]['ts_spread']:.1e} / {v5[k]['kk_rms']:.4f} / "
                    f"{v5[k]['ts_rms']:.4f}",
                )
                for k in ("SS", "BR", "LE")
            ],
            "cannot be checked",
            "The experimental points are not in the paper, nor are its KK/TS parameters. What can be checked "
            "holds: TS's restitution is independent of v0 (spread at solver accuracy), so it cannot follow a "
            "trend; the KK stand-in, the best KK fit to our curve, deviates from it by the RMS shown.",
            "Absolute restitution levels depend on the assumed sphere properties; TS's flatness and the "
            "trend signs do not.",
            files("fig05"),
        )
    )

    # Fig. 6 -------------------------------------------------------------------------------
    values["fig6"], specs, ok6 = {}, [], True
    for i, k in enumerate(("SS", "BR", "Al")):
        curves = model_curves(k)
        base = curves["ours"]
        ratios = {
            f"{n} {f}": float(np.mean(curves[n][f] / base[f]))
            for n in ("KK", "TS")
            for f in ("repulsive_time", "contact_time")
        }
        trend = _trend(grid[k], base["repulsive_time"])
        values["fig6"][k] = dict(ratios, trend_repulsive_time=trend)
        ok6 &= ratios["KK repulsive_time"] < 1 and ratios["TS repulsive_time"] < 1 and trend < 0
        ok6 &= all(abs(ratios[f"{n} contact_time"] - 1) < 0.1 for n in ("KK", "TS"))
        lines = []
        for name, c in curves.items():
            lines.append(
                dict(x=grid[k], y=c["repulsive_time"] * 1e6, label=f"{name}: repulsive", **_MODEL_STYLE[name])
            )
            lines.append(
                dict(
                    x=grid[k],
                    y=c["contact_time"] * 1e6,
                    label=f"{name}: until δ = 0",
                    lw=0.8,
                    alpha=0.7,
                    marker=".",
                    ms=2,
                    **{kk: vv for kk, vv in _MODEL_STYLE[name].items() if kk != "ls"},
                )
            )
        specs.append(
            dict(
                title=f"({'abc'[i]}) {table2[k].name}",
                xlabel="impact velocity $v_0$ (m/s)",
                ylabel="collision time (µs)",
                lines=lines,
            )
        )
    panels(
        out / "figures/fig06.png",
        specs,
        title="Fig. 6: collision time against v0, particle/particle: repulsive time (lines) and time "
        "until δ = 0 (dots)",
        note=assumed_note,
    )
    _write_csv(
        out / "data/fig06.csv",
        "Fig. 6: collision times (s), particle/particle. Assumed sphere properties; KK/TS stand-ins.",
        _long(
            {f"{k} {n}": c for k in ("SS", "BR", "Al") for n, c in model_curves(k).items()},
            ("repulsive_time", "contact_time"),
        ),
    )
    v6 = values["fig6"]
    checks.append(
        Check(
            "Fig. 6",
            "collision time against v0, particle/particle, SS, BR and Al",
            "Collision time falls with v0; counted while the force is repulsive, KK and TS give shorter "
            "times than ours (their attractive phase is longer); counted until δ = 0, all three agree.",
            [
                (
                    f"{k}: mean repulsive-time ratio KK/ours, TS/ours; contact-time ratio KK/ours, TS/ours",
                    f"{v6[k]['KK repulsive_time']:.3f}, {v6[k]['TS repulsive_time']:.3f}; "
                    f"{v6[k]['KK contact_time']:.3f}, {v6[k]['TS contact_time']:.3f}",
                )
                for k in ("SS", "BR", "Al")
            ]
            + [
                (
                    "trend of our repulsive time",
                    ", ".join(f"{k}: {_word(v6[k]['trend_repulsive_time'])}" for k in v6),
                )
            ],
            "agrees" if ok6 else "differs",
            "KK and TS end the repulsive phase earlier than ours at every material, and the times until "
            "δ = 0 agree within 10%."
            if ok6
            else (
                "At least one ratio is on the wrong side of 1, or contact times differ by more than 10% "
                "(see numbers)."
            ),
            "Absolute times scale with the assumed sphere size and constants; the ratios depend on them only "
            "through the dimensionless damping.",
            files("fig06"),
        )
    )

    # Fig. 7 -------------------------------------------------------------------------------
    metals = ("SS", "LCS", "BR", "CS", "Ti", "Al")
    others = tuple(k for k in table1 if k not in metals)
    values["fig7"] = {
        k: dict(
            trend=_trend(v_wall, res_a[("wall", k)]["restitution"]),
            e_low=float(res_a[("wall", k)]["restitution"][0]),
            e_high=float(res_a[("wall", k)]["restitution"][-1]),
        )
        for k in table1
    }
    specs = [
        dict(
            title=f"({'ab'[i]}) {label}",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel="coefficient of restitution $e$ (-)",
            lines=[
                dict(
                    x=v_wall,
                    y=res_a[("wall", k)]["restitution"],
                    label=f"{k} (mu={table3[k].mu:.3g}, n={table3[k].n})",
                )
                for k in group
            ],
            legend="lower left",
        )
        for i, (label, group) in enumerate((("metallic spheres", metals), ("non-metallic spheres", others)))
    ]
    panels(
        out / "figures/fig07.png",
        specs,
        title="Fig. 7: restitution against v0 on the SS 304 plate, generated from Table 3",
        note="Table 1 spheres and plate (the paper's values); curves computed from Table 3's fitted (mu, n). "
        "The paper's drop-test points are not in the paper and are not shown.",
    )
    _write_csv(
        out / "data/fig07.csv",
        "Fig. 7: restitution on the SS 304 plate, generated from Table 3 (not measurements).",
        _long({k: res_a[("wall", k)] for k in table1}, ("restitution", "contact_time", "repulsive_time")),
    )
    v7 = values["fig7"]
    ok7 = all(x["trend"] == -1 for x in v7.values())
    checks.append(
        Check(
            "Fig. 7",
            "restitution against v0 (0.8-2.6 m/s) for the eleven Table 1 spheres on the SS plate",
            "Restitution decreases with impact velocity for every sphere, metallic and non-metallic.",
            [
                (k, f"e(0.8) = {x['e_low']:.4f}, e(2.6) = {x['e_high']:.4f}, {_word(x['trend'])}")
                for k, x in v7.items()
            ],
            "agrees" if ok7 else "differs",
            "Every curve falls monotonically (all Table 3 n exceed 0.4)."
            if ok7
            else "Some curves do not fall monotonically (see numbers).",
            "",
            files("fig07"),
        )
    )

    # Fig. 8 -------------------------------------------------------------------------------
    at13 = int(np.argmin(np.abs(v_wide - 1.3)))
    e8a = {mu: res_a[("8a", mu)]["restitution"] for mu in _FIG8A_MU}
    low, high = int(np.argmin(np.abs(v_wide - 0.3))), int(np.argmin(np.abs(v_wide - 2.6)))
    slope = np.gradient(e8a[_FIG8A_MU[-1]], v_wide)
    e8b = {n: res_a[("8b", n)]["restitution"] for n in _FIG8B_N}
    inv = res_a[("invariance",)]["restitution"]
    in_range = (v_wide >= 0.8) & (v_wide <= 2.6)
    large = [n for n in _FIG8B_N if n >= 1.5]
    crossings = {
        (n1, n2): _crossing(v_wide, e8b[n1], e8b[n2]) for n1, n2 in zip(large, large[1:], strict=False)
    }
    values["fig8"] = dict(
        e_at_1_3={mu: float(e[at13]) for mu, e in e8a.items()},
        slope_low_high=(float(slope[low]), float(slope[high])),
        trend={n: _trend(v_wide, e) for n, e in e8b.items()},
        spread_n04=float(np.ptp(inv)),
        invariance_v0=v_invariance,
        invariance_e=inv,
        r2_n15=_r_squared(v_wide[in_range], e8b[1.5][in_range]),
        crossings=crossings,
        v_at_1_3=float(v_wide[at13]),
    )
    v8 = values["fig8"]
    specs = [
        dict(
            title="(a) n = 1.72, mu varied",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel="coefficient of restitution $e$ (-)",
            lines=[
                dict(x=v_wide, y=e, label=f"mu = {mu:.3g}" + (" (Table 3)" if mu == 1.35e5 else ""))
                for mu, e in e8a.items()
            ],
            span=(0.8, 2.6, "range fitted in the paper"),
            legend="lower left",
        ),
        dict(
            title="(b) mu = 1.35e5, n varied",
            xlabel="impact velocity $v_0$ (m/s)",
            ylabel="coefficient of restitution $e$ (-)",
            lines=[
                dict(
                    x=v_wide,
                    y=e,
                    label=f"n = {n:g}",
                    lw=2.2 if n in (0.4, 1.5) else 1.2,
                    color={0.4: "b", 1.5: "r"}.get(n, f"C{i % 10}"),
                )
                for i, (n, e) in enumerate(e8b.items())
            ],
            vlines=[(1.3, "$v_y$ ≈ 1.3 m/s (paper)")],
            points=[
                dict(x=x, y=float(np.interp(x, v_wide, e8b[a])), text="") for (a, _), x in crossings.items()
            ],
            legend="lower left",
        ),
    ]
    panels(
        out / "figures/fig08.png",
        specs,
        title="Fig. 8: low carbon steel on the SS plate (Table 1 properties), one parameter varied",
        note="Curves computed from Table 3's LCS parameters (mu = 1.35e5, n = 1.72) with one of them varied. "
        "The paper's points for other particle sizes are not in the paper and are not shown.",
    )
    _write_csv(
        out / "data/fig08.csv",
        "Fig. 8: LCS on the SS plate, restitution with mu (a) or n (b) varied, computed from Table 3.",
        _long(
            {f"a mu={mu:g}": res_a[("8a", mu)] for mu in _FIG8A_MU}
            | {f"b n={n:g}": res_a[("8b", n)] for n in _FIG8B_N}
            | {"n=0.4 invariance": res_a[("invariance",)]},
            ("restitution",),
        ),
    )
    mono_mu = bool(np.all(np.diff(list(v8["e_at_1_3"].values())) < 0))
    signs_ok = all((s == 1) if n < 0.4 else (s == -1) if n > 0.4 else True for n, s in v8["trend"].items())
    crossing_ok = all(1.1 <= x <= 1.5 for x in crossings.values())
    ok8 = mono_mu and signs_ok and v8["spread_n04"] < 1e-6 and v8["r2_n15"] > 0.99 and crossing_ok
    checks.append(
        Check(
            "Fig. 8",
            "LCS on the plate: (a) mu varied at n = 1.72, (b) n varied at mu = 1.35e5",
            "Smaller mu is more elastic; e does not depend on v0 at n = 0.4, rises below and falls above it; "
            "n ≈ 1.5 gives a nearly linear decrease; for large n collisions are nearly elastic below "
            "v_y ≈ 1.3 m/s and dissipative above.",
            [
                (
                    f"(a) e at {v8['v_at_1_3']:.2f} m/s for mu = " + ", ".join(f"{m:.3g}" for m in _FIG8A_MU),
                    ", ".join(f"{x:.4f}" for x in v8["e_at_1_3"].values()),
                ),
                (
                    "(a) de/dv0 at 0.3 and 2.6 m/s, mu = 1e6 (s/m)",
                    f"{v8['slope_low_high'][0]:.3f}, {v8['slope_low_high'][1]:.3f}",
                ),
                ("(b) spread of e over 0.01-10 m/s at n = 0.4", f"{v8['spread_n04']:.1e}"),
                ("(b) trend per n", ", ".join(f"{n:g}: {_word(s)}" for n, s in v8["trend"].items())),
                ("(b) R² of a straight line over 0.8-2.6 m/s, n = 1.5", f"{v8['r2_n15']:.5f}"),
                (
                    "(b) velocity where the curves of successive n cross (m/s), n = "
                    + ", ".join(f"{a:g}/{b:g}" for a, b in crossings),
                    ", ".join(f"{x:.3f}" for x in crossings.values()),
                ),
            ],
            "agrees" if ok8 else "differs",
            "All four statements hold. The large-n curves all cross near the velocity shown: below it a "
            "larger "
            "n is more elastic, above it more dissipative, which is the paper's v_y."
            if ok8
            else "Not every statement holds: "
            + ", ".join(
                s
                for s, good in (
                    ("mu ordering", mono_mu),
                    ("trend signs", signs_ok),
                    ("n = 0.4 invariance", v8["spread_n04"] < 1e-6),
                    ("linearity at n = 1.5", v8["r2_n15"] > 0.99),
                    ("the crossing near 1.3 m/s", crossing_ok),
                )
                if not good
            ),
            "",
            files("fig08"),
        )
    )

    # Fig. 9 -------------------------------------------------------------------------------
    hard = {k: table1[k].hardness_vickers for k in table1} | {"PP": pp_material.hardness_vickers}
    ns = {k: table3[k].n for k in hard}
    x, y = np.log10(list(hard.values())), np.array(list(ns.values()))
    slope9, icept9 = np.polyfit(x, y, 1)
    hv_at = lambda n: float(10 ** ((n - icept9) / slope9))  # noqa: E731
    exceptions = [k for k in hard if (hard[k] > 90) != (ns[k] > 1)]
    values["fig9"] = dict(
        hv_at_n1=hv_at(1.0), hv_at_n04=hv_at(0.4), exceptions=exceptions, slope=float(slope9)
    )
    hv_line = np.geomspace(40, 1300, 50)
    panels(
        out / "figures/fig09.png",
        [
            dict(
                title="Tables 1 and 3; PP from Section 5.1.2",
                xlabel="Vickers hardness (HV)",
                ylabel="power-law index $n_l$ (-)",
                xscale="log",
                points=[
                    dict(x=hard[k], y=ns[k], text=k, color="C3" if k in exceptions else "k") for k in hard
                ],
                lines=[
                    dict(
                        x=hv_line,
                        y=icept9 + slope9 * np.log10(hv_line),
                        label="least squares in log HV",
                        color="0.5",
                    )
                ],
                hlines=[(0.4, "n = 0.4 (velocity-independent e)"), (1.0, "n = 1 (Newtonian)")],
                vlines=[(90.0, "90 HV (paper)")],
                legend="lower right",
            )
        ],
        title="Fig. 9: power-law index against hardness",
        note="The paper's own numbers (Table 1 hardness, Table 3 n); red: exceptions to 'n > 1 exactly "
        "when HV > 90'.",
    )
    _write_csv(
        out / "data/fig09.csv",
        "Fig. 9: Vickers hardness (Table 1; PP from Section 5.1.2) and n (Table 3).",
        {"abbr": list(hard), "hardness_vickers": list(hard.values()), "n_l": list(ns.values())},
    )
    checks.append(
        Check(
            "Fig. 9",
            "n against Vickers hardness",
            "n grows with hardness: shear-thickening (n > 1) above about 90 HV, Newtonian near 90 HV, and "
            "n < 0.4 for very soft materials (below about 50 HV).",
            [
                (
                    "hardness where the fitted line gives n = 1 / n = 0.4 (HV)",
                    f"{hv_at(1.0):.0f} / {hv_at(0.4):.0f}",
                ),
                ("slope dn/dlog10(HV)", f"{slope9:.2f}"),
                (
                    "exceptions to 'n > 1 exactly when HV > 90'",
                    ", ".join(f"{k} ({hard[k]:g} HV, n = {ns[k]})" for k in exceptions) or "none",
                ),
            ],
            "agrees" if slope9 > 0 and not exceptions else "differs",
            "The trend holds, but the paper's own Table 3 has exceptions to its 90 HV threshold (listed), "
            "and "
            "a straight line in log HV puts n = 1 elsewhere."
            if exceptions
            else "The trend and thresholds hold.",
            "",
            files("fig09"),
        )
    )

    # Fig. 10 ------------------------------------------------------------------------------
    r10 = res_a[("wall", "PP")]
    s10 = np.gradient(r10["restitution"], v_wide)
    values["fig10"] = dict(
        trend=_trend(v_wide, r10["restitution"]),
        e_low=float(r10["restitution"][0]),
        e_high=float(r10["restitution"][-1]),
        slope_ratio=float(s10[-1] / s10[0]),
    )
    v10 = values["fig10"]
    panels(
        out / "figures/fig10.png",
        [
            dict(
                title="4-mm polypropylene on the SS plate, mu = 5.39e3, n = 0.21",
                xlabel="impact velocity $v_0$ (m/s)",
                ylabel="coefficient of restitution $e$ (-)",
                lines=[dict(x=v_wide, y=r10["restitution"], label="ours (Section 5.1.2 parameters)")],
            )
        ],
        title="Fig. 10: polypropylene, restitution rising with v0",
        note="PP's elastic constants and density are ASSUMED (E = 1.5 GPa, nu = 0.42, rho = 905 kg/m^3); "
        "the paper "
        "gives only 4 mm and about 48 HV. The paper's measured points are not in the paper.",
    )
    _write_csv(
        out / "data/fig10.csv",
        "Fig. 10: PP on the SS plate (assumed PP constants).",
        _long({"PP": r10}, ("restitution", "contact_time")),
    )
    checks.append(
        Check(
            "Fig. 10",
            "polypropylene (n = 0.21): restitution against v0",
            "Restitution rises with v0, falls steeply as v0 → 0 and levels off at high v0.",
            [
                ("trend; e(0.05), e(3.0)", f"{_word(v10['trend'])}; {v10['e_low']:.4f}, {v10['e_high']:.4f}"),
                ("slope at 3 m/s / slope at 0.05 m/s", f"{v10['slope_ratio']:.3f}"),
            ],
            "agrees" if v10["trend"] == 1 and v10["slope_ratio"] < 0.2 else "differs",
            "The curve rises, steeply at low v0 and flattening at high v0 (n < 0.4: Λ ∝ v0^(n-0.4) falls)."
            if v10["trend"] == 1
            else "The curve does not rise (see numbers).",
            "The level of e depends on the assumed PP constants; the rising trend does not (it follows "
            "from n < 0.4).",
            files("fig10"),
        )
    )

    # Fig. 11 ------------------------------------------------------------------------------
    values["fig11"], specs, ok11 = {}, [], True
    for i, k in enumerate(("SS", "BR", "LE")):
        entry = {}
        for name in ("ours", "KK", "TS"):
            r, h = res_b[("fig11", name, k)], traj[("fig11", name, k)]
            tc, tr = float(r["contact_time"][0]), float(r["repulsive_time"][0])
            entry[name] = dict(
                restitution=float(r["restitution"][0]),
                attractive_fraction=(tc - tr) / tc,
                max_attractive_force=float(max(h["force"].max(), 0.0)),
                max_repulsive_force=float(r["max_force"][0]),
                max_overlap=float(r["max_overlap"][0]),
                velocity_lost=float(r["restitution_no_attraction"][0] - r["restitution"][0]),
            )
        values["fig11"][k] = entry
        # SS and BR: ours attracts for a shorter part of the contact; lead: "similar" (within 30%).
        # All three: ours' peak attractive force at most half of KK's and TS's.
        if k == "LE":
            ok11 &= all(
                abs(entry["ours"]["attractive_fraction"] / entry[n]["attractive_fraction"] - 1) < 0.3
                for n in ("KK", "TS")
            )
        else:
            ok11 &= all(
                entry["ours"]["attractive_fraction"] < entry[n]["attractive_fraction"] for n in ("KK", "TS")
            )
        ok11 &= all(
            entry["ours"]["max_attractive_force"] <= 0.5 * entry[n]["max_attractive_force"]
            for n in ("KK", "TS")
        )
        for row, (field, label, scale) in enumerate(
            (
                ("overlap", "overlap δ (µm)", 1e6),
                ("velocity", "v / v0 (-)", 1 / _FIG11_V0),
                ("force", "force F (N)", 1.0),
            )
        ):
            specs.append(
                dict(
                    title=f"({'abc'[i]}) {table2[k].name}" if row == 0 else "",
                    xlabel="time (µs)",
                    ylabel=label,
                    lines=[
                        dict(
                            x=traj[("fig11", n, k)]["t"] * 1e6,
                            y=traj[("fig11", n, k)][field] * scale,
                            label=n,
                            **_MODEL_STYLE[n],
                        )
                        for n in ("ours", "KK", "TS")
                    ],
                    hlines=[(0.0, None)] if field != "overlap" else [],
                    legend="best" if row == 0 else False,
                )
            )
    # Panels column-major: one column per material.
    order = [specs[3 * c + r] for r in range(3) for c in range(3)]
    panels(
        out / "figures/fig11.png",
        order,
        title=f"Fig. 11: overlap, velocity and force against time, particle/particle at v0 = {_FIG11_V0} m/s",
        note=assumed_note + " F > 0 is attractive.",
        ncols=3,
    )
    _write_csv(
        out / "data/fig11.csv",
        "Fig. 11: histories (SI), particle/particle. Assumed sphere properties; KK/TS stand-ins.",
        {
            "series": sum(([f"{k} {n}"] * 600 for k in ("SS", "BR", "LE") for n in ("ours", "KK", "TS")), []),
            **{
                col: np.concatenate(
                    [traj[("fig11", n, k)][field] for k in ("SS", "BR", "LE") for n in ("ours", "KK", "TS")]
                )
                for col, field in (
                    ("t_s", "t"),
                    ("overlap_m", "overlap"),
                    ("velocity_m_s", "velocity"),
                    ("force_N", "force"),
                )
            },
        },
    )
    v11 = values["fig11"]
    checks.append(
        Check(
            "Fig. 11",
            "overlap, velocity and force histories for SS, BR and LE, ours against KK and TS",
            "The models agree for the nearly elastic SS and part for BR and LE. KK and TS end with an "
            "attractive "
            "force that slows the rebound; ours attracts for a shorter time (SS, BR; for lead the durations "
            "are similar), its velocity levels off, and its peak attractive force is much lower.",
            [
                (
                    f"{k}: attractive fraction of contact ours / KK / TS",
                    " / ".join(f"{v11[k][n]['attractive_fraction']:.3f}" for n in ("ours", "KK", "TS")),
                )
                for k in v11
            ]
            + [
                (
                    f"{k}: peak attractive force ours / KK / TS (N)",
                    " / ".join(f"{v11[k][n]['max_attractive_force']:.3g}" for n in ("ours", "KK", "TS")),
                )
                for k in v11
            ]
            + [
                (
                    f"{k}: rebound velocity lost while attracting, ours / KK / TS (v/v0)",
                    " / ".join(f"{v11[k][n]['velocity_lost']:.2e}" for n in ("ours", "KK", "TS")),
                )
                for k in v11
            ]
            + [
                (
                    f"{k}: max overlap KK/ours, TS/ours",
                    f"{v11[k]['KK']['max_overlap'] / v11[k]['ours']['max_overlap']:.3f}, "
                    f"{v11[k]['TS']['max_overlap'] / v11[k]['ours']['max_overlap']:.3f}",
                )
                for k in v11
            ],
            "agrees" if ok11 else "differs",
            "For SS and BR ours has the shortest attractive phase, for lead a similar one (within 30%), and "
            "everywhere at most half the peak attractive force of KK and TS."
            if ok11
            else (
                "At least one of: a shorter attractive phase (SS, BR), a similar one (LE, within 30%), a "
                "peak attractive force at most half of KK's and TS's, fails (see numbers)."
            ),
            "Depends on the assumed sphere properties and on the KK/TS stand-ins (the paper's KK/TS "
            "parameters are not given).",
            files("fig11"),
        )
    )

    # Fig. 12 ------------------------------------------------------------------------------
    curves = model_curves("BR")
    mass = float(pp["BR"].mass)
    base = curves["ours"]
    identity = max(
        float(
            np.max(
                np.abs(
                    c["impulse_repulsive"] - c["impulse_attractive"] - mass * c["v0"] * (1 + c["restitution"])
                )
                / (mass * c["v0"])
            )
        )
        for c in curves.values()
    )
    att = {n: curves["ours"]["impulse_attractive"] / curves[n]["impulse_attractive"] for n in ("KK", "TS")}
    rep = {n: curves[n]["impulse_repulsive"] / base["impulse_repulsive"] for n in ("KK", "TS")}
    values["fig12"] = dict(
        curves={
            n: {f: c[f] for f in ("v0", "impulse_repulsive", "impulse_attractive", "restitution")}
            for n, c in curves.items()
        },
        mass=mass,
        identity_residual=identity,
        attractive_ratio={n: (float(np.median(r)), float(np.max(r))) for n, r in att.items()},
        repulsive_ratio={n: (float(np.min(r)), float(np.max(r))) for n, r in rep.items()},
    )
    v12 = values["fig12"]
    panels(
        out / "figures/fig12.png",
        [
            dict(
                title=f"({'ab'[j]}) {word} impulse",
                xlabel="impact velocity $v_0$ (m/s)",
                ylabel=f"$P_n^{{{tag}}}$ (N s)",
                lines=[dict(x=grid["BR"], y=c[field], label=n, **_MODEL_STYLE[n]) for n, c in curves.items()],
                yscale="log" if field == "impulse_attractive" else "linear",
            )
            for j, (word, tag, field) in enumerate(
                (("repulsive", "rep", "impulse_repulsive"), ("attractive", "att", "impulse_attractive"))
            )
        ],
        title="Fig. 12: normal impulse against v0, two brass spheres",
        note=assumed_note,
    )
    _write_csv(
        out / "data/fig12.csv",
        "Fig. 12: impulses (N s), brass particle/particle. Assumed sphere properties; KK/TS stand-ins.",
        _long({n: c for n, c in curves.items()}, ("impulse_repulsive", "impulse_attractive", "restitution")),
    )
    att_ok = all(v12["attractive_ratio"][n][1] < 0.5 for n in ("KK", "TS"))
    rep_off = max(abs(x - 1) for n in ("KK", "TS") for x in v12["repulsive_ratio"][n])
    ok12 = att_ok and rep_off < 0.1
    if ok12:
        why12 = (
            "Ours has less than half the attractive impulse of KK and TS at every velocity, with "
            "repulsive impulses within 10%."
        )
    elif att_ok:
        why12 = (
            "In part. P_att holds: ours is at most "
            f"{max(v12['attractive_ratio'][n][1] for n in ('KK', 'TS')):.2g} of "
            f"KK's and TS's. P_rep differs by up to {rep_off:.0%} (our threshold for 'similar' is 10%), "
            "at the ends "
            "of the range, where the KK/TS stand-ins, which cannot follow our model's trend, give a "
            "different restitution."
        )
    else:
        why12 = (
            "Ours does not have less than half the attractive impulse of KK and TS at every velocity "
            "(see numbers)."
        )
    checks.append(
        Check(
            "Fig. 12",
            "repulsive and attractive impulse against v0, brass particle/particle",
            "P_rep is similar for all three models; P_att is much smaller with ours than with KK and TS.",
            [
                ("P_att ours/KK: median, max", "{:.3g}, {:.3g}".format(*v12["attractive_ratio"]["KK"])),
                ("P_att ours/TS: median, max", "{:.3g}, {:.3g}".format(*v12["attractive_ratio"]["TS"])),
                ("P_rep KK/ours: min, max", "{:.4f}, {:.4f}".format(*v12["repulsive_ratio"]["KK"])),
                ("P_rep TS/ours: min, max", "{:.4f}, {:.4f}".format(*v12["repulsive_ratio"]["TS"])),
                ("max |P_rep - P_att - m* v0 (1 + e)| / (m* v0), every point", f"{identity:.1e}"),
            ],
            "agrees" if ok12 else "differs",
            why12,
            "Depends on the assumed brass spheres and on the KK/TS stand-ins.",
            files("fig12"),
        )
    )

    # The stand-ins themselves -------------------------------------------------------------
    values["stand_ins"] = {
        name: dict(
            materials=list(pp),
            damping=np.asarray(fits[name].model.damping),
            converged=np.asarray(fits[name].converged),
            rms=np.asarray(fits[name].rms),
            fit_v0={k: fit_v[k] for k in pp},
        )
        for name in ("KK", "TS")
    }
    values["fig_pp_fit_data"] = {k: res_a[("fit", k)]["restitution"] for k in pp}

    step("writing report.md and report.html")
    seconds = time.perf_counter() - start
    result = Reproduction(checks=checks, values=values, assumptions=ASSUMPTIONS, out=out, seconds=seconds)
    write_reports(result, stand_in_table(result))
    return result


def stand_in_table(result: Reproduction) -> list[tuple[str, ...]]:
    """Rows (model, dataset, damping in SI, converged, RMS of e) describing the KK/TS stand-ins."""
    rows = []
    for name, unit in (("KK", "N s m^-3/2"), ("TS", "N s m^-5/4")):
        s = result.values["stand_ins"][name]
        labels = [f"{k} particle/particle, Table 2 range" for k in s["materials"]]
        labels += [f"SS, e = {e} at {_FIG2_V0} m/s (Fig. 2)" for e in _FIG2_LEVELS]
        for i, label in enumerate(labels):
            rows.append(
                (
                    name,
                    label,
                    f"{s['damping'][i]:.5g} {unit}",
                    "yes" if s["converged"][i] else "NO",
                    f"{s['rms'][i]:.2e}",
                )
            )
    return rows
