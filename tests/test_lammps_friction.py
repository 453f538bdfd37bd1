"""Friction beside jaxcontact's normal force in LAMMPS (the plugin's tangential history and rolling
resistance), against LAMMPS's own granular styles where they have the same normal force
(Kuwabara-Kono through `damping viscoelastic`): oblique impacts on a plate, a region wall and
between two spheres; Coulomb's law with the whole normal force (a sliding impact's impulse ratio
is μ); head-on collisions with friction on still match `collide`; bad input."""

import math

import pytest

from helpers import TIGHT
import jaxcontact as jc
import jaxcontact.lammps as jl

pytestmark = pytest.mark.slow

KK = jc.KuwabaraKono(3e3)  # C = 3e3 N s m^-3/2
# The same force as a PowerLaw: Hertz's spring and C δ^{1/2} v, which the plugin carries.
KK_PLUGIN = jc.PowerLaw(1.5, 0.5, 1.0, 3e3)
FRICTION = jl.Friction(mu=0.3, damping=0.5, rolling_mu=0.05, rolling_stiffness=1e5, rolling_damping=0.01)
ANGLES = (10, 20, 30, 45, 60, 80)  # degrees from the normal
STEPS = 20_000  # time steps per elastic contact time
ANGLE_TOL = 1e-3  # degrees: the bar for the rebound angle


def _run(commands: str, atoms: list[str], dt: float) -> list[tuple[list[float], list[float]]]:
    """Run one impact in LAMMPS until every atom has left every contact; returns each atom's
    (velocity, angular velocity) in m/s and rad/s, by atom ID."""
    lmp = jl.lammps_instance()
    try:
        lmp.commands_string(
            "\n".join(
                ["units si", "atom_style sphere", "atom_modify map array", "boundary f f f", *atoms, commands]
            )
            + f"\ntimestep {dt!r}\nfix integrate all nve/sphere\nrun {3 * STEPS}\n"
        )
        ids = [int(lmp.extract_atom("id")[i]) for i in range(lmp.get_natoms())]
        v, w = lmp.extract_atom("v"), lmp.extract_atom("omega")
        rows = {n: ([v[i][c] for c in range(3)], [w[i][c] for c in range(3)]) for i, n in enumerate(ids)}
    finally:
        lmp.close()
    return [rows[n] for n in sorted(rows)]


REGIONS = {
    "plane": "plane 0 0 0 0 0 1 side in",
    # The inside of a drum of radius 20 R along x, whose lowest line is z = 0.
    "cylinder": "cylinder x 0 {rc!r} {rc!r} {lo!r} {hi!r} side in",
}


def _on_plate(sphere, theta: float, wall_words: str, region: str | None = None):
    """A sphere hitting the plate z = 0 (or the region `region` of `REGIONS`, touching z = 0 from
    above) at 1 m/s, `theta` degrees from the normal."""
    r, th = float(sphere.radius), math.radians(theta)
    atoms = [
        f"region box block {-40 * r} {40 * r} {-4 * r} {4 * r} {-4 * r} {4 * r}",
        "create_box 1 box",
        f"create_atoms 1 single 0 0 {r * (1 + 1e-7)!r}",  # touches after the setup step
        f"set atom 1 diameter {2 * r!r} density {float(sphere.density)!r}",
        f"velocity all set {math.sin(th)!r} 0 {-math.cos(th)!r}",
    ]
    if region:
        atoms.append("region plate " + REGIONS[region].format(rc=20 * r, lo=-40 * r, hi=40 * r))
    contact = jc.Contact.sphere_wall(sphere, sphere)
    dt = jl.elastic_contact_time(KK, contact, 1.0) / STEPS
    return _run(f"neighbor {0.1 * r} bin\n{wall_words}", atoms, dt)[0]


def _angle(velocity) -> float:
    return math.degrees(math.atan2(velocity[0], velocity[2]))


