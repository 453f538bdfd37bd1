"""The computations every figure draws on: the materials, contacts and velocity grids (`Setup`), the
KK and TS stand-ins (`StandIns`), and the two batched solve stages and the histories (`Stages`).

Stage A holds everything with the paper's own model; the KK/TS stand-ins are calibrated to its
Table 2 curves; stage B holds the stand-ins' curves and the single collisions of Figs. 2 and 11.
Both stages are laid out first (stage B names its stand-ins before they exist) so that their common
padded size, and with it one compilation, follows from the rows actually requested.
"""

from collections.abc import Callable
import dataclasses

import equinox as eqx
import numpy as np

from ..._inference.calibrate import calibrate_batch, starting_model
from ..._inference.calibration import Calibration
from ..._physics.contact import Contact
from ..._physics.materials import assumed_materials, Material, materials
from ..._physics.models import AbstractForceModel, KuwabaraKono, NonNewtonianDashpot, PowerLaw, Tsuji
from ..._physics.paper import particle_particle_parameters, particle_wall_parameters, TableParameters
from ..._util.lookup import Lookup
from .assumptions import FIG2_LEVELS, FIG2_V0, FIG11_V0, FIT_POINTS, LE_VMIN
from .rows import History, padded_size, Rows, Series, StandIn

PARTICLE_PARTICLE = ("SS", "BR", "LE", "Al")
"""The Table 2 spheres the figures use (assumed 1-inch spheres)."""
STAND_INS = (("KK", KuwabaraKono), ("TS", Tsuji))
"""The models the paper compares with, by the names the figures use."""
LCS = (1.35e5, 1.72)
"""Table 3's (μ in N m⁻¹ (m/s)^-n, n) of low carbon steel, varied in Fig. 8."""
FIG8A_MU = (1e3, 1e4, 5e4, 1.35e5, 3e5, 1e6)
"""Fig. 8a: the values of μ (N m⁻¹ (m/s)^-n), at n = 1.72."""
FIG8B_N = (0.2, 0.4, 0.8, 1.0, 1.5, 1.72, 2.0, 2.5, 3.0)
"""Fig. 8b: the values of n, at μ = 1.35e5."""
ELASTIC = PowerLaw(1.5, 0.5, 1.0, 0.0)
"""e = 1 in Fig. 2: the Hertz contact both KK and TS reduce to without damping."""
HISTORY_SAMPLES = 600
"""Samples per history (Figs. 2 and 11)."""


@dataclasses.dataclass(frozen=True)
class Setup:
    """The reproduction's inputs: the paper's tables, the contacts and the velocity grids.

    **Fields:**

    - `points`: velocities per curve.
    - `table1`, `table2`, `table3`: the paper's Tables 1-3 ([`materials`][jaxcontact.materials],
        [`particle_particle_parameters`][jaxcontact.particle_particle_parameters],
        [`particle_wall_parameters`][jaxcontact.particle_wall_parameters]).
    - `polypropylene`: the PP sphere (assumed constants).
    - `pp`: the particle/particle contacts of `PARTICLE_PARTICLE` (assumed spheres); `wall`: every
        Table 1 sphere and PP on the SS 304 plate.
    - `grid`: the Table 2 velocity range of each particle/particle sphere, `points` velocities (m/s);
        `fit_v0`: the same range, `FIT_POINTS` velocities (what the stand-ins are fitted to).
    - `v_wall` (0.8-2.6 m/s), `v_wide` (0.05-3 m/s): the particle/wall grids, `points` each;
        `v_invariance`: 25 velocities over 0.01-10 m/s (Fig. 8b at n = 0.4).
    """

    points: int
    table1: Lookup[Material]
    table2: Lookup[TableParameters]
    table3: Lookup[TableParameters]
    polypropylene: Material
    pp: Lookup[Contact]
    wall: Lookup[Contact]
    grid: Lookup[np.ndarray]
    fit_v0: Lookup[np.ndarray]
    v_wall: np.ndarray
    v_wide: np.ndarray
    v_invariance: np.ndarray

    def ours(self, abbr: str) -> NonNewtonianDashpot:
        """Our model for the particle/particle sphere `abbr` (Table 2)."""
        return self.table2[abbr].model()


def make_setup(points: int) -> Setup:
    """The reproduction's inputs.

    **Arguments:**

    - `points`: velocities per curve.

    **Returns:**

    The `Setup`: the paper's tables, the contacts (SI units) and the velocity grids (m/s).
    """
    table1, table2 = materials(), particle_particle_parameters()
    assumed, plate = assumed_materials("particle/particle"), table1["SS"]
    polypropylene = assumed_materials("particle/wall")["PP"]
    wall = {k: Contact.sphere_wall(m, plate) for k, m in table1.items()}
    wall["PP"] = Contact.sphere_wall(polypropylene, plate)
    ranges = {k: (table2[k].v_min or LE_VMIN, table2[k].v_max) for k in PARTICLE_PARTICLE}
    return Setup(
        points=points,
        table1=table1,
        table2=table2,
        table3=particle_wall_parameters(),
        polypropylene=polypropylene,
        pp=Lookup((k, Contact.sphere_sphere(assumed[k], assumed[k])) for k in PARTICLE_PARTICLE),
        wall=Lookup(wall),
        grid=Lookup((k, np.linspace(*r, points)) for k, r in ranges.items()),
        fit_v0=Lookup((k, np.linspace(*r, FIT_POINTS)) for k, r in ranges.items()),
        v_wall=np.linspace(0.8, 2.6, points),
        v_wide=np.linspace(0.05, 3.0, points),
        v_invariance=np.geomspace(0.01, 10.0, 25),
    )


