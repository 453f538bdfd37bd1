"""`jaxcontact reproduce`: the report's verdicts against the paper's claims (decided from its tables,
its stated facts and scipy),
each figure's pure `verdict` on synthetic values, and the measured numbers against independent
computations (scipy solves written from EQUATIONS.md, closed forms, quadratures of `trajectory`,
direct `collide` calls, the paper's own tables).

One reproduction (few points per curve) is shared by the whole module; the CLI test reuses its
compilations. (The momentum identity P_rep - P_att = m*·v0·(1 + e) holds by construction of the
impulses and is tested in test_closed_forms.py; here the impulses are checked by quadrature.)"""

import contextlib
import csv
import io
import math
import pathlib

import numpy as np
import pytest

from helpers import effective, reference_collision
import jaxcontact as jc
from jaxcontact._apps.reproduce import fig02, fig05, fig06, fig07, fig08, fig09, fig10, fig11, fig12

DATA = pathlib.Path(__file__).parent.parent / "jaxcontact" / "data"
POINTS = 24
UNITS = {u.FIGURE: u for u in (fig02, fig05, fig06, fig07, fig08, fig09, fig10, fig11, fig12)}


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


# ---------------------------------------------------------------------------------------------
# The report


def test_outputs_complete(reproduction):
    out = reproduction.out
    figures = [c.figure for c in reproduction.checks]
    assert figures == [f"Fig. {k}" for k in (2, 5, 6, 7, 8, 9, 10, 11, 12)]
    md = (out / "report.md").read_text(encoding="utf-8")
    page = (out / "report.html").read_text(encoding="utf-8")
    for check in reproduction.checks:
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


def _r_squared(x, y):
    """R² of the least-squares line through (x, y)."""
    x, y = np.asarray(x), np.asarray(y)
    fit = np.polyval(np.polyfit(x, y, 1), x)
    return 1 - np.sum((y - fit) ** 2) / np.sum((y - y.mean()) ** 2)


def _attractive_fraction(ref):
    return 1 - ref.repulsive_time / ref.contact_time


