"""`jaxcontact identifiability` as a user runs it: a subprocess that prints the standard errors of
(ln μ, n) for a few velocity spans and writes the map."""

import subprocess
import sys


def test_identifiability_map_and_table(tmp_path):
    png = tmp_path / "ident.png"
    proc = subprocess.run(
        [sys.executable, "-m", "jaxcontact", "identifiability", "--sphere", "LCS", "--plot", str(png)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert png.stat().st_size > 10_000 and png.with_suffix(".svg").exists()
    spans = {}
    for line in proc.stdout.splitlines():
        try:
            low, high, se_n, _, _ = (float(x) for x in line.split())
        except ValueError:
            continue
        spans[(low, high)] = se_n
    # A wider velocity span pins n down better than the paper's 0.8-2.6 m/s.
    assert spans[(0.05, 20.0)] < spans[(0.5, 5.0)] < spans[(0.8, 2.6)]