@pytest.mark.parametrize(
    "region", [None, "plane", "cylinder"], ids=["plane", "region-plane", "region-cylinder"]
)
def test_oblique_impacts_on_a_plate_match_lammps_granular(materials, region):
    """The rebound angle and spin of a sphere hitting a plate obliquely, with Mindlin friction
    (tangential damping) and rolling resistance: the plugin's wall fix against LAMMPS's
    `fix wall/gran granular` (or `wall/gran/region`, on a plane, and inside a drum whose curvature
    enters R*) with the same force: Kuwabara-Kono's; in the drum Hertz's spring and a constant
    dashpot (LAMMPS's viscoelastic damping would scale with R*, jaxcontact's C does not), 10-80°."""
    ss = materials["SS"]
    kwargs = dict(friction=FRICTION, region="plate" if region else None)
    models = (
        (KK, KK_PLUGIN) if region != "cylinder" else (jc.LeeHerrmann(0.5), jc.PowerLaw(1.5, 0.0, 1.0, 0.5))
    )
    builtin, plugin = (jl.wall_commands(model, ss, ss, **kwargs) for model in models)
    assert ("wall/gran/region granular" if region else "wall/gran granular") in builtin
    assert ("jc/wall/region" if region else "jc/wall/powerlaw") in plugin
    assert "tangential mindlin" in plugin and "rolling sds" in plugin
    for theta in ANGLES:
        (v_ref, w_ref), (v, w) = (_on_plate(ss, theta, words, region) for words in (builtin, plugin))
        assert abs(_angle(v) - _angle(v_ref)) < ANGLE_TOL, theta
        assert v_ref[2] > 0 and _angle(v_ref) > 0.5 * theta  # it rebounds, and friction acted:
        assert abs(w_ref[1]) > 1.0  # the sphere spins up
        assert math.isclose(w[1], w_ref[1], rel_tol=1e-8), theta


@pytest.mark.parametrize("sizes", [(1.0, 1.0), (1.0, 0.5)], ids=["equal", "polydisperse"])
def test_oblique_impacts_between_spheres_match_lammps_granular(materials, sizes):
    """Two spheres (both owned by one rank: the history is kept on both) meeting 10-80° off
    their line of centres: `pair_style jc/powerlaw` with friction against `pair_style granular`.
    Equal spheres with Kuwabara-Kono's force; and spheres of radii R and R/2 sharing one type
    (per-contact R* in Hertz's spring, Mindlin's stiffness and the rolling torque) with Hertz's
    spring and a constant dashpot (`damping velocity`), whose C does not depend on the sizes."""
    ss = materials["SS"]
    r = float(ss.radius)
    if sizes[1] == 1.0:
        builtin_model, plugin_model = KK, KK_PLUGIN
    else:
        builtin_model, plugin_model = jc.LeeHerrmann(0.5), jc.PowerLaw(1.5, 0.0, 1.0, 0.5)
    builtin = jl.pair_commands(builtin_model, ss, friction=FRICTION)
    plugin = jl.pair_commands(plugin_model, ss, friction=FRICTION)
    assert "pair_style granular" in builtin and "pair_style jc/powerlaw" in plugin
    assert "newton off on" in plugin
    ra, rb = (r * k for k in sizes)
    dt = jl.elastic_contact_time(KK, jc.Contact.sphere_sphere(ss, ss), 1.0) / STEPS
    for theta in ANGLES:
        th = math.radians(theta)
        gap = (ra + rb) * (1 + 1e-7)  # they touch after the setup step (see the docs)
        atoms = [
            f"region box block {-40 * r} {40 * r} {-40 * r} {40 * r} {-4 * r} {4 * r}",
            "create_box 1 box",
            "create_atoms 1 single 0 0 0",
            f"create_atoms 1 single {gap * math.cos(th)!r} {gap * math.sin(th)!r} 0",
            f"set atom 1 diameter {2 * ra!r} density {float(ss.density)!r}",
            f"set atom 2 diameter {2 * rb!r} density {float(ss.density)!r}",
            "velocity all set 0 0 0",
            "set atom 1 vx 1.0",
        ]
        ref, got = (_run(f"neighbor {0.1 * r} bin\n{c}", atoms, dt) for c in (builtin, plugin))
        for (v_ref, w_ref), (v, w) in zip(ref, got, strict=True):
            assert max(abs(a - b) for a, b in zip(v, v_ref, strict=True)) < 1e-8, theta
            assert max(abs(a - b) for a, b in zip(w, w_ref, strict=True)) < 1e-8 * max(map(abs, w_ref)), theta
        assert abs(ref[1][1][2]) > 1.0  # the struck sphere spins: friction acted


