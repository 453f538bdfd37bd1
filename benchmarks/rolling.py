"""SDS rolling resistance in `collide_oblique` against LAMMPS (its `rolling sds`, through LAMMPS's
own granular styles and through the plugin) and against its closed form where both channels slip
throughout. Chung & Ooi's test 6 sphere (aluminium alloy, R = 0.1 m) spinning onto a rigid plane
at 0.2 m/s with μ = 0.4 and μr = 0.05, kr = 1e6 N/m, and test 8's sphere onto a heavy one.
Prints one table, appends it to `benchmarks/RESULTS.md`, and draws docs/figures/rolling.png
(the page docs/oblique.md).

Also measures what a time-stepping code makes of a rolling dashpot beside a δ^(1/4) normal
dashpot (Tsuji's): the exact solution sticks from touch with the spring holding the dashpot's
force, and a time step resolves that only as dt^(1/4) (docs/oblique.md).

Needs LAMMPS (`pip install 'jaxcontact[lammps]'`). Run: `.venv/bin/python benchmarks/rolling.py`.
"""

import pathlib
import sys

import jax

jax.config.update("jax_enable_x64", True)
import matplotlib  # noqa: E402

matplotlib.use("Agg")
from _common import Log  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402
import jaxcontact.lammps as jl  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))  # the cases, shared with the tests
from chung_ooi_cases import AL_ALLOY_33, AL_ALLOY_140, HEAVY, rigid_plane, star, tsuji  # noqa: E402

V0 = 0.2  # m/s
SPINS = np.array([0.3, 1.0, 2.0, 4.0, 6.0, 10.0, 21.0])  # rad/s
FIGURE = ROOT / "docs" / "figures" / "rolling.png"


def _friction(g_star, rolling_damping, rolling=True):
    extra = dict(rolling_mu=0.05, rolling_stiffness=1e6, rolling_damping=rolling_damping) if rolling else {}
    return jc.Friction(mu=0.4, stiffness=8 * g_star, **extra)


def _case(a, b, e, rolling_damping, steps=20_000, rolling=True):
    """(ours, LAMMPS): the spins after the impacts at SPINS, rad/s."""
    if b is None:
        ball, plane = rigid_plane(a)
        contact, bodies, kw = jc.Contact.sphere_wall(ball, plane), None, dict(wall=plane)
        spheres, g_star = (ball,), star(ball)[1]
    else:
        contact, bodies, kw = jc.Contact.sphere_sphere(a, b), jc.Bodies.spheres(a, b), {}
        spheres, g_star = (a, b), star(a, b)[1]
    damping = 0.0 if e == 1.0 else float(jc.Tsuji.from_restitution(e, contact).damping)
    fr = _friction(g_star, rolling_damping, rolling)
    ours = jc.collide_oblique(tsuji(damping), fr, contact, V0, 0.0, SPINS, bodies=bodies, rtol=1e-10)
    lammps_model = jc.Hertz() if e == 1.0 else jc.PowerLaw(1.5, 0.25, 1.0, damping)
    theirs = [
        jl.oblique_collision(
            lammps_model, *spheres, v0=V0, spin=w, friction=fr, steps_per_contact=steps, **kw
        ).spin
        for w in SPINS
    ]
    return np.asarray(ours.spin), np.asarray(theirs)


def main():
    log = Log(__file__)
    log.machine()
    radius = AL_ALLOY_33.radius
    log.say("spins after the impact, rad/s; the difference in units of vn/R (the tests' 1e-3)")
    log.say("| case | route | spin 0.3 → | spin 6 → | spin 21 → | max abs(ours − LAMMPS)·R/vn |")
    log.say("|---|---|---|---|---|---|")
    rows = {}
    for name, a, b, e, gr, route in (
        ("on the plane, e = 1, γr = 30 N s/m", AL_ALLOY_33, None, 1.0, 30.0, "granular"),
        ("on the plane, e = 0.5, γr = 0", AL_ALLOY_33, None, 0.5, 0.0, "plugin"),
        ("onto the heavy sphere, e = 0.5, γr = 0", AL_ALLOY_140, HEAVY, 0.5, 0.0, "plugin"),
    ):
        ours, theirs = _case(a, b, e, gr)
        rows[name] = (ours, theirs)
        r = a.radius
        log.say(
            f"| {name} | {route} | {ours[0]:.6f} (LAMMPS {theirs[0]:.6f}) | {ours[4]:.6f} ({theirs[4]:.6f}) "
            f"| {ours[-1]:.6f} ({theirs[-1]:.6f}) | {np.max(np.abs(ours - theirs)) * r / V0:.1e} |"
        )
    log.say("")
    log.say("a rolling dashpot beside Tsuji's δ^(1/4) dashpot (on the plane, e = 0.5, γr = 30 N s/m):")
    for steps in (20_000, 80_000):
        ours, theirs = _case(AL_ALLOY_33, None, 0.5, 30.0, steps)
        log.say(
            f"  {steps} steps per contact: max abs(ours − LAMMPS)·R/vn = "
            f"{np.max(np.abs(ours - theirs)) * radius / V0:.1e} "
            f"(spin 6 → ours {ours[4]:.6f}, LAMMPS {theirs[4]:.6f})"
        )
    plain, _ = _case(AL_ALLOY_33, None, 1.0, 30.0, rolling=False)
    log.append()

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ours, theirs = rows["on the plane, e = 1, γr = 30 N s/m"]
    ax.plot(SPINS, plain / SPINS, "k--", label="ours, e = 1, no rolling resistance")
    ax.plot(SPINS, ours / SPINS, "C0-", label="ours, e = 1, γr = 30 N s/m")
    ax.plot(SPINS, theirs / SPINS, "C0o", mfc="none", label="LAMMPS granular, e = 1")
    ours, theirs = rows["on the plane, e = 0.5, γr = 0"]
    ax.plot(SPINS, ours / SPINS, "C1-", label="ours, e = 0.5, γr = 0")
    ax.plot(SPINS, theirs / SPINS, "C1s", mfc="none", label="LAMMPS plugin, e = 0.5")
    ax.set_xscale("log")
    ax.set_xlabel("spin at touch ω0, rad/s")
    ax.set_ylabel("ω after / ω0")
    ax.set_title("Al-alloy sphere spinning onto a plane at 0.2 m/s: μ = 0.4, μr = 0.05, kr = 1e6 N/m")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=120)
    print(f"wrote {FIGURE}")


if __name__ == "__main__":
    main()