def _expected_verdicts(reproduction):
    """Each figure's verdict as the paper's claim (each unit's CLAIM, /work/shared/paper/EQUATIONS.md)
    decides it: from the paper's tables, the facts it states (eq. 8: e does not depend on v0 at
    n = 0.4, rises below and falls above; Λ ∝ μ and e falls as Λ grows) and scipy solves written
    from EQUATIONS.md, never from the reproduction's own `verdict` functions. The KK and TS stand-ins'
    damping (the paper does not give its own) is the reproduction's; that they are least-squares
    optima is tested below. Each claim is checked at the ends of its velocity range, where the
    margins are widest."""
    stand = reproduction.values.stand_ins
    expected = {}
    # Fig. 2: KK (β = 1/2) and TS (β = 1/4) damp as δ^β with β < α = 3/2, so near δ = 0 the dashpot
    # outweighs the spring and every damped contact turns attractive before it ends, the more so the
    # heavier the damping; the elastic contact (no dashpot) never attracts.
    mass, stiffness = _pp("SS")
    holds = True
    for name, levels, beta in (
        ("KK", reproduction.values.fig02.kk, 0.5),
        ("TS", reproduction.values.fig02.ts, 0.25),
    ):
        fractions = []
        for e, level in zip(fig02.LEVELS[1:], levels[1:], strict=True):
            ref = reference_collision(mass, stiffness, level.damping, 1.5, beta, 1.0, 1.0, rtol=1e-10)
            assert ref.restitution == pytest.approx(e, abs=1e-6), (name, e)  # the level is reached
            fractions.append(_attractive_fraction(ref))
        holds &= all(f > 0 for f in fractions) and bool(np.all(np.diff(fractions) > 0))
    expected["Fig. 2"] = "agrees" if holds else "differs"
    # Fig. 5: the paper gives neither its measured points nor its KK/TS parameters.
    expected["Fig. 5"] = "cannot be checked"
    # Fig. 6: our repulsive time falls with v0, KK's and TS's are shorter, the times until δ = 0
    # agree within 10 % (`CONTACT_TIME_TOLERANCE`).
    holds = True
    for x in reproduction.values.fig06.materials:
        mass, stiffness = _pp(x.abbr)
        ours = jc.particle_particle_parameters()[x.abbr]
        times = []
        for v0 in (float(x.curves.ours.v0[0]), float(x.curves.ours.v0[-1])):
            refs = [
                reference_collision(mass, stiffness, 4 * math.pi * ours.mu, 1.5, 1.0, ours.n, v0, rtol=1e-10),
                reference_collision(
                    mass, stiffness, _damping(stand, "KK", x.abbr), 1.5, 0.5, 1.0, v0, rtol=1e-10
                ),
                reference_collision(
                    mass, stiffness, _damping(stand, "TS", x.abbr), 1.5, 0.25, 1.0, v0, rtol=1e-10
                ),
            ]
            times.append(refs[0].repulsive_time)
            holds &= all(r.repulsive_time < refs[0].repulsive_time for r in refs[1:])
            holds &= all(
                abs(r.contact_time / refs[0].contact_time - 1) < fig06.CONTACT_TIME_TOLERANCE
                for r in refs[1:]
            )
        holds &= times[1] < times[0]
    expected["Fig. 6"] = "agrees" if holds else "differs"
    # Fig. 7: every Table 3 n exceeds 0.4, so by eq. 8 every curve falls with v0.
    n_wall = [float(TABLE3[k]["n_l"]) for k in TABLE1]
    expected["Fig. 7"] = "agrees" if all(n > 0.4 for n in n_wall) else "differs"
    # Fig. 8: the μ ordering (Λ ∝ μ) and the trend signs and invariance at n = 0.4 (eq. 8) hold exactly;
    # scipy decides the linearity at n = 1.5 over 0.8-2.6 m/s and whether each pair of successive
    # large-n curves crosses in 1.1-1.5 m/s (`CROSSING_RANGE`, about the paper's v_y = 1.3 m/s).
    v = np.linspace(0.8, 2.6, 7)
    r2 = _r_squared(v, [_wall_reference("LCS", 1.35e5, 1.5, x).restitution for x in v])
    ns = (1.5, 1.72, 2.0, 2.5, 3.0)
    ends = {x: [_wall_reference("LCS", 1.35e5, n, x).restitution for n in ns] for x in fig08.CROSSING_RANGE}
    low, high = fig08.CROSSING_RANGE
    crossing = all(
        (ends[low][i + 1] - ends[low][i]) * (ends[high][i + 1] - ends[high][i]) < 0
        for i in range(len(ns) - 1)
    )
    expected["Fig. 8"] = "agrees" if r2 > 0.99 and crossing else "differs"
    # Fig. 9: n > 1 exactly above 90 HV, by Table 1's hardness and Table 3's n (PP: 48 HV, n = 0.21,
    # Section 5.1.2): aluminium, softer than 90 HV with n > 1, is an exception.
    hv = {k: float(r["hardness_vickers"]) for k, r in TABLE1.items()} | {"PP": 48.0}
    n = {k: float(TABLE3[k]["n_l"]) for k in hv}
    x, y = np.log10(list(hv.values())), np.array(list(n.values()))
    grows = np.polyfit(x, y, 1)[0] > 0
    exceptions = [k for k in hv if (hv[k] > fig09.THRESHOLD_HV) != (n[k] > 1)]
    expected["Fig. 9"] = "agrees" if grows and not exceptions else "differs"
    # Fig. 10: PP's n = 0.21 < 0.4, so by eq. 8 its restitution rises with v0; scipy's slope at
    # 3 m/s over that at 0.05 m/s (one step of 0.13 m/s) is under `LEVELS_OFF`.
    pp = _sphere(ASSUMED["PP"])
    e = [_wall_reference("PP", 5.39e3, 0.21, x, sphere=pp).restitution for x in (0.05, 0.18, 2.87, 3.0)]
    expected["Fig. 10"] = (
        "agrees" if 0.21 < 0.4 and (e[3] - e[2]) / (e[1] - e[0]) < fig10.LEVELS_OFF else "differs"
    )
    # Fig. 11: at 0.5 m/s ours attracts for a shorter part of the contact than KK and TS (SS, BR),
    # within 30 % of them for lead. (The peak attractive forces are checked in the report only.)
    holds = True
    for abbr in fig11.MATERIALS:
        mass, stiffness = _pp(abbr)
        ours = jc.particle_particle_parameters()[abbr]
        mine = _attractive_fraction(
            reference_collision(mass, stiffness, 4 * math.pi * ours.mu, 1.5, 1.0, ours.n, 0.5, rtol=1e-10)
        )
        for name, beta in (("KK", 0.5), ("TS", 0.25)):
            theirs = _attractive_fraction(
                reference_collision(
                    mass, stiffness, _damping(stand, name, abbr), 1.5, beta, 1.0, 0.5, rtol=1e-10
                )
            )
            if abbr in fig11.SIMILAR_DURATION:
                holds &= abs(mine / theirs - 1) < fig11.SIMILAR
            else:
                holds &= mine < theirs
    expected["Fig. 11"] = "agrees" if holds else "differs"
    # Fig. 12: P_rep similar (within 10 %) for all three models and P_att ours under half KK's and
    # TS's, at both ends of brass's range.
    mass, stiffness = _pp("BR")
    holds = True
    for v0 in (
        float(reproduction.values.fig12.curves.ours.v0[0]),
        float(reproduction.values.fig12.curves.ours.v0[-1]),
    ):
        ours = reference_collision(mass, stiffness, 4 * math.pi * 2.75e6, 1.5, 1.0, 0.96, v0, rtol=1e-11)
        for name, beta in (("KK", 0.5), ("TS", 0.25)):
            theirs = reference_collision(
                mass, stiffness, _damping(stand, name, "BR"), 1.5, beta, 1.0, v0, rtol=1e-11
            )
            holds &= abs(theirs.impulse_repulsive / ours.impulse_repulsive - 1) < fig12.SIMILAR
            holds &= ours.impulse_attractive < fig12.MUCH_SMALLER * theirs.impulse_attractive
    expected["Fig. 12"] = "agrees" if holds else "differs"
    return expected