def _spring_share(model, contact, v0: float) -> float:
    """∫F_spring dt / ∫F dt over a head-on impact at v0 (m/s) with F clipped at 0, by scipy's
    DOP853: the share of the normal impulse a Coulomb limit on the spring force alone would see."""
    from scipy.integrate import solve_ivp

    k, c, mass = (
        float(x) for x in (contact.hertz_stiffness, model.damping_coefficient(contact), contact.mass)
    )
    n = float(model.exponents()[2])

    def field(t, y):
        d = max(y[0], 0.0)
        force = max(k * d**1.5 + c * d * math.copysign(abs(y[1]) ** n, y[1]), 0.0)
        return [y[1], -force / mass, k * d**1.5, force]

    def parted(t, y):
        return y[0] if t > 0 else 1.0

    parted.terminal, parted.direction = True, -1
    sol = solve_ivp(
        field, (0.0, 1.0), [0.0, v0, 0.0, 0.0], method="DOP853", events=parted, rtol=1e-11, atol=1e-16
    )
    return sol.y[2, -1] / sol.y[3, -1]


def test_a_sliding_impact_takes_mu_times_the_whole_normal_impulse(materials):
    """Coulomb's limit sees the whole power-law normal force (spring and dashpot): a sphere that
    slides through its whole contact takes the tangential impulse μ·J_n exactly, J_n its normal
    impulse (with `limit_damping`, so that F_n ≥ 0 and ∫|F_n| = J_n), and the spin
    ω = 5/2·μ·J_n/(m R) of a solid sphere. The paper's model through the plugin, damped heavily
    enough that a limit on the spring force alone would give 1.7 % less (scipy, below)."""
    lcs, ss = materials["LCS"], materials["SS"]
    model = jc.NonNewtonianDashpot(5e6, 1.48)
    mu = 0.1
    sliding = jl.Friction(mu=mu, tangential="linear_history", stiffness=1e10)
    words = jl.wall_commands(model, lcs, ss, friction=sliding, limit_damping=True)
    assert "jc/wall/powerlaw" in words
    theta = 80.0
    v, w = _on_plate(lcs, theta, words)
    vz0, vx0 = math.cos(math.radians(theta)), math.sin(math.radians(theta))
    normal, tangential = v[2] + vz0, vx0 - v[0]  # impulses per unit mass, m/s
    assert normal > 1.3 * vz0  # it rebounds
    assert math.isclose(tangential, mu * normal, rel_tol=1e-4)
    assert math.isclose(w[1], 2.5 * mu * normal / float(lcs.radius), rel_tol=1e-4)
    assert v[0] - float(lcs.radius) * w[1] > 0.5 * vx0  # still sliding when it leaves
    share = _spring_share(model, jc.Contact.sphere_wall(lcs, ss), vz0)
    assert abs(tangential - mu * share * normal) > 0.01 * tangential


