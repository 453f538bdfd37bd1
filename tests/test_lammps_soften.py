"""Softened stiffness that keeps the restitution (`jaxcontact.lammps.soften`, and `youngs_modulus=`
of `pair_commands`/`wall_commands` and `jaxcontact lammps --soften`): the re-calibrated damping
against the closed form that keeps the dimensionless group Λ, C_soft = C·(E*_soft/E*)^((1+β)/(α+1)),
the restitution kept against an independent solve (scipy), the coefficients written for LAMMPS,
and the refusals. LAMMPS itself is not needed: the plugin's path is given, not built."""

import math
import re

import pytest

from helpers import reference_collision
import jaxcontact as jc
from jaxcontact._cli.main import main
import jaxcontact.lammps as jl

pytestmark = pytest.mark.slow

RANGE = (0.5, 3.0)  # m/s
E_SOFT = 1e8  # Pa
PLUGIN = "/nowhere/jcplugin.so"  # named in `plugin load`, never built here


@pytest.fixture(scope="module")
def lcs(materials):
    sphere, wall = materials["LCS"], materials["SS"]
    soft = [jl._soften.softened(m, E_SOFT) for m in (sphere, wall)]
    return sphere, wall, jc.Contact.sphere_wall(sphere, wall), jc.Contact.sphere_wall(*soft)


def _closed_form(model, contact, soft_contact):
    """The damping that keeps Λ = C·K^-(1+β)/(α+1)·(m* v0²)^((β-α)/(α+1))·v0^γ at every v0."""
    alpha, beta, _ = (float(x) for x in model.exponents())
    ratio = float(soft_contact.modulus) / float(contact.modulus)
    return float(model.damping_coefficient(contact)) * ratio ** ((1 + beta) / (alpha + 1))


@pytest.mark.parametrize("name", ["NonNewtonianDashpot", "KuwabaraKono"])
def test_softening_rescales_the_damping_as_the_dimensionless_group_requires(lcs, name):
    sphere, wall, contact, soft_contact = lcs
    model = (
        jc.particle_wall_parameters()["LCS"].model()
        if name == "NonNewtonianDashpot"
        else jc.KuwabaraKono(2e4)
    )
    out = jl.soften(model, contact, soft_contact, RANGE, youngs_modulus=E_SOFT)
    assert math.isclose(
        float(out.model.damping_coefficient(soft_contact)),
        _closed_form(model, contact, soft_contact),
        rel_tol=1e-6,
    )
    if name == "NonNewtonianDashpot":
        assert abs(float(out.model.n) - float(model.n)) < 1e-6
    assert out.max_change < 1e-6
    assert out.velocities[0] == pytest.approx(RANGE[0]) and out.velocities[-1] == pytest.approx(RANGE[1])
    # The restitution kept, by an independent solve of both collisions (scipy, tight).
    alpha, beta, gamma = (float(x) for x in model.exponents())
    for v0 in (0.5, 1.7, 3.0):
        e = [
            reference_collision(
                float(c.mass), float(m.stiffness(c)), float(m.damping_coefficient(c)), alpha, beta, gamma, v0,
                rtol=1e-11,
            ).restitution
            for m, c in ((model, contact), (out.model, soft_contact))
        ]  # fmt: skip
        assert abs(e[1] - e[0]) < 1e-7
    # Softer contacts last longer: t_c ∝ E*^(-2/5) for Hertz's spring at a given Λ.
    expected = (float(soft_contact.modulus) / float(contact.modulus)) ** -0.4
    assert out.contact_time_ratio == pytest.approx(expected, rel=1e-4)
    assert "softened: E = 1e+08 Pa" in out.comment() and "kept: e(v0) over 0.5-3 m/s" in out.comment()


@pytest.mark.parametrize(
    "n, limit_damping",
    [(0.05, False), (0.2, False), (4.5, False), (1.72, True)],
    ids=["shear-thinning-n0.05", "shear-thinning-n0.2", "shear-thickening-n4.5", "limit-damping"],
)
def test_softening_at_the_ends_of_the_accepted_range(lcs, n, limit_damping):
    """The ends of the range: strongly shear-thinning (n = 0.05 and 0.2, the |v|^n dashpot stiff at
    v → 0) and a strongly shear-thickening (n = 4.5, of n ≤ 5) dashpot, each with e = 0.6 at
    1.7 m/s (about); and `limit_damping`, where what is kept is e without attraction (the force clipped at
    0 near separation). The closed form of Λ still holds, and scipy confirms the e kept."""
    sphere, wall, contact, soft_contact = lcs
    # The master table spans 0.2 ≤ n ≤ 3: beyond it, μ of the same damping force at 1.7 m/s as
    # the table's end's.
    table_n = min(max(n, 0.2), 3.0)
    mu = float(jc.NonNewtonianDashpot.from_restitution(0.6, 1.7, table_n, contact).mu) * 1.7 ** (table_n - n)
    model = jc.NonNewtonianDashpot(mu, n)
    out = jl.soften(model, contact, soft_contact, RANGE, youngs_modulus=E_SOFT, limit_damping=limit_damping)
    assert math.isclose(
        float(out.model.damping_coefficient(soft_contact)),
        _closed_form(model, contact, soft_contact),
        rel_tol=1e-6,
    )
    assert abs(float(out.model.n) - n) < 1e-6
    assert out.max_change < 1e-6
    field = "restitution_no_attraction" if limit_damping else "restitution"
    for v0 in RANGE:
        e = [
            getattr(
                reference_collision(
                    float(c.mass), float(m.stiffness(c)), float(m.damping_coefficient(c)), 1.5, 1.0, n, v0,
                    rtol=1e-11,
                ),
                field,
            )
            for m, c in ((model, contact), (out.model, soft_contact))
        ]  # fmt: skip
        assert abs(e[1] - e[0]) < 1e-7
        assert 0.05 < e[0] < 0.999  # the dashpot acts at both ends of the range


