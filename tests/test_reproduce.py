"""`jaxcontact reproduce`: the report's measured claims against independent computations (scipy
solves written from EQUATIONS.md, closed forms, conservation laws, the paper's own tables).

One reproduction (few points per curve) is shared by the whole module; the CLI test reuses its
compilations."""

import contextlib
import csv
import io
import math
import pathlib

import numpy as np
import pytest

from helpers import effective, reference_collision

DATA = pathlib.Path(__file__).parent.parent / "data"
POINTS = 24


def _rows(name):
    with (DATA / name).open(encoding="utf-8") as f:
        return {r["abbr"]: r for r in csv.DictReader(line for line in f if not line.startswith("#"))}


def _sphere(row):
    """(E, ν, ρ, R) from a table row, SI."""
    return (
        float(row["youngs_modulus_Pa"]),
        float(row["poisson_ratio"]),
        float(row["density_kg_m3"]),
        float(row["diameter_mm"]) / 2000,
    )


TABLE1, TABLE3, ASSUMED = (
    _rows("table1_materials.csv"),
    _rows("table3_particle_wall.csv"),
    _rows("assumed_properties.csv"),
)
PLATE = _sphere(TABLE1["SS"])[:2]


def _wall_reference(abbr, mu, n, v0, sphere=None):
    m, r, e = effective(sphere or _sphere(TABLE1[abbr]), PLATE)
    return reference_collision(m, 4 / 3 * e * math.sqrt(r), 4 * math.pi * mu, 1.5, 1.0, n, v0, rtol=1e-11)


def _pp(abbr):
    s = _sphere(ASSUMED[abbr])
    m, r, e = effective(s, s)
    return m, 4 / 3 * e * math.sqrt(r)


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    import jaxcontact as jc

    lines = []
    result = jc.reproduce(tmp_path_factory.mktemp("reproduce"), points=POINTS, progress=lines.append)
    assert len(lines) == 6 and lines[0].startswith("[1/6]")
    return result


def test_outputs_complete(reproduction):
    out = reproduction.out
    figures = [c.figure for c in reproduction.checks]
    assert figures == [f"Fig. {k}" for k in (2, 5, 6, 7, 8, 9, 10, 11, 12)]
    md = (out / "report.md").read_text(encoding="utf-8")
    page = (out / "report.html").read_text(encoding="utf-8")
    for check in reproduction.checks:
        assert check.verdict in ("agrees", "differs", "cannot be checked")
        assert check.measured and check.claim and check.why
        png, table = (out / f for f in check.files)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.with_suffix(".svg").is_file()
        with table.open(encoding="utf-8") as f:
            assert len(list(csv.reader(line for line in f if not line.startswith("#")))) > 1
        assert f"## {check.figure}: " in md and f"**Verdict: {check.verdict}.**" in md
        assert f"<h2>{check.figure}: " in page
    # Self-contained: every figure embedded, nothing linked.
    assert page.count("src='data:image/png;base64,") == len(figures)
    assert "src='figures/" not in page
    for text in (md, page):
        assert "ASSUMPTIONS" in text.upper() and "25.4 mm" in text and "E = 1.5 GPa" in text


def test_invariance_at_n_04(reproduction):
    """Fig. 8b: e is independent of v0 at n = 0.4 (eq. 8), checked with scipy at both ends."""
    v8 = reproduction.values["fig8"]
    assert v8["spread_n04"] < 1e-7
    for i in (0, -1):
        ref = _wall_reference("LCS", 1.35e5, 0.4, float(v8["invariance_v0"][i]))
        assert v8["invariance_e"][i] == pytest.approx(ref.restitution, abs=1e-6)  # the documented accuracy
    # Independently of us: the scipy restitutions at 0.01 and 10 m/s agree too.
    a, b = (_wall_reference("LCS", 1.35e5, 0.4, v).restitution for v in (0.01, 10.0))
    assert abs(a - b) < 1e-7


def test_trend_signs_per_material(reproduction):
    """Figs. 7 and 10: the sign of de/dv0 per material, from scipy solves at the ends of the range."""
    for abbr, trend in [(k, x["trend"]) for k, x in reproduction.values["fig7"].items()]:
        mu, n = float(TABLE3[abbr]["mu"]), float(TABLE3[abbr]["n_l"])
        low, high = (_wall_reference(abbr, mu, n, v).restitution for v in (0.8, 2.6))
        assert trend == np.sign(high - low) == -1
    pp = _sphere(ASSUMED["PP"])
    low, high = (_wall_reference("PP", 5.39e3, 0.21, v, sphere=pp).restitution for v in (0.05, 3.0))
    assert reproduction.values["fig10"]["trend"] == np.sign(high - low) == 1


def test_fig12_momentum_identity_every_point(reproduction):
    """P_rep - P_att = m*·v0·(1 + e), with m* from the assumed brass spheres' raw properties."""
    v12 = reproduction.values["fig12"]
    mass, _ = _pp("BR")
    assert v12["mass"] == pytest.approx(mass, rel=1e-12)
    for c in v12["curves"].values():
        lhs = c["impulse_repulsive"] - c["impulse_attractive"]
        np.testing.assert_allclose(lhs, mass * c["v0"] * (1 + c["restitution"]), rtol=1e-9)
        assert c["v0"].size == POINTS