@pytest.mark.parametrize("wall", [False, True], ids=["sphere-sphere", "sphere-wall"])
def test_head_on_collisions_with_friction_match_collide(materials, wall):
    """Friction on, head-on: LAMMPS's restitution and contact time still match `collide`'s to
    2e-5, on the plugin's route (the paper's non-Newtonian dashpot)."""
    model = jc.NonNewtonianDashpot(1.74e5, 1.48)
    a, b = materials["LCS"], materials["SS"]
    kwargs = dict(wall=b) if wall else dict(sphere_b=b)
    got = jl.collision(model, a, v0=1.2, friction=FRICTION, **kwargs)
    assert "tangential mindlin" in got.input
    contact = jc.Contact.sphere_wall(a, b) if wall else jc.Contact.sphere_sphere(a, b)
    ref = jc.collide(model, contact, 1.2, **TIGHT)
    assert abs(got.restitution - float(ref.restitution)) < 2e-5
    assert abs(got.restitution_no_attraction - float(ref.restitution_no_attraction)) < 2e-5
    assert abs(got.contact_time / float(ref.contact_time) - 1) < 2e-5


def test_plugin_friction_refuses_newton_on(materials):
    ss = materials["SS"]
    commands = jl.pair_commands(KK_PLUGIN, ss, friction=FRICTION).replace("newton off on", "newton on")
    lmp = jl.lammps_instance()
    try:
        lmp.commands_string("units si\natom_style sphere\nregion box block -1 1 -1 1 -1 1\ncreate_box 1 box")
        lmp.commands_string(commands)
        with pytest.raises(Exception, match="newton off on"):
            lmp.command("run 0")
    finally:
        lmp.close()


@pytest.mark.parametrize(
    "kwargs, says",
    [
        (dict(mu=-0.1), "mu"),
        (dict(mu=float("nan")), "mu"),
        (dict(mu=0.3, tangential="coulomb"), "tangential"),
        (dict(mu=0.3, tangential="linear_history"), "stiffness"),
        (dict(mu=0.3, stiffness=0.0), "stiffness"),
        (dict(mu=0.3, rolling_mu=0.1), "rolling_stiffness"),
        (dict(mu=0.3, rolling_stiffness=1e5), "rolling_mu"),
        (dict(mu=0.3, damping=-1.0), "damping"),
    ],
)
def test_bad_friction_gets_one_line(kwargs, says):
    with pytest.raises(ValueError, match=says) as info:
        jl.Friction(**kwargs)
    assert "\n" not in str(info.value)


def test_friction_needs_a_friction_object_and_a_region_id(materials):
    ss = materials["SS"]
    with pytest.raises(ValueError, match="Friction"):
        jl.pair_commands(KK, ss, friction=0.3)
    with pytest.raises(ValueError, match="region"):
        jl.wall_commands(KK, ss, ss, region="no such region")


def test_mindlin_stiffness_closed_form():
    """8·G* with 1/G* = Σ (2 − ν)/G, G = E/(2(1 + ν)): two equal steels, E = 2e11 Pa, ν = 0.3."""
    steel = jc.Material(2e11, 0.3, 7800.0, 1e-3)
    shear = 2e11 / 2.6
    assert math.isclose(jl.mindlin_stiffness(steel, steel), 8.0 / (2 * 1.7 / shear), rel_tol=1e-14)