def _damping(stand, name, dataset):
    return float(stand.fit(name, dataset).model.damping)


def test_verdicts_follow_from_the_papers_claims(reproduction):
    """Each figure's verdict is the one the paper's claim implies (`_expected_verdicts`: from the
    paper's tables, its stated facts and scipy, not from the reproduction): Fig. 9 (aluminium) and
    Fig. 12 (the stand-ins' repulsive impulses) differ from the paper, Fig. 5 cannot be checked. The
    report states each, and each is its unit's pure `verdict` of the values the reproduction
    returns."""
    expected = _expected_verdicts(reproduction)
    # What the paper's tables alone decide.
    assert (expected["Fig. 5"], expected["Fig. 7"], expected["Fig. 9"]) == (
        "cannot be checked",
        "agrees",
        "differs",
    )
    assert {c.figure: c.verdict for c in reproduction.checks} == expected
    counts = {v: list(expected.values()).count(v) for v in ("agrees", "cannot be checked", "differs")}
    md = (reproduction.out / "report.md").read_text(encoding="utf-8")
    assert "Verdicts: {} agrees, {} cannot be checked, {} differs.".format(*counts.values()) in md
    for check in reproduction.checks:
        values = reproduction.values.figure(check.figure)
        assert values is getattr(reproduction.values, UNITS[check.figure].STEM)
        assert UNITS[check.figure].verdict(values) == (check.verdict, check.why)
    with pytest.raises(KeyError):
        reproduction.values.figure("Fig. 3")


