"""jaxcontact.lammps across engines: the exported commands, run in LAMMPS (in this process) from an
input this file writes, give jc.collide's restitution (without limit_damping), its
restitution_no_attraction (with it) and its contact time, for every model, for two dissimilar
spheres and for a sphere on a wall of another material. Also: LAMMPS's own `damping tsuji` misses
its input e, the command line's snippet is `include`-able, and bad input gets one line."""

import importlib.util
import math
import pathlib
import subprocess
import sys

import equinox as eqx
import jax.numpy as jnp
import pytest

from helpers import TIGHT
import jaxcontact as jc
import jaxcontact.lammps as jl

pytestmark = pytest.mark.slow

V0 = 1.2  # m/s
# The time-step rule (docs/lammps.md): dt = t_el/STEPS, t_el the closed-form contact time of the
# model's spring alone. Velocity-Verlet evaluates the damping at the half-step velocity, so e and
# t_c converge at first order: at 10^4 steps the contact time is up to 6e-5 off, at 10^5 6e-6.
STEPS = 100_000
TOL = 2e-5


def _models(a, b):
    pair = jc.Contact.sphere_sphere(a, b)
    return {
        "LinearSpringDashpot": jc.LinearSpringDashpot.from_restitution(0.8, 1e6, pair),
        "Hertz": jc.Hertz(),
        "KuwabaraKono": jc.KuwabaraKono(3e3),
        "LeeHerrmann": jc.LeeHerrmann(5.0),
        "Tsuji": jc.Tsuji.from_restitution(0.85, pair),
        "NonNewtonianDashpot": jc.NonNewtonianDashpot(1.74e5, 1.48),
        "PowerLaw": jc.PowerLaw(1.3, 0.7, 0.8, 2e5, 3e8),
    }


MODEL_NAMES = list(_models(jc.materials()["SS"], jc.materials()["BR"]))


def _input(path: pathlib.Path, commands: str, spheres, v0: float, dt: float, overlap: float) -> None:
    """A LAMMPS input: two spheres approaching along y with zero total momentum, touching by
    `overlap` (m) at t = 0, or one sphere falling on a wall at z = 0; then `commands`; then the
    run, halted at the first step after separation."""
    lines = ["units si", "atom_style sphere", "atom_modify map yes", "boundary f f f"]
    lines += ["region box block -0.05 0.05 -0.05 0.05 -0.05 0.05"]
    if len(spheres) == 2:
        (ra, rho_a, ma), (rb, rho_b, mb) = spheres
        lines += [
            "create_box 2 box",
            f"create_atoms 1 single 0 {-ra + overlap / 2!r} 0",
            f"create_atoms 2 single 0 {rb - overlap / 2!r} 0",
            f"set atom 1 diameter {2 * ra!r} density {rho_a!r}",
            f"set atom 2 diameter {2 * rb!r} density {rho_b!r}",
            "velocity all set 0 0 0",
            f"set atom 1 vy {v0 * mb / (ma + mb)!r}",
            f"set atom 2 vy {-v0 * ma / (ma + mb)!r}",
            f"variable gap equal y[2]-y[1]-{ra + rb!r}",
            "variable rate equal vy[2]-vy[1]",
        ]
    else:
        ((ra, rho_a, _),) = spheres
        lines += [
            "create_box 1 box",
            f"create_atoms 1 single 0 0 {ra - overlap!r}",
            f"set atom 1 diameter {2 * ra!r} density {rho_a!r}",
            f"velocity all set 0 0 {-v0!r}",
            f"variable gap equal z[1]-{ra!r}",
            "variable rate equal vz[1]",
        ]
    lines += [commands, "neighbor 0.0005 bin", f"timestep {dt!r}", "fix nve all nve/sphere"]
    lines += ["fix stop all halt 1 v_gap > 0.0 error continue", f"run {50 * STEPS}"]
    path.write_text("\n".join(lines) + "\n")


