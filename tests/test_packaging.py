"""The bundled tables load from a non-editable install (a built wheel), not only from the source tree."""

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_wheel_ships_the_tables(tmp_path):
    wheel_dir, site = tmp_path / "wheel", tmp_path / "site"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run([*pip, "wheel", "--no-deps", "-w", str(wheel_dir), str(ROOT)], check=True)
    (wheel,) = wheel_dir.glob("jaxcontact-*.whl")
    subprocess.run([*pip, "install", "--no-deps", "--target", str(site), str(wheel)], check=True)
    code = (
        "import jaxcontact as jc; "
        "assert 'site' in jc.__file__ and len(jc.materials()) == 11; "
        "assert len(jc.particle_wall_parameters()) == 12; "
        "assert len(jc.load_tables()) == 5; "
        "assert 'PP' in jc.assumed_materials('particle/wall'); "
        "print(len(jc.particle_particle_parameters()))"
    )
    run = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"},
        check=True,
        capture_output=True,
        text=True,
    )
    assert run.stdout.strip() == "6"