# ---------------------------------------------------------------------------------------------
# Each figure's verdict on synthetic values


def _level(fraction):
    return fig02.Level(1.0, fraction, 0.0, 0.5, 0.0, np.zeros(2), np.zeros(2))


def test_fig02_verdict():
    good = [_level(x) for x in (0.0, 0.03, 0.1, 0.18, 0.3)]
    assert fig02.verdict(fig02.Fig02Values(tuple(good), tuple(good), (1.0,) * 4))[0] == "agrees"
    # TS's attractive fraction falls from e = 0.5 to 0.3: not monotone.
    bad = [_level(x) for x in (0.0, 0.03, 0.1, 0.18, 0.15)]
    assert fig02.verdict(fig02.Fig02Values(tuple(good), tuple(bad), (1.0,) * 4))[0] == "differs"
    # The elastic contact attracts.
    bad = [_level(x) for x in (0.01, 0.03, 0.1, 0.18, 0.3)]
    assert fig02.verdict(fig02.Fig02Values(tuple(bad), tuple(good), (1.0,) * 4))[0] == "differs"


def test_fig05_verdict():
    """Fig. 5 cannot be checked whatever we measure: the paper's points and KK/TS parameters are not
    in it."""
    for spread in (1e-14, 0.1):
        x = fig05.Fig05Material("SS", "SS", 1.0, 1.0, -1.0, spread, 0.01, 0.02, 1.0, 1.0, None)
        assert fig05.verdict(fig05.Fig05Values((x,)))[0] == "cannot be checked"


def test_fig06_verdict():
    def material(kk_rep=0.98, ts_rep=0.97, kk_ct=1.001, ts_ct=1.004, trend=-1.0):
        return fig06.Fig06Material("SS", "SS", kk_rep, ts_rep, kk_ct, ts_ct, trend, None)

    assert fig06.verdict(fig06.Fig06Values((material(), material())))[0] == "agrees"
    for bad in (material(kk_rep=1.02), material(ts_ct=1.15), material(trend=1.0), material(trend=math.nan)):
        assert fig06.verdict(fig06.Fig06Values((material(), bad)))[0] == "differs"


def test_fig07_verdict():
    def material(trend):
        return fig07.Fig07Material("SS", 1e5, 1.5, trend, 0.9, 0.7, None)

    assert fig07.verdict(fig07.Fig07Values((material(-1.0), material(-1.0))))[0] == "agrees"
    for bad in (1.0, 0.0, math.nan):
        assert fig07.verdict(fig07.Fig07Values((material(-1.0), material(bad))))[0] == "differs"


def _fig08(e_at_1_3=(0.99, 0.95, 0.8), crossing=1.32, r2=0.999):
    return fig08.Fig08Values(
        mu=(1e3, 1e4, 1e5),
        mu_curves=(),
        n=(0.2, 0.4, 1.5, 1.72),
        n_curves=(),
        invariance=None,
        v_at_1_3=1.29,
        e_at_1_3=e_at_1_3,
        slope_low_high=(-0.4, -0.1),
        trend=(1.0, 0.0, -1.0, -1.0),
        spread_n04=1e-12,
        r2_n15=r2,
        crossings=(fig08.Crossing(1.5, 1.72, crossing),),
    )


def test_fig08_verdict():
    assert fig08.verdict(_fig08())[0] == "agrees"
    verdict, why = fig08.verdict(_fig08(crossing=2.0))
    assert verdict == "differs" and why.endswith("the crossing near 1.3 m/s")
    verdict, why = fig08.verdict(_fig08(e_at_1_3=(0.9, 0.95, 0.8), r2=0.9))
    assert verdict == "differs" and "mu ordering" in why and "linearity at n = 1.5" in why