class StandIns(eqx.Module):
    """The KK and TS stand-ins: one batched calibration per model, to the same datasets.

    **Fields:**

    - `datasets`: what each fit is calibrated to, in order: the particle/particle spheres (our
        Table 2 curve over `fit_v0`), then the Fig. 2 restitution levels (SS spheres at `FIG2_V0`).
    - `kk`, `ts`: the batched [`Calibration`][jaxcontact.Calibration]s, one fit per dataset
        (damping in SI units; their data, `v0` and `restitution`, are what they were fitted to).
    """

    datasets: tuple
    kk: Calibration
    ts: Calibration

    def calibration(self, name: str) -> Calibration:
        """The batched calibration of `"KK"` or `"TS"`."""
        return {"KK": self.kk, "TS": self.ts}[name]

    def fit(self, name: str, dataset) -> Calibration:
        """The calibration of model `name` to one dataset (a sphere abbreviation or a Fig. 2 level)."""
        return self.calibration(name)[self.datasets.index(dataset)]

    def model(self, ref: StandIn) -> AbstractForceModel:
        """The calibrated model a `StandIn` names."""
        return self.fit(ref.model, ref.dataset).model

    def table(self) -> list[tuple[str, ...]]:
        """One row (model, dataset, damping in SI units, converged, RMS of e) per fit, as text."""
        rows = []
        for name, unit in (("KK", "N s m^-3/2"), ("TS", "N s m^-5/4")):
            cal = self.calibration(name)
            damping, converged, rms = (np.asarray(x) for x in (cal.model.damping, cal.converged, cal.rms))
            for i, dataset in enumerate(self.datasets):
                if isinstance(dataset, str):
                    label = f"{dataset} particle/particle, Table 2 range"
                else:
                    label = f"SS, e = {dataset} at {FIG2_V0} m/s (Fig. 2)"
                converged_text = "yes" if converged[i] else "NO"
                rows.append((name, label, f"{damping[i]:.5g} {unit}", converged_text, f"{rms[i]:.2e}"))
        return rows


def calibrate_stand_ins(setup: Setup, fit_curves: dict) -> StandIns:
    """Calibrate KK and TS (batched Levenberg-Marquardt, the paper's terminal-velocity misfit) to our
    Table 2 curves and to the Fig. 2 levels.

    **Arguments:**

    - `setup`: the `Setup`.
    - `fit_curves`: our model's `Series` over `setup.fit_v0[abbr]`, by sphere abbreviation.

    **Returns:**

    The `StandIns`: one batched calibration per model, one fit per dataset (damping in SI units).
    """
    ss = setup.pp["SS"]
    data = [(setup.pp[k], setup.fit_v0[k], fit_curves[k].restitution) for k in PARTICLE_PARTICLE]
    data += [(ss, np.array([FIG2_V0]), np.array([e])) for e in FIG2_LEVELS]
    fits = []
    for _, cls in STAND_INS:
        fits.append(
            calibrate_batch(
                [starting_model(cls, c, v, e) for c, v, e in data],
                [c for c, _, _ in data],
                [v for _, v, _ in data],
                [e for _, _, e in data],
                method="lm",
                # Tight (the tolerances are traced, so this costs steps, not a compilation): Tsuji's
                # fitted damping then matches its closed form to 1e-8.
                tol=1e-10,
                rtol=1e-11,
                atol=1e-13,
            )
        )
    return StandIns(datasets=PARTICLE_PARTICLE + FIG2_LEVELS, kk=fits[0], ts=fits[1])


def stage_a(s: Setup) -> Rows:
    """Everything with the paper's own model: the stand-ins' fit data, the Table 2 and Table 3
    curves, and Fig. 8's variations of LCS."""
    a = Rows()
    for k in PARTICLE_PARTICLE:
        a.add(("fit", k), s.ours(k), s.pp[k], s.fit_v0[k])
        a.add(("pp", k), s.ours(k), s.pp[k], s.grid[k])
    for k, contact in s.wall.items():
        a.add(("wall", k), s.table3[k].model(), contact, s.v_wide if k == "PP" else s.v_wall)
    for mu in FIG8A_MU:
        a.add(("8a", mu), NonNewtonianDashpot(mu, LCS[1]), s.wall["LCS"], s.v_wide)
    for n in FIG8B_N:
        a.add(("8b", n), NonNewtonianDashpot(LCS[0], n), s.wall["LCS"], s.v_wide)
    a.add(("invariance",), NonNewtonianDashpot(LCS[0], 0.4), s.wall["LCS"], s.v_invariance)
    return a