def _lammps(path: pathlib.Path, v0: float, dt: float, overlap: float) -> tuple[float, float]:
    """(restitution, contact time in s) of the input at `path`."""
    lmp = jl.lammps_instance()
    try:
        lmp.file(str(path))
        steps = lmp.extract_global("ntimestep")
        gap, rate = lmp.extract_variable("gap"), lmp.extract_variable("rate")
    finally:
        lmp.close()
    assert gap > 0, "did not separate"
    # The free flight after separation, traced back to gap = 0; the initial overlap made up for.
    return rate / v0, steps * dt - gap / rate + overlap / v0


def _spheres(*materials):
    return [(float(m.radius), float(m.density), float(m.mass)) for m in materials]


@pytest.mark.parametrize("geometry", ["pair", "wall"])
@pytest.mark.parametrize("name", MODEL_NAMES)
def test_lammps_collides_as_jaxcontact(name, geometry, materials, tmp_path):
    a, b = materials["SS"], materials["BR"]
    model = _models(a, b)[name]
    if geometry == "pair":  # SS of type 1 on BR of type 2
        contact, spheres = jc.Contact.sphere_sphere(a, b), _spheres(a, b)
        export = lambda limit: jl.pair_commands(model, a, b, limit_damping=limit)  # noqa: E731
    else:  # a BR sphere on an SS plate
        contact, spheres = jc.Contact.sphere_wall(b, a), _spheres(b)
        export = lambda limit: jl.wall_commands(model, b, a, limit_damping=limit)  # noqa: E731
    ref = jc.collide(model, contact, V0, **TIGHT)
    dt = jl.elastic_contact_time(model, contact, V0) / STEPS
    overlap = 1e-12
    results = []
    for limit in (False, True):
        path = tmp_path / f"in.{geometry}.{limit}"
        _input(path, export(limit), spheres, V0, dt, overlap)
        results.append(_lammps(path, V0, dt, overlap))
    (e, t_c), (e_limited, _) = results
    assert abs(e - float(ref.restitution)) < TOL
    assert abs(e_limited - float(ref.restitution_no_attraction)) < TOL
    assert abs(t_c / float(ref.contact_time) - 1) < TOL


@pytest.mark.parametrize("name", ["NonNewtonianDashpot", "Tsuji", "PowerLaw"])
def test_spheres_of_any_size_share_a_type_on_the_plugin_route(name, materials, tmp_path):
    """Polydisperse: the commands exported for one material, 4 mm SS spheres, serve spheres of
    other sizes of it (here 2 mm on 6 mm, and a 1.5 mm one on a BR wall): the plugin takes Hertz's
    K = 4/3 E* sqrt(R*) from each contact's own radii, and LAMMPS collides them as `collide` does
    for that contact (m*, R* of the actual spheres). A `PowerLaw` with its own K keeps it."""
    ss = materials["SS"]
    small, big = (eqx.tree_at(lambda m: m.radius, ss, r) for r in (1e-3, 3e-3))
    model = _models(ss, materials["BR"])[name]
    cases = [
        ("pair", jl.pair_commands(model, ss), jc.Contact.sphere_sphere(small, big), _spheres(small, big)),
        (
            "wall",
            jl.wall_commands(model, ss, materials["BR"]),
            jc.Contact.sphere_wall(eqx.tree_at(lambda m: m.radius, ss, 7.5e-4), materials["BR"]),
            _spheres(eqx.tree_at(lambda m: m.radius, ss, 7.5e-4)),
        ),
    ]
    for geometry, commands, contact, spheres in cases:
        if name == "PowerLaw":
            assert " hertz " not in commands
            continue
        assert " hertz " in commands and "per contact" in commands
        ref = jc.collide(model, contact, V0, **TIGHT)
        dt = jl.elastic_contact_time(model, contact, V0) / STEPS
        path = tmp_path / f"in.{geometry}"
        _input(path, commands, spheres, V0, dt, 1e-12)
        e, t_c = _lammps(path, V0, dt, 1e-12)
        assert abs(e - float(ref.restitution)) < TOL, (geometry, e, float(ref.restitution))
        assert abs(t_c / float(ref.contact_time) - 1) < TOL