def test_fig12_impulses_against_scipy(reproduction):
    """The impulses and their ratio ours/KK at two velocities, against scipy with the same damping."""
    v12, stand = reproduction.values["fig12"], reproduction.values["stand_ins"]
    mass, stiffness = _pp("BR")
    kk = float(stand["KK"]["damping"][stand["KK"]["materials"].index("BR")])
    for i in (0, POINTS - 1):
        v0 = float(v12["curves"]["ours"]["v0"][i])
        ours = reference_collision(mass, stiffness, 4 * math.pi * 2.75e6, 1.5, 1.0, 0.96, v0, rtol=1e-11)
        theirs = reference_collision(mass, stiffness, kk, 1.5, 0.5, 1.0, v0, rtol=1e-11)
        for name, ref in (("ours", ours), ("KK", theirs)):
            c = v12["curves"][name]
            assert c["impulse_repulsive"][i] == pytest.approx(ref.impulse_repulsive, rel=1e-6)
            # Absolute, at the documented accuracy (1e-6) of the momentum m*·v0: ours' is tiny.
            assert c["impulse_attractive"][i] == pytest.approx(ref.impulse_attractive, abs=1e-6 * mass * v0)
        ratio = v12["curves"]["ours"]["impulse_attractive"][i] / v12["curves"]["KK"]["impulse_attractive"][i]
        assert ratio == pytest.approx(ours.impulse_attractive / theirs.impulse_attractive, rel=0.05, abs=1e-4)
    assert v12["attractive_ratio"]["KK"][1] < 1


def test_stand_ins_are_least_squares_optima(reproduction):
    """The calibrated TS and KK damping for brass minimise the paper's terminal-velocity misfit
    Σ(v_end + e·v0)² to our model's curve, as scipy solves at ±1% of it show; and the Fig. 2 TS
    damping is Tsuji's closed form."""
    stand = reproduction.values["stand_ins"]
    mass, stiffness = _pp("BR")
    v = stand["KK"]["fit_v0"]["BR"]
    target = reproduction.values["fig_pp_fit_data"]["BR"]
    for name, beta in (("KK", 0.5), ("TS", 0.25)):
        c = float(stand[name]["damping"][stand[name]["materials"].index("BR")])
        assert bool(stand[name]["converged"][stand[name]["materials"].index("BR")])

        def misfit(damping, beta=beta):
            e = [
                reference_collision(mass, stiffness, damping, 1.5, beta, 1.0, x, rtol=1e-10).restitution
                for x in v
            ]
            return np.sum((v * (np.array(e) - target)) ** 2)

        best = misfit(c)
        assert best < misfit(1.01 * c) and best < misfit(0.99 * c)
    # Tsuji: α_d = √5·(-ln e)/√(π² + ln² e), C = α_d·√(m*·K), for the assumed SS spheres.
    mass, stiffness = _pp("SS")
    for e, value in reproduction.values["fig2"]["TS closed form"].items():
        alpha_d = math.sqrt(5) * -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
        assert value == pytest.approx(alpha_d * math.sqrt(mass * stiffness), rel=1e-12)
        # The fit, by exact derivatives of a tight solve, lands on the closed form.
        assert reproduction.values["fig2"][f"TS e={e}"]["damping"] == pytest.approx(value, rel=1e-8)
    # Every KK and TS stand-in fit converges by the strict test (no allowance for derivative error).
    for name in ("KK", "TS"):
        assert all(bool(c) for c in stand[name]["converged"]), (name, stand[name]["converged"])


def test_fig2_attractive_fraction_against_scipy(reproduction):
    mass, stiffness = _pp("SS")
    entry = reproduction.values["fig2"]["KK e=0.5"]
    ref = reference_collision(mass, stiffness, entry["damping"], 1.5, 0.5, 1.0, 1.0, rtol=1e-11)
    assert ref.restitution == pytest.approx(0.5, abs=1e-6)
    assert entry["attractive_fraction"] == pytest.approx(1 - ref.repulsive_time / ref.contact_time, abs=1e-6)
    assert reproduction.values["fig2"]["KK e=1.0"]["attractive_fraction"] == 0.0


def test_fig8_crossing_velocity(reproduction):
    """The large-n curves cross near the reported velocity (the paper's v_y): scipy's curves change
    order across it."""
    for (n1, n2), v in reproduction.values["fig8"]["crossings"].items():
        if (n1, n2) != (1.72, 2.0):
            continue
        below = [_wall_reference("LCS", 1.35e5, n, v - 0.1).restitution for n in (n1, n2)]
        above = [_wall_reference("LCS", 1.35e5, n, v + 0.1).restitution for n in (n1, n2)]
        assert below[1] > below[0] and above[1] < above[0]
        assert 1.1 < v < 1.5


def test_fig9_from_the_tables(reproduction):
    hv = {k: float(r["hardness_vickers"]) for k, r in TABLE1.items()} | {"PP": 48.0}
    n = {k: float(TABLE3[k]["n_l"]) for k in hv}
    slope, intercept = np.polyfit(np.log10(list(hv.values())), list(n.values()), 1)
    v9 = reproduction.values["fig9"]
    assert v9["hv_at_n1"] == pytest.approx(10 ** ((1 - intercept) / slope), rel=1e-9)
    assert v9["exceptions"] == [k for k in hv if (hv[k] > 90) != (n[k] > 1)] == ["Al"]


def test_cli_reproduce_and_help(reproduction, tmp_path):
    from jaxcontact._cli import build_parser, main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        assert main(["reproduce", "--out", str(tmp_path), "--points", str(POINTS)]) == 0
    text = out.getvalue()
    assert "Assumptions" in text and "25.4 mm" in text
    for check in reproduction.checks:
        assert f"{check.figure:8s} {check.verdict}" in text
    assert "[6/6]" in err.getvalue()
    assert (tmp_path / "report.html").is_file()
    helps = build_parser().format_help()
    for command in ("demo", "fit", "curve", "reproduce", "generate"):
        assert command in helps