def test_the_commands_carry_the_softened_coefficients_and_say_so(lcs):
    sphere, wall, contact, soft_contact = lcs
    model = jc.particle_wall_parameters()["LCS"].model()
    kw = dict(youngs_modulus=E_SOFT, velocity_range=RANGE, plugin=PLUGIN)
    text = jl.wall_commands(model, sphere, wall, **kw)
    fix = next(line for line in text.splitlines() if line.startswith("fix ")).split()
    assert fix[3:5] == ["jc/wall/powerlaw", "hertz"]  # the plugin takes K = 4/3 E* sqrt(R) from E*
    modulus, c, beta, gamma = (float(x) for x in fix[5:9])
    assert math.isclose(modulus, float(soft_contact.modulus), rel_tol=1e-12)
    assert math.isclose(c, _closed_form(model, contact, soft_contact), rel_tol=1e-6)
    assert beta == 1.0 and abs(gamma - float(model.n)) < 1e-6
    assert re.search(r"^# softened: E = 1e\+08 Pa .* kept: e\(v0\) over 0\.5-3 m/s within", text, re.M)
    # Pairs: each sphere/sphere contact softened on its own (E* = E/(2(1-ν²)) for like spheres).
    pair = jl.pair_commands(model, sphere, **kw)
    coeff = next(line for line in pair.splitlines() if line.startswith("pair_coeff"))
    soft_pair = jc.Contact.sphere_sphere(*(jl._soften.softened(sphere, E_SOFT),) * 2)
    true_pair = jc.Contact.sphere_sphere(sphere, sphere)
    assert math.isclose(float(coeff.split()[5]), _closed_form(model, true_pair, soft_pair), rel_tol=1e-6)
    assert "softened: E = 1e+08 Pa" in pair
    # Without softening the commands are as before.
    assert "softened" not in jl.wall_commands(model, sphere, wall, plugin=PLUGIN)


def test_softening_is_refused_with_the_reason(lcs, materials):
    sphere, wall, contact, soft_contact = lcs
    model = jc.particle_wall_parameters()["LCS"].model()
    with pytest.raises(jl.SofteningRefused, match="stiffness K is its own parameter"):
        jl.soften(jc.LinearSpringDashpot(1e5, 0.3), contact, soft_contact, RANGE, youngs_modulus=E_SOFT)
    # The re-calibration is good to the solver's ~1e-8: a tolerance below that cannot be kept.
    with pytest.raises(jl.SofteningRefused, match=r"no damping of NonNewtonianDashpot's form keeps e\(v0\)"):
        jl.soften(model, contact, soft_contact, RANGE, youngs_modulus=E_SOFT, tolerance=1e-13)
    with pytest.raises(ValueError, match="needs `velocity_range`"):
        jl.wall_commands(model, sphere, wall, youngs_modulus=E_SOFT, plugin=PLUGIN)
    with pytest.raises(ValueError, match="only used with `youngs_modulus`"):
        jl.wall_commands(model, sphere, wall, velocity_range=RANGE, plugin=PLUGIN)
    for bad in ((3.0, 0.5), (0.0, 1.0), "fast"):
        with pytest.raises(ValueError, match="velocity_range"):
            jl.soften(model, contact, soft_contact, bad, youngs_modulus=E_SOFT)
    with pytest.raises(ValueError, match="youngs_modulus"):
        jl.soften(model, contact, soft_contact, RANGE, youngs_modulus=-1.0)


def test_the_cli_softens_and_refuses_without_a_range(tmp_path, capsys):
    out = tmp_path / "in.contact"
    args = ["lammps", "--sphere", "LCS", "--wall", "SS", "--model", "kuwabara-kono", "--damping", "2e4"]
    assert main([*args, "--soften", "1e8", "--velocities", "0.5", "3", "--out", str(out)]) == 0
    text = out.read_text()
    assert "# Softened: every material's E = 1e+08 Pa" in text and text.count("softened: E = 1e+08 Pa") == 2
    hertz = [line for line in text.splitlines() if " hertz " in line]
    assert hertz and all("damping viscoelastic" in line for line in hertz)
    assert main([*args, "--soften", "1e8", "--out", str(tmp_path / "x")]) == 2
    assert "needs `velocity_range`" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