def test_the_runner_agrees_with_collide(materials):
    a, b = materials["SS"], materials["BR"]
    model = jc.NonNewtonianDashpot(1.74e5, 1.48)
    ref = jc.collide(model, jc.Contact.sphere_wall(a, b), V0, **TIGHT)
    out = jl.collision(model, a, wall=b, v0=V0)
    assert abs(out.restitution - float(ref.restitution)) < TOL
    assert abs(out.restitution_no_attraction - float(ref.restitution_no_attraction)) < TOL
    assert abs(out.contact_time / float(ref.contact_time) - 1) < TOL
    assert out.contact_time_limited > out.contact_time * 0.999 and "jc/wall/powerlaw" in out.input


def test_lammps_damping_tsuji_misses_its_restitution(materials, tmp_path):
    """LAMMPS 22 Jul 2025's `damping tsuji`, given e = 0.9 for 4 mm steel, gives about 0.928 (its
    α(e) lacks the √2 of Tsuji's effective mass); our explicit Tsuji export gives 0.9."""
    ss = materials["SS"]
    e_young, nu = float(ss.youngs_modulus), float(ss.poisson_ratio)
    contact = jc.Contact.sphere_sphere(ss, ss)
    tsuji = jc.Tsuji.from_restitution(0.9, contact)
    dt = jl.elastic_contact_time(tsuji, contact, V0) / 10_000
    builtin = (
        "comm_modify vel yes\npair_style granular\n"
        f"pair_coeff * * hertz/material {e_young!r} 0.9 {nu!r} damping tsuji tangential linear_nohistory 0 0"
    )
    got = {}
    for label, commands in (("lammps", builtin), ("ours", jl.pair_commands(tsuji, ss))):
        path = tmp_path / f"in.{label}"
        _input(path, commands, _spheres(ss, ss), V0, dt, 1e-12)
        got[label] = _lammps(path, V0, dt, 1e-12)[0]
    assert abs(got["lammps"] - 0.9284) < 1e-3 and abs(got["ours"] - 0.9) < TOL


@pytest.mark.subprocess
def test_the_cli_snippet_is_includable(materials, tmp_path):
    snippet = tmp_path / "in.contact"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "jaxcontact",
            "lammps",
            "--sphere",
            "LCS",
            "--wall",
            "SS",
            "--out",
            str(snippet),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    text = snippet.read_text()
    assert "units si" in text and "Table 3" in text and "jc/wall/powerlaw" in text
    lcs, ss = materials["LCS"], materials["SS"]
    contact = jc.Contact.sphere_wall(lcs, ss)
    model = jc.particle_wall_parameters()["LCS"].model()
    dt = jl.elastic_contact_time(model, contact, V0) / STEPS
    path = tmp_path / "in.drop"
    _input(path, f"include {snippet}", _spheres(lcs), V0, dt, 1e-12)
    e, _ = _lammps(path, V0, dt, 1e-12)
    assert abs(e - float(jc.collide(model, contact, V0, **TIGHT).restitution)) < TOL


