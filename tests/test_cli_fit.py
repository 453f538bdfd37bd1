"""`jaxcontact fit` and `jaxcontact generate` as a user runs them: subprocesses, exit codes, files."""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).parent.parent
EXAMPLE = ROOT / "data" / "example_LCS_on_SS_generated_from_table3.csv"


def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "jaxcontact", *args], capture_output=True, text=True, cwd=cwd, timeout=600
    )


@pytest.mark.slow
def test_fit_bundled_example_writes_json_and_plot(tmp_path):
    out_json, out_png = tmp_path / "fit.json", tmp_path / "fit.png"
    proc = _run(
        "fit",
        str(EXAMPLE),
        "--sphere",
        "LCS",
        "--wall",
        "SS",
        "--json",
        str(out_json),
        "--plot",
        str(out_png),
    )
    assert proc.returncode == 0, proc.stderr
    assert "mu" in proc.stdout and "RMS misfit" in proc.stdout and "GENERATED" in proc.stdout
    assert "iteration" in proc.stderr  # progress
    result = json.loads(out_json.read_text())
    assert result["converged"] and result["model"] == "NonNewtonianDashpot"
    # The example was generated from Table 3 (mu = 1.35e5, n = 1.72) with noise sigma = 0.005:
    # the fit recovers them within 4 of its standard errors.
    theta = np.array(result["params"])
    se = np.sqrt(np.diag(np.array(result["covariance"])))
    assert np.all(np.abs(theta - [np.log(1.35e5), 1.72]) <= 4 * se)
    assert out_png.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*"))  # no temporary files left behind


@pytest.mark.parametrize(
    "args, message",
    [
        (["fit", "missing.csv", "--sphere", "LCS"], "no such data file"),
        (["fit", str(EXAMPLE), "--sphere", "XX"], "unknown material"),
        (["fit", str(EXAMPLE), "--radius", "0.001"], "missing --density --youngs --poisson"),
        (["fit", str(EXAMPLE), "--pair", "SS", "BR", "--sphere", "SS"], "--pair takes two Table 1 spheres"),
        (["generate", "--sphere", "LCS", "--wall", "BR", "--out", "x.csv"], "give --mu and --n"),
        (
            ["generate", "--sphere", "LCS", "--v", "1:0:-3", "--mu", "1e5", "--n", "1", "--out", "x.csv"],
            "--v",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    proc = _run(*args, cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert not list(tmp_path.iterdir())


def test_malformed_data_file_names_the_line(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("v0,restitution\n1.0,0.9\n2.0,1.5\n")
    proc = _run("fit", str(bad), "--sphere", "LCS")
    assert proc.returncode == 2
    assert f"{bad}:3: restitution must be in [0, 1]" in proc.stderr


@pytest.mark.slow
def test_generate_labels_the_file_as_generated(tmp_path):
    import jaxcontact as jc

    out = tmp_path / "gen.csv"
    proc = _run("generate", "--sphere", "GB", "--v", "0.8,1.6,2.6", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    data = jc.load_restitution(out)
    assert data.comments[0].startswith("GENERATED, NOT MEASURED") and "Table 3" in data.comments[0]
    assert data.sigma is None and np.all((data.restitution > 0) & (data.restitution < 1))