def stage_b(s: Setup) -> tuple[Rows, Rows]:
    """The KK/TS curves and the single collisions of Figs. 2 and 11 (`StandIn`s: laid out before
    the stand-ins are calibrated), and those single collisions again, for their histories."""
    singles = [
        (("fig2", name, e), StandIn(name, e), s.pp["SS"], FIG2_V0)
        for name, _ in STAND_INS
        for e in FIG2_LEVELS
    ]
    singles.append((("fig2", "elastic"), ELASTIC, s.pp["SS"], FIG2_V0))
    for k in ("SS", "BR", "LE"):
        for name, model in (("ours", s.ours(k)), ("KK", StandIn("KK", k)), ("TS", StandIn("TS", k))):
            singles.append((("fig11", name, k), model, s.pp[k], FIG11_V0))
    b, histories = Rows(), Rows()
    for k in PARTICLE_PARTICLE:
        for name, _ in STAND_INS:
            b.add(("pp", name, k), StandIn(name, k), s.pp[k], s.grid[k])
    for request in singles:
        b.add(*request)
        histories.add(*request)
    return b, histories


class ModelCurves(eqx.Module):
    """One particle/particle sphere's curves over its Table 2 range: `ours`, `kk`, `ts` (`Series`)."""

    ours: Series
    kk: Series
    ts: Series

    def items(self) -> tuple[tuple[str, Series], ...]:
        """(name, curve) pairs in the figures' order: ours, KK, TS."""
        return (("ours", self.ours), ("KK", self.kk), ("TS", self.ts))


@dataclasses.dataclass(frozen=True)
class Stages:
    """Everything computed, with accessors by what the figures ask for.

    **Fields:**

    - `setup`: the `Setup`; `stand_ins`: the `StandIns`.
    - `a`, `b`: each stage's `Series` by request key; `histories`: the `History` of each single
        collision of Figs. 2 and 11, by the same keys as in `b`.
    """

    setup: Setup
    stand_ins: StandIns
    a: dict
    b: dict
    histories: dict

    def curves(self, abbr: str) -> ModelCurves:
        """Ours, KK and TS over the Table 2 range of the particle/particle sphere `abbr`."""
        return ModelCurves(self.a["pp", abbr], self.b["pp", "KK", abbr], self.b["pp", "TS", abbr])

    def wall(self, abbr: str) -> Series:
        """Our model (Table 3) for the sphere `abbr` on the SS plate."""
        return self.a["wall", abbr]

    def mu_varied(self, mu: float) -> Series:
        """Fig. 8a: LCS on the plate with μ = `mu` (one of `FIG8A_MU`)."""
        return self.a["8a", mu]

    def n_varied(self, n: float) -> Series:
        """Fig. 8b: LCS on the plate with n = `n` (one of `FIG8B_N`)."""
        return self.a["8b", n]

    def invariance(self) -> Series:
        """Fig. 8b at n = 0.4 over 0.01-10 m/s."""
        return self.a[("invariance",)]

    def fig2(self, name: str, e: float) -> tuple[Series, History]:
        """The Fig. 2 collision of `"KK"` or `"TS"` at restitution level `e` (1: the elastic one)."""
        key = ("fig2", "elastic") if e == 1.0 else ("fig2", name, e)
        return self.b[key], self.histories[key]

    def fig11(self, name: str, abbr: str) -> tuple[Series, History]:
        """The Fig. 11 collision of `"ours"`, `"KK"` or `"TS"` for the sphere `abbr`."""
        return self.b["fig11", name, abbr], self.histories["fig11", name, abbr]


def run_stages(setup: Setup, step: Callable[[str], None]) -> Stages:
    """Lay out both stages, pick their common padded size, run stage A, calibrate the stand-ins,
    then run stage B and the histories.

    **Arguments:**

    - `setup`: the `Setup`.
    - `step`: called with a progress line before each of the four computations.

    **Returns:**

    The `Stages`: every `Series` and `History` (SI units) and the `StandIns`.
    """
    a, (b, history_rows) = stage_a(setup), stage_b(setup)
    size = padded_size(len(a), len(b))  # one size for both stages: one compilation
    step("non-Newtonian dashpot: Table 2 and Table 3 curves (one batched solve; compiles first)")
    res_a = a.collide(size)
    step("KK and TS stand-ins: calibrated to our model's Table 2 curves (batched Levenberg-Marquardt)")
    stand_ins = calibrate_stand_ins(setup, {k: res_a["fit", k] for k in PARTICLE_PARTICLE})
    step("KK and TS curves and the Fig. 2 / Fig. 11 collisions (same compiled solve)")
    res_b = b.collide(size, stand_ins.model)
    step("force, overlap and velocity histories for Figs. 2 and 11 (one batched call)")
    histories = history_rows.trajectories(HISTORY_SAMPLES, stand_ins.model)
    return Stages(setup, stand_ins, res_a, res_b, histories)
