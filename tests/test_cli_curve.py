"""`jaxcontact curve` as a user runs it (subprocesses): the printed and written numbers against scipy,
and one-line errors for bad input."""

import csv
import math
import pathlib
import subprocess
import sys

import pytest

from helpers import effective, reference_collision

SS = (1.93e11, 0.29, 8000.0, 0.002)  # Table 1: E (Pa), ν, ρ (kg/m³), R (m)


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "jaxcontact", "curve", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_curve_against_scipy(tmp_path):
    table, png = tmp_path / "curve.csv", tmp_path / "curve.png"
    proc = _run(
        "--sphere", "SS", "--wall", "SS", "--model", "nonnewtonian", "--mu", "1.74e5", "--n", "1.48",
        "--v", "0.5,1.5", "--csv", str(table), "--plot", str(png),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "t_contact (s)" in proc.stdout and "P_att (N s)" in proc.stdout
    assert png.read_bytes()[:4] == b"\x89PNG" and pathlib.Path(png.with_suffix(".svg")).is_file()
    with table.open() as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert [float(r["v0_m_s"]) for r in rows] == [0.5, 1.5]
    m, r, e = effective(SS, SS[:2])
    # The command solves at the defaults: restitution within about 1e-8 of exact (docs/solve.md,
    # "Accuracy"). Measured (x86_64) against scipy at rtol 1e-12: e off by 1.2e-8, the times by
    # 3.4e-8 relative, P_rep by 6.3e-9 relative, P_att by 3.9e-10·m*·v0; the bounds are 3 times those.
    for row in rows:
        v0 = float(row["v0_m_s"])
        ref = reference_collision(m, 4 / 3 * e * math.sqrt(r), 4 * math.pi * 1.74e5, 1.5, 1.0, 1.48, v0)
        assert float(row["restitution"]) == pytest.approx(ref.restitution, rel=0, abs=4e-8)
        assert float(row["contact_time_s"]) == pytest.approx(ref.contact_time, rel=1e-7)
        assert float(row["repulsive_time_s"]) == pytest.approx(ref.repulsive_time, rel=1e-7)
        assert float(row["impulse_repulsive_N_s"]) == pytest.approx(ref.impulse_repulsive, rel=2e-8)
        assert float(row["impulse_attractive_N_s"]) == pytest.approx(
            ref.impulse_attractive, rel=0, abs=1.2e-9 * m * v0
        )
        # The printed table shows the same restitution.
        assert f"{float(row['restitution']):10.6f}" in proc.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["--sphere", "SS", "--model", "tsuji"], "--model tsuji needs --damping"),
        (["--sphere", "SS", "--model", "tsuji", "--mu", "1e5"], "--mu and --n are for the non-Newtonian"),
        (["--sphere", "XX"], "unknown material 'XX'"),
        (["--sphere", "SS", "--v", "0:1:5"], "--v must give positive finite velocities"),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    proc = _run(*args, "--csv", "x.csv", cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not list(tmp_path.iterdir())