def test_fig09_verdict():
    def values(slope, exceptions):
        return fig09.Fig09Values(("A", "B"), (50.0, 200.0), (0.3, 1.5), slope, 0.0, 90.0, 30.0, exceptions)

    assert fig09.verdict(values(0.9, ())) == ("agrees", "The trend and thresholds hold.")
    verdict, why = fig09.verdict(values(0.9, ("Al",)))
    assert verdict == "differs" and "exceptions" in why
    verdict, why = fig09.verdict(values(-0.2, ()))
    assert verdict == "differs" and "does not grow" in why


def test_fig10_verdict():
    assert fig10.verdict(fig10.Fig10Values(1.0, 0.6, 0.8, 0.05, None))[0] == "agrees"
    for trend, ratio in ((-1.0, 0.05), (math.nan, 0.05), (1.0, 0.5), (1.0, math.nan)):
        assert fig10.verdict(fig10.Fig10Values(trend, 0.6, 0.8, ratio, None))[0] == "differs"


def _fig11(abbr, ours, kk, ts):
    """A Fig. 11 sphere from (attractive fraction, peak attractive force in N) per model."""
    model = lambda fraction, peak: fig11.Fig11Model(0.9, fraction, peak, 100.0, 1e-5, 1e-3, None)  # noqa: E731
    return fig11.Fig11Material(abbr, abbr, model(*ours), model(*kk), model(*ts))


def test_fig11_verdict():
    ss = _fig11("SS", (0.01, 1.0), (0.03, 10.0), (0.04, 12.0))
    le = _fig11("LE", (0.2, 1.0), (0.22, 10.0), (0.21, 12.0))
    assert fig11.verdict(fig11.Fig11Values((ss, le)))[0] == "agrees"
    longer = _fig11("SS", (0.035, 1.0), (0.03, 10.0), (0.04, 12.0))  # longer than KK's
    not_similar = _fig11("LE", (0.1, 1.0), (0.22, 10.0), (0.21, 12.0))  # lead: not within 30%
    strong = _fig11("SS", (0.01, 6.0), (0.03, 10.0), (0.04, 12.0))  # more than half KK's peak
    for bad in ((longer, le), (ss, not_similar), (strong, le)):
        assert fig11.verdict(fig11.Fig11Values(bad))[0] == "differs"


def test_fig12_verdict():
    def values(attractive_max=0.13, repulsive=(0.97, 1.03)):
        return fig12.Fig12Values(1.0, None, 1e-16, (0.05, attractive_max), (0.02, 0.08), repulsive, repulsive)

    assert fig12.verdict(values())[0] == "agrees"
    verdict, why = fig12.verdict(values(repulsive=(0.873, 1.04)))
    assert verdict == "differs" and why.startswith("In part") and "13%" in why
    verdict, why = fig12.verdict(values(attractive_max=0.6))
    assert verdict == "differs" and why.startswith("Ours does not")


# ---------------------------------------------------------------------------------------------
# Measured numbers against independent computations


def test_invariance_at_n_04(reproduction):
    """Fig. 8b: e is independent of v0 at n = 0.4 (eq. 8), checked with scipy at both ends."""
    v8 = reproduction.values.fig08
    assert v8.spread_n04 < 1e-7
    for i in (0, -1):
        ref = _wall_reference("LCS", 1.35e5, 0.4, float(v8.invariance.v0[i]))
        # At the defaults restitution is within about 2e-8 of exact (README). Measured (x86_64):
        # 1.05e-8 off scipy at both ends; the bound is 3 times that.
        assert v8.invariance.restitution[i] == pytest.approx(ref.restitution, rel=0, abs=3e-8)
    # Independently of us: the scipy restitutions at 0.01 and 10 m/s agree too.
    a, b = (_wall_reference("LCS", 1.35e5, 0.4, v).restitution for v in (0.01, 10.0))
    assert abs(a - b) < 1e-7


