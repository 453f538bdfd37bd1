"""examples/lammps_settling end to end, small version: calibrate on the bundled (generated, not
measured) LCS-on-SS restitution, run 216 beads settling in LAMMPS on 1 and 2 MPI ranks from the
exported commands, and check the outcome against physics and against each other."""

import math
import pathlib

import pytest

from helpers import run_small_example

pytestmark = [pytest.mark.slow, pytest.mark.subprocess]

SCRIPT = pathlib.Path(__file__).resolve().parent.parent / "examples" / "lammps_settling" / "run.py"
# 1 and 2 ranks start from the same data file; their final mean bead heights must agree to this
# fraction of a bead diameter. Frictionless runs ended bit-identical; with friction (newton off)
# the order in which contact forces are summed differs with the rank count, and the bed's chaotic
# dynamics amplify the last bits (observed at this size: 1e-4 d in mean height).
RANK_TOLERANCE_D = 0.05


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    pytest.importorskip("lammps", reason="LAMMPS is not installed: pip install 'jaxcontact[lammps]'")
    out = tmp_path_factory.mktemp("lammps_settling")
    return out, run_small_example(SCRIPT, out)


def test_outputs(small):
    out, res = small
    for name in ("results.md", "snapshot.png", "energy.png", "in.settle", "np1/log.lammps", "np2/log.lammps"):
        assert (out / name).stat().st_size > 0, name
    text = (out / "in.settle").read_text()
    # The contacts are the exported ones: the plugin's pair style and wall fix, nothing else,
    # with friction and rolling resistance.
    assert "pair_style jc/powerlaw" in text and "jc/wall/powerlaw" in text
    assert text.count("tangential mindlin") == 2 and text.count("rolling sds") == 2
    assert "newton off on" in text
    assert "pair_style granular" not in text and "wall/gran" not in text and "viscous" not in text
    assert "GENERATED" in (out / "results.md").read_text()
    assert res["runs"]["np2"]["ranks"] == 2
    assert "on 2 procs" in (out / "np2" / "log.lammps").read_text()


def test_calibration_and_time_step(small):
    _, res = small
    cal = dict((k, (v, e)) for k, v, e in res["calibration"]["params"])
    # The data were generated from Table 3's mu = 1.35e5, n = 1.72 (plus noise of sigma 0.005).
    assert abs(cal["mu"][0] - 1.35e5) < 3 * cal["mu"][1] + 0.05e5
    assert abs(cal["n"][0] - 1.72) < 3 * cal["n"][1]
    assert res["dt"] == pytest.approx(res["t_c"] / 50, rel=1e-12)
    assert 5e-6 < res["t_c"] < 5e-5  # s: Hertz-like contact of 4 mm steel beads at ~1 m/s


@pytest.mark.parametrize("label", ["np1", "np2"])
def test_beads_fall_dissipate_and_pack(small, label):
    _, res = small
    run = res["runs"][label]
    bed, decay = run["bed"], run["decay"]
    assert bed["n"] == res["setup"]["n_spheres"]  # nothing lost through the box
    # The beads fell: their mean height dropped by over a third of its start.
    assert bed["z_mean"] < 0.65 * run["zmean"][0]
    # Contacts dissipate: most of the potential energy released has gone, and KE is past its peak.
    assert decay["dissipated_over_released"] > 0.5
    # Friction stops the sliding and rolling that kept 13 % of the peak KE in the frictionless bed
    # after 0.5 s; what is left at 0.2 s is rattlers bouncing with e(0.04 m/s) = 0.998.
    assert decay["ke_tail_over_peak"] < 1e-2
    # A bed, not interpenetrating beads: no denser than close packing (0.74), denser than a gas;
    # overlaps as small as a stiff Hertzian steel contact allows (about 1e-3 d at 1 m/s).
    assert 0.35 < bed["solid_fraction"] < 0.74
    assert bed["max_overlap_over_d"] < 2e-3
    assert bed["max_floor_penetration_over_d"] < 2e-3
    assert bed["z_max"] < res["top"]


def test_one_and_two_ranks_agree(small):
    _, res = small
    c = res["comparisons"]["np1 vs np2"]
    assert abs(c["dz_mean_over_d"]) < RANK_TOLERANCE_D
    assert abs(c["dz_p90_over_d"]) < 2 * RANK_TOLERANCE_D
    assert c["log10_ke_rms_decay"] < 0.05  # KE within about 12 % of each other while it decays
    assert c["log10_ke_rms"] < 0.3  # and within a factor 2 at its tail
    a, b = (res["runs"][k]["decay"] for k in ("np1", "np2"))
    assert math.isclose(a["ke_peak"], b["ke_peak"], rel_tol=0.05)