def _mpi():
    """(mpirun, lmp, environment) from the settling example, which finds the wheels' programs."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parent.parent / "examples" / "lammps_settling" / "run.py"
    spec = importlib.util.spec_from_file_location("lammps_settling_run", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.lammps_paths()


def _dump(path) -> dict[int, list[float]]:
    lines = path.read_text().splitlines()
    start = lines.index(next(line for line in lines if line.startswith("ITEM: ATOMS"))) + 1
    return {int(row.split()[0]): [float(w) for w in row.split()[1:]] for row in lines[start:]}


@pytest.mark.subprocess
def test_histories_follow_atoms_across_ranks(tmp_path):
    """Contact histories move with their atoms between MPI ranks. On 2 ranks split at x = L/2, a
    sphere sliding on the floor crosses the boundary mid-contact, and two spheres drifting at
    10 m/s cross it while they collide obliquely; the outcome equals the 1-rank run's to 1e-9.
    Gravity is tilted by 5° along x, so the rolling sphere holds a static friction force in its
    tangential spring when it crosses (and accelerates at 5/7·g·sin 5°, a rolling solid sphere's
    closed form); a history lost on the way would let it slip."""
    import subprocess

    soft = jc.Material(1e8, 0.3, 7850.0, 2e-3)  # a soft steel-like sphere: few time steps
    r, mass = float(soft.radius), float(soft.mass)
    contact = jc.Contact.sphere_wall(soft, soft)
    model = jc.PowerLaw(1.5, 0.5, 1.0, 20.0)  # Hertz with a linear dashpot C δ^{1/2} v
    rub = jl.Friction(mu=0.3, damping=1.0)
    sit = (mass * 9.81 / float(contact.hertz_stiffness)) ** (2 / 3)  # static overlap, m
    t_c = jl.elastic_contact_time(model, contact, 1.0)
    box, v_roll, drift, steps = 40 * r, 0.3, 10.0, 12000
    tilt, duration = math.radians(5.0), steps * t_c / 50
    x_pair = box / 2 - drift * t_c / 2  # the pair crosses x = L/2 halfway through its contact
    text = "\n".join(
        [
            "units si",
            "atom_style sphere",
            "atom_modify map array",
            "boundary p p f",
            "processors * 1 1",
            f"region box block 0 {box!r} 0 {box!r} 0 {20 * r!r}",
            "create_box 1 box",
            f"create_atoms 1 single {box / 2 - v_roll * duration / 2!r} {box / 4!r} {r - sit!r}",
            f"create_atoms 1 single {x_pair!r} {box / 2!r} {10 * r!r}",
            f"create_atoms 1 single {x_pair!r} {box / 2 + 2 * r * (1 - 1e-9)!r} {10 * r!r}",
            f"set type 1 diameter {2 * r!r} density {float(soft.density)!r}",
            "velocity all set 0 0 0",
            f"set atom 1 vx {v_roll!r} omega 0 {v_roll / r!r} 0",
            f"set atom 2 vx {drift!r} vy 1.0 vz 0.5",
            f"set atom 3 vx {drift!r}",
            jl.pair_commands(model, soft, friction=rub),
            jl.wall_commands(model, soft, soft, friction=rub),
            f"neighbor {0.4 * r!r} bin",
            "neigh_modify delay 0 every 1 check yes",
            f"fix gravity all gravity 9.81 vector {math.sin(tilt)!r} 0 {-math.cos(tilt)!r}",
            "fix integrate all nve/sphere",
            f"timestep {t_c / 50!r}",
            f"run {steps}",
            "write_dump all custom final.dump id x y z vx vy vz omegax omegay omegaz "
            "modify sort id format float %.17g",
            "",
        ]
    )
    mpirun, lmp, env = _mpi()
    finals = []
    for ranks in (1, 2):
        folder = tmp_path / f"np{ranks}"
        folder.mkdir()
        (folder / "in.cross").write_text(text)
        proc = subprocess.run(
            [mpirun, "-np", str(ranks), lmp, "-in", "in.cross", "-log", "log.lammps", "-screen", "none"],
            cwd=folder, env=env, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
        finals.append(_dump(folder / "final.dump"))
    one, two = finals
    for atom in (1, 2, 3):
        scale = max(abs(x) for x in one[atom][3:])
        assert max(abs(a - b) for a, b in zip(one[atom][3:], two[atom][3:], strict=True)) < 1e-9 * scale, atom
    # Sphere 1 crossed x = L/2 rolling, and accelerated as a rolling sphere does.
    x, _, _, vx, _, _, _, wy, _ = one[1]
    assert x > box / 2 + 1e-3
    assert math.isclose(vx, v_roll + 5 / 7 * 9.81 * math.sin(tilt) * duration, rel_tol=1e-3)
    assert math.isclose(wy * r, vx, rel_tol=1e-3)
    # Friction acted between 2 and 3: both spin about x.
    assert min(abs(one[2][6]), abs(one[3][6])) > 10.0