def test_trend_signs_per_material(reproduction):
    """Figs. 7 and 10: the sign of de/dv0 per material, from scipy solves at the ends of the range."""
    for x in reproduction.values.fig07.materials:
        mu, n = float(TABLE3[x.abbr]["mu"]), float(TABLE3[x.abbr]["n_l"])
        low, high = (_wall_reference(x.abbr, mu, n, v).restitution for v in (0.8, 2.6))
        assert x.trend == np.sign(high - low) == -1
        # Measured (x86_64): at most 2.9e-8 off scipy (AC at 2.6 m/s); the bound is 3 times that.
        assert (x.e_low, x.e_high) == pytest.approx((low, high), rel=0, abs=9e-8)
    pp = _sphere(ASSUMED["PP"])
    low, high = (_wall_reference("PP", 5.39e3, 0.21, v, sphere=pp).restitution for v in (0.05, 3.0))
    assert reproduction.values.fig10.trend == np.sign(high - low) == 1


def test_slopes_against_collide(reproduction):
    """Fig. 10's slope ratio and Fig. 8a's de/dv0, from `jaxcontact.collide` called directly with the
    Table 3 / Section 5.1.2 models at the neighbouring grid velocities."""
    import jaxcontact as jc

    plate = jc.materials()["SS"]
    pp = jc.Contact.sphere_wall(jc.assumed_materials("particle/wall")["PP"], plate)
    v = reproduction.values.fig10.curve.v0
    e = np.asarray(jc.collide(jc.particle_wall_parameters()["PP"].model(), pp, v[[0, 1, -2, -1]]).restitution)
    ratio = ((e[3] - e[2]) / (v[-1] - v[-2])) / ((e[1] - e[0]) / (v[1] - v[0]))
    # Both paths solve to well within the documented 1e-6 in e (they agree to about 1e-9); a
    # difference quotient over one grid step (0.13 m/s) of a nearly flat curve amplifies that.
    assert reproduction.values.fig10.slope_ratio == pytest.approx(ratio, rel=1e-4)
    assert ratio < fig10.LEVELS_OFF
    v8 = reproduction.values.fig08
    lcs = jc.Contact.sphere_wall(jc.materials()["LCS"], plate)
    for at, slope in zip((0.3, 2.6), v8.slope_low_high, strict=True):
        i = int(np.argmin(np.abs(v - at)))  # the Fig. 8 grid is Fig. 10's (0.05-3 m/s)
        e = np.asarray(jc.collide(jc.NonNewtonianDashpot(1e6, 1.72), lcs, v[[i - 1, i + 1]]).restitution)
        assert slope == pytest.approx((e[1] - e[0]) / (v[i + 1] - v[i - 1]), rel=1e-4)


def test_fig12_impulses_by_quadrature(reproduction):
    """P_rep and P_att of ours and KK for brass, against ∫F dt over the repulsive and attractive
    phases of a finely sampled `jaxcontact.trajectory` (trapezoid rule)."""
    import jaxcontact as jc

    v12 = reproduction.values.fig12
    contact = jc.Contact.sphere_sphere(*[jc.assumed_materials()["BR"]] * 2)
    kk = jc.KuwabaraKono(float(reproduction.values.stand_ins.fit("KK", "BR").model.damping))
    models = {
        "ours": (jc.particle_particle_parameters()["BR"].model(), v12.curves.ours),
        "KK": (kk, v12.curves.kk),
    }
    for name, (model, curve) in models.items():
        for i in (0, POINTS - 1):
            v0 = float(curve.v0[i])
            h = jc.trajectory(model, contact, v0, n=20001)
            t, f = np.asarray(h.t), np.asarray(h.force)
            repulsive = np.trapezoid(np.maximum(-f, 0.0), t)
            attractive = np.trapezoid(np.maximum(f, 0.0), t)
            momentum = v12.mass * v0
            # The trapezoid rule on 20001 samples: within 6e-7 of P_rep (KK's δ^0.5 dashpot starts
            # as √t) and 1e-7·m*·v0 of P_att; ours' P_att at 0.02 m/s is only 1.2e-6·m*·v0.
            assert curve.impulse_repulsive[i] == pytest.approx(repulsive, rel=2e-6), name
            assert curve.impulse_attractive[i] == pytest.approx(attractive, rel=1e-4, abs=1e-8 * momentum), (
                name
            )