def test_import_is_lazy():
    code = (
        "import sys, jaxcontact; assert 'jaxcontact.lammps' not in sys.modules; "
        "import jaxcontact.lammps; assert 'lammps' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)


def test_plugin_is_cached_and_loadable():
    path = jl.plugin_path()
    assert path.is_file() and path == jl.plugin_path() and path.name == "jcplugin.so"
    lmp = jl.lammps_instance()
    try:
        lmp.command(f"plugin load {path}")
        assert lmp.has_style("pair", "jc/powerlaw") and lmp.has_style("fix", "jc/wall/powerlaw")
    finally:
        lmp.close()


def _one_line(exc) -> str:
    message = str(exc.value)
    assert "\n" not in message
    return message


def test_bad_models_get_one_line(materials):
    ss = materials["SS"]
    batch = jc.NonNewtonianDashpot(jnp.array([1e5, 2e5]), 1.5)
    with pytest.raises(ValueError) as exc:
        jl.pair_commands(batch, ss)
    assert "holds 2 values" in _one_line(exc)
    odd = eqx.tree_at(lambda m: m.gamma, jc.PowerLaw(1.5, 1.0, 1.0, 1.0), -1.0)
    with pytest.raises(ValueError) as exc:
        jl.wall_commands(odd, ss, ss)
    assert "supports exponents" in _one_line(exc)
    with pytest.raises(ValueError) as exc:
        jl.pair_commands("hertz", ss)
    assert "force model" in _one_line(exc)
    with pytest.raises(ValueError) as exc:
        jl.wall_commands(jc.Hertz(), ss, ss, plane="wplane")
    assert "`plane`" in _one_line(exc)
    with pytest.raises(ValueError) as exc:
        jl.collision(jc.Hertz(), ss, ss, wall=ss)
    assert "not both" in _one_line(exc)


def test_without_lammps_the_error_says_how_to_install(monkeypatch, materials):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "lammps" else real(name, *a)
    )
    for call in (
        jl.plugin_path,
        jl.lammps_instance,
        lambda: jl.pair_commands(jc.Tsuji(1.0), materials["SS"]),
    ):
        with pytest.raises(ImportError) as exc:
            call()
        assert isinstance(exc.value, jl.LammpsNotInstalled)
        assert 'pip install "jaxcontact[lammps]"' in _one_line(exc)
    # The built-in routes need neither LAMMPS nor the plugin to write their commands.
    assert "pair_style granular" in jl.pair_commands(jc.KuwabaraKono(1e3), materials["SS"])


def test_a_compiler_error_is_shown_whole(monkeypatch, tmp_path):
    compiler = tmp_path / "broken-c++"
    compiler.write_text("#!/bin/sh\necho 'pair_jc_powerlaw.cpp:1: error: simulated' >&2\nexit 3\n")
    compiler.chmod(0o755)
    monkeypatch.setenv("CXX", str(compiler))
    monkeypatch.setenv("JAXCONTACT_CACHE_DIR", str(tmp_path / "cache"))
    with pytest.raises(RuntimeError) as exc:
        jl.plugin_path()
    assert isinstance(exc.value, jl.PluginBuildError)
    assert "exit status 3" in str(exc.value) and "error: simulated" in str(exc.value)


@pytest.mark.subprocess
@pytest.mark.parametrize(
    "arguments, says",
    [
        (["--pair", "SS", "BR"], "give --mu and --n"),
        (["--sphere", "SS", "--model", "hertz", "--damping", "1"], "takes no --damping"),
        (["--sphere", "SS", "--model", "tsuji"], "needs --damping"),
    ],
)
def test_the_cli_rejects_bad_input_in_one_line(arguments, says, tmp_path):
    out = tmp_path / "in.contact"
    proc = subprocess.run(
        [sys.executable, "-m", "jaxcontact", "lammps", *arguments, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 2 and says in proc.stderr and proc.stderr.count("\n") == 1
    assert not out.exists()


def test_elastic_contact_time_closed_forms(materials):
    contact = jc.Contact.sphere_wall(materials["SS"], materials["SS"])
    m, k = float(contact.mass), 1e6
    lsd = jc.LinearSpringDashpot(k, 1.0)
    assert math.isclose(jl.elastic_contact_time(lsd, contact, 1.0), math.pi * math.sqrt(m / k), rel_tol=1e-12)
    hertz = float(jc.collide(jc.Hertz(), contact, 1.0, **TIGHT).contact_time)
    assert math.isclose(jl.elastic_contact_time(jc.Hertz(), contact, 1.0), hertz, rel_tol=1e-9)