def test_fig12_impulses_against_scipy(reproduction):
    """The impulses and their ratio ours/KK at two velocities, against scipy with the same damping."""
    v12, stand = reproduction.values.fig12, reproduction.values.stand_ins
    mass, stiffness = _pp("BR")
    assert v12.mass == pytest.approx(mass, rel=1e-12)
    kk = float(stand.fit("KK", "BR").model.damping)
    for i in (0, POINTS - 1):
        v0 = float(v12.curves.ours.v0[i])
        ours = reference_collision(mass, stiffness, 4 * math.pi * 2.75e6, 1.5, 1.0, 0.96, v0, rtol=1e-11)
        theirs = reference_collision(mass, stiffness, kk, 1.5, 0.5, 1.0, v0, rtol=1e-11)
        for c, ref in ((v12.curves.ours, ours), (v12.curves.kk, theirs)):
            # At the defaults. Measured (x86_64): P_rep at most 2.3e-8 relative off scipy, P_att
            # 5.8e-9·m*·v0 (absolute: ours' is tiny); the bounds are 3 times those.
            assert c.impulse_repulsive[i] == pytest.approx(ref.impulse_repulsive, rel=7e-8)
            assert c.impulse_attractive[i] == pytest.approx(
                ref.impulse_attractive, rel=0, abs=2e-8 * mass * v0
            )
        ratio = v12.curves.ours.impulse_attractive[i] / v12.curves.kk.impulse_attractive[i]
        assert ratio == pytest.approx(ours.impulse_attractive / theirs.impulse_attractive, rel=0.05, abs=1e-4)


def test_stand_ins_are_least_squares_optima(reproduction):
    """The calibrated TS and KK damping for brass minimise the paper's terminal-velocity misfit
    Σ(v_end + e·v0)² to our model's curve, as scipy solves at ±1% of it show; and the Fig. 2 TS
    damping is Tsuji's closed form."""
    stand = reproduction.values.stand_ins
    mass, stiffness = _pp("BR")
    # The data fitted: our model's brass curve (Table 2: μ = 2.75e6, n = 0.96) over 0.02-0.5 m/s.
    fit = stand.fit("KK", "BR")
    mask = np.asarray(fit.mask)
    v, target = np.asarray(fit.v0)[mask], np.asarray(fit.restitution)[mask]
    assert v.size == 12 and v[0] == 0.02 and v[-1] == 0.5
    assert np.array_equal(v, np.asarray(stand.fit("TS", "BR").v0)[mask])
    for x, e in ((v[0], target[0]), (v[-1], target[-1])):
        ours = reference_collision(mass, stiffness, 4 * math.pi * 2.75e6, 1.5, 1.0, 0.96, x, rtol=1e-11)
        # Measured (x86_64): 1.9e-8 off scipy at 0.02 m/s; the bound is 3 times that.
        assert e == pytest.approx(ours.restitution, rel=0, abs=6e-8)
    for name, beta in (("KK", 0.5), ("TS", 0.25)):
        fit = stand.fit(name, "BR")
        assert bool(fit.converged)
        c = float(fit.model.damping)

        def misfit(damping, beta=beta, v=v, target=target):
            e = [
                reference_collision(mass, stiffness, damping, 1.5, beta, 1.0, x, rtol=1e-10).restitution
                for x in v
            ]
            return np.sum((v * (np.array(e) - target)) ** 2)

        best = misfit(c)
        assert best < misfit(1.01 * c) and best < misfit(0.99 * c)
    # Tsuji: α_d = √5·(-ln e)/√(π² + ln² e), C = α_d·√(m*·K), for the assumed SS spheres.
    mass, stiffness = _pp("SS")
    v2 = reproduction.values.fig02
    for e, value, level in zip(fig02.LEVELS[1:], v2.ts_closed_form, v2.ts[1:], strict=True):
        alpha_d = math.sqrt(5) * -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
        assert value == pytest.approx(alpha_d * math.sqrt(mass * stiffness), rel=1e-12)
        # The fit, by exact derivatives of a tight solve, lands on the closed form.
        assert level.damping == pytest.approx(value, rel=1e-8)
    # Every KK and TS stand-in fit converges by the strict test (no allowance for derivative error).
    for name in ("KK", "TS"):
        converged = np.asarray(stand.calibration(name).converged)
        assert converged.shape == (len(stand.datasets),) and converged.all(), (name, converged)


def test_fig2_attractive_fraction_against_scipy(reproduction):
    mass, stiffness = _pp("SS")
    v2 = reproduction.values.fig02
    level = v2.kk[fig02.LEVELS.index(0.5)]
    ref = reference_collision(mass, stiffness, level.damping, 1.5, 0.5, 1.0, 1.0, rtol=1e-11)
    # Measured (x86_64): the calibrated damping gives e = 0.5 + 3e-11 in scipy, and the attractive
    # fraction 8.4e-10 off scipy's; the bounds are 10 and 3 times those (a fit's stopping point moves).
    assert ref.restitution == pytest.approx(0.5, rel=0, abs=3e-10)
    assert level.attractive_fraction == pytest.approx(
        1 - ref.repulsive_time / ref.contact_time, rel=0, abs=3e-9
    )
    assert v2.kk[0].attractive_fraction == 0.0 and v2.ts[0].attractive_fraction == 0.0


def test_fig8_crossing_velocity(reproduction):
    """The large-n curves cross near the reported velocity (the paper's v_y): scipy's curves change
    order across it."""
    crossings = {(c.n_low, c.n_high): c.v0 for c in reproduction.values.fig08.crossings}
    assert list(crossings) == [(1.5, 1.72), (1.72, 2.0), (2.0, 2.5), (2.5, 3.0)]
    v = crossings[1.72, 2.0]
    below = [_wall_reference("LCS", 1.35e5, n, v - 0.1).restitution for n in (1.72, 2.0)]
    above = [_wall_reference("LCS", 1.35e5, n, v + 0.1).restitution for n in (1.72, 2.0)]
    assert below[1] > below[0] and above[1] < above[0]
    assert 1.1 < v < 1.5


def test_fig9_line_from_the_tables(reproduction):
    """The least-squares line of n against log10(HV), by its normal equations from the raw Table 1
    and Table 3 rows (PP: 48 HV, Section 5.1.2), and the exceptions to the 90 HV threshold."""
    hv = {k: float(r["hardness_vickers"]) for k, r in TABLE1.items()} | {"PP": 48.0}
    n = {k: float(TABLE3[k]["n_l"]) for k in hv}
    x, y = np.log10(list(hv.values())), np.array(list(n.values()))
    slope = np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2)
    intercept = y.mean() - slope * x.mean()
    v9 = reproduction.values.fig09
    assert v9.materials == tuple(hv) and v9.hardness == pytest.approx(list(hv.values()))
    assert v9.slope == pytest.approx(slope, rel=1e-9) and v9.intercept == pytest.approx(intercept, rel=1e-9)
    assert v9.hv_at_n1 == pytest.approx(10 ** ((1 - intercept) / slope), rel=1e-9)
    assert v9.hv_at_n04 == pytest.approx(10 ** ((0.4 - intercept) / slope), rel=1e-9)
    # The baseline report's numbers: 129 / 29 HV, slope 0.92; aluminium the one exception.
    assert (round(v9.hv_at_n1), round(v9.hv_at_n04), round(v9.slope, 2)) == (129, 29, 0.92)
    assert v9.exceptions == tuple(k for k in hv if (hv[k] > 90) != (n[k] > 1)) == ("Al",)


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
