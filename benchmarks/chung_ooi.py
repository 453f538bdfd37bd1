"""Chung & Ooi's eight benchmark tests (Granular Matter 13, 2011), with the cases of LIGGGHTS-PFM's
scripts (tests/chung_ooi_cases.py): ours (`collide`, `collide_oblique`), the analytical result
where one exists, and LAMMPS from the export (its granular styles for Hertz's elastic spring, the
plugin for Tsuji's dashpot). Prints one table, appends it to `benchmarks/RESULTS.md`, and draws a
figure per test into docs/figures/ (the page docs/contact-benchmarks.md). Test 4's figure adds
Kharaz, Gorham & Salman's measurements (data/, digitised from their figures by others) and the
five tangential variants.

Needs LAMMPS (`pip install 'jaxcontact[lammps]'`). Run: `.venv/bin/python benchmarks/chung_ooi.py`.
"""

import math
import pathlib
import sys
import time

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
from chung_ooi_cases import (  # noqa: E402
    AL_ALLOY_33,
    AL_ALLOY_140,
    ALUMINA,
    friction,
    GLASS,
    HEAVY,
    rigid_plane,
    star,
    STEEL,
    tsuji,
)
from mbf_reference import chung_ooi_psi2, simulate  # noqa: E402

FIGURES = ROOT / "docs" / "figures"
TANGENTIAL = ("mindlin", "mindlin/force", "mindlin_rescale", "mindlin_rescale/force", "linear_history")
OURS, LIMIT, LAMMPS, MEASURED = "C0", "k", "C3", "C2"


def _lammps_wall(model, ball, plane, fr, vn, vt, spin):
    vn, vt, spin = np.broadcast_arrays(vn, vt, spin)
    rows = [
        jl.oblique_collision(model, ball, wall=plane, v0=a, vt0=b, spin=c, friction=fr)
        for a, b, c in zip(vn.flat, vt.flat, spin.flat, strict=True)
    ]
    return {
        k: np.array([getattr(r, k) for r in rows]) for k in ("restitution", "tangential_velocity", "spin")
    }


def _measured() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Kharaz et al.'s curves: {quantity: (incidence angles in rad, values in SI units)}."""
    data = jc.kharaz_measurements()
    return {q: data.of(q) for q in ("tangential_restitution", "rebound_angle", "rebound_spin")}


def normal_tests(log: Log) -> None:
    """Tests 1-3: Hertz's δ_max, F_max and contact time; e equal to the input."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    al_ball, al_plane = rigid_plane(AL_ALLOY_33)
    cases = [
        ("test 1: two glass spheres, ±10 m/s", GLASS, GLASS, None, 20.0),
        ("test 2: Al alloy on a rigid plane, 0.2 m/s", al_ball, None, al_plane, 0.2),
    ]
    for ax, (label, a, b, plane, v) in zip(axes[:2], cases, strict=True):
        if plane is not None:
            contact, (e_star, _, r_star, m_star) = jc.Contact.sphere_wall(a, plane), star(a)
        else:
            contact, (e_star, _, r_star, m_star) = jc.Contact.sphere_sphere(a, b), star(a, b)
        k = 4 / 3 * e_star * math.sqrt(r_star)
        delta = (15 * m_star * v**2 / (16 * e_star * math.sqrt(r_star))) ** 0.4
        t_c = 0.8 * math.exp(math.lgamma(0.4) + math.lgamma(0.5) - math.lgamma(0.9)) * delta / v
        ours = jc.collide(tsuji(), contact, v, rtol=1e-12, atol=1e-14)
        path = jc.trajectory(tsuji(), contact, v, n=200, rtol=1e-12, atol=1e-14)
        lam = jl.collision(jc.Hertz(), a, b, wall=plane, v0=v, steps_per_contact=20_000)
        log.say(
            f"| {label} | δ_max {float(ours.max_overlap):.6e} m, t_c {float(ours.contact_time):.6e} s | "
            f"{delta:.6e} m, {t_c:.6e} s | t_c {lam.contact_time:.6e} s, e {lam.restitution:.6f} | "
            f"{abs(float(ours.max_overlap) / delta - 1):.1e}, "
            f"{abs(float(ours.contact_time) / t_c - 1):.1e} | "
            f"{abs(lam.contact_time / float(ours.contact_time) - 1):.1e} |"
        )
        d = np.asarray(path.overlap)
        ax.plot(1e6 * d, -np.asarray(path.force), color=OURS, label="ours (collide)")
        grid = np.linspace(0, delta, 50)
        ax.plot(1e6 * grid, k * grid**1.5, "--", color=LIMIT, label="Hertz: K·δ^1.5")
        ax.plot([1e6 * delta], [k * delta**1.5], "o", color=LIMIT, mfc="none", label="Hertz's δ_max")
        ax.set(xlabel="overlap δ (µm)", ylabel="force (N)", title=label)
        ax.text(
            0.02,
            0.7,
            f"t_c: ours {float(ours.contact_time):.4e} s\nLAMMPS {lam.contact_time:.4e} s",
            transform=ax.transAxes,
            fontsize=8,
        )
        ax.legend(fontsize=8)
    ball, plane = rigid_plane(ALUMINA)
    contact = jc.Contact.sphere_wall(ball, plane)
    e_in = np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    ours, lam = [], []
    for e in e_in:
        c = float(jc.Tsuji.from_restitution(e, contact).damping) if e < 1 else 0.0
        ours.append(float(jc.collide(tsuji(c), contact, 3.9, rtol=1e-12, atol=1e-14).restitution))
        lam.append(
            jl.collision(
                jc.PowerLaw(1.5, 0.25, 1.0, c), ball, wall=plane, v0=3.9, steps_per_contact=20_000
            ).restitution
        )
    ours, lam = np.array(ours), np.array(lam)
    log.say(
        f"| test 3: alumina, 3.9 m/s, e = 0.2-1 | e {np.array2string(ours, precision=8)} | e = the input | "
        f"e {np.array2string(lam, precision=5)} | {np.max(np.abs(ours - e_in)):.1e} | "
        f"{np.max(np.abs(lam - ours)):.1e} |"
    )
    ax = axes[2]
    ax.plot(e_in, e_in, "--", color=LIMIT, label="e = the input")
    ax.plot(e_in, ours, "o", color=OURS, label="ours (collide)")
    ax.plot(e_in, lam, "x", color=LAMMPS, ms=9, label="LAMMPS (plugin)")
    ax.set(xlabel="e, input", ylabel="e, out", title="test 3: alumina on a rigid plane, 3.9 m/s")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(FIGURES / "chung_ooi_tests_1_3.png", dpi=110)
    plt.close(fig)


def _series(out, key):
    return {
        "e_t": np.asarray(out.tangential_restitution),
        "spin": np.asarray(out.spin),
        "angle": np.degrees(np.asarray(out.rebound_angle)),
    }[key]


PANELS = (
    ("e_t", "tangential restitution e_t (centre)", "tangential_restitution", 1.0),
    ("spin", "rebound spin ω (rad/s)", "rebound_spin", -1.0),
    ("angle", "rebound angle (centre, °)", "rebound_angle", 180.0 / math.pi),
)


def _plot_measured(ax, measured, quantity, factor):
    angles, values = measured[quantity]
    ax.plot(
        np.degrees(angles),
        factor * values,
        "s",
        color=MEASURED,
        mfc="none",
        label="Kharaz et al., measured (digitised)",
    )


def test_4(log: Log) -> None:
    """Alumina on a rigid plane at 3.9 m/s, μ = 0.092, e = 0.98 (the script's): e_t, ω and the
    rebound angle at the centre against Θ, for the five variants; the sliding limits; LAMMPS
    (the plugin, `mindlin`); Kharaz et al.'s measurements."""
    ball, plane = rigid_plane(ALUMINA)
    contact = jc.Contact.sphere_wall(ball, plane)
    damping = float(jc.Tsuji.from_restitution(0.98, contact).damping)
    stiffness = 8 * star(ball)[1]
    theta = np.radians(np.linspace(1.0, 89.0, 89))
    vn, vt = 3.9 * np.cos(theta), 3.9 * np.sin(theta)
    runs = {
        v: jc.collide_oblique(
            tsuji(damping),
            jc.Friction(mu=0.092, stiffness=stiffness, tangential=v),
            contact,
            vn,
            vt,
            rtol=1e-10,
        )
        for v in TANGENTIAL[:4]
    }
    ours = runs["mindlin"]
    e = np.asarray(ours.normal.restitution)
    mu, radius = 0.092, ALUMINA.radius
    slide = theta >= np.radians(30.0)
    limit = {
        "e_t": 1 - mu * (1 + e) / np.tan(theta),
        "spin": -2.5 * mu * (1 + e) * 3.9 * np.cos(theta) / radius,
        "angle": np.degrees(np.arctan((np.tan(theta) - mu * (1 + e)) / e)),
    }
    pick = np.radians(np.array([5.0, 10.0, 20.0, 30.0, 45.0, 60.0, 80.0]))
    fr = friction(0.092, star(ball)[1])
    lam = _lammps_wall(
        jc.PowerLaw(1.5, 0.25, 1.0, damping), ball, plane, fr, 3.9 * np.cos(pick), 3.9 * np.sin(pick), 0.0
    )
    core = jc.collide_oblique(tsuji(damping), fr, contact, 3.9 * np.cos(pick), 3.9 * np.sin(pick), rtol=1e-10)
    d_lam = max(
        np.max(np.abs(lam["tangential_velocity"] - np.asarray(core.tangential_velocity))) / 3.9,
        np.max(np.abs(lam["spin"] - np.asarray(core.spin))) * radius / 3.9,
        np.max(np.abs(lam["restitution"] - np.asarray(core.normal.restitution))),
    )
    d_lim = max(
        np.max(np.abs(_series(ours, k) - limit[k])[slide] / (1 if k != "spin" else 3.9 / radius))
        for k in ("e_t", "spin")
    )
    i45 = 44
    log.say(
        f"| test 4: alumina on a rigid plane, 3.9 m/s, μ 0.092, e 0.98, Θ 1-89° | "
        f"e_t(45°) {_series(ours, 'e_t')[i45]:.6f}, ω(45°) {_series(ours, 'spin')[i45]:.3f} rad/s | "
        f"sliding limits (Θ ≥ 30°): e_t {limit['e_t'][i45]:.6f}, ω {limit['spin'][i45]:.3f} rad/s | "
        f"7 angles, plugin, mindlin | {d_lim:.1e} (the limits ignore the dashpot's attraction) | "
        f"{d_lam:.1e} |"
    )
    lam_series = {
        "e_t": lam["tangential_velocity"] / (3.9 * np.sin(pick)),
        "spin": lam["spin"],
        "angle": np.degrees(np.arctan2(lam["tangential_velocity"], lam["restitution"] * 3.9 * np.cos(pick))),
    }
    measured = _measured()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    deg = np.degrees(theta)
    for ax, (key, ylabel, quantity, factor) in zip(axes, PANELS, strict=True):
        for v, out in runs.items():
            ax.plot(deg, _series(out, key), lw=1.6 if v == "mindlin" else 0.8, label=f"ours, {v}")
        ax.plot(deg[slide], limit[key][slide], "--", color=LIMIT, label="sliding limit")
        ax.plot(np.degrees(pick), lam_series[key], "x", color=LAMMPS, ms=8, label="LAMMPS (plugin, mindlin)")
        _plot_measured(ax, measured, quantity, factor)
        ax.set(xlabel="incidence angle Θ (°)", ylabel=ylabel)
        ax.legend(fontsize=7)
    axes[0].set_ylim(0.4, 1.05)
    fig.suptitle("test 4: a 5 mm alumina sphere on a rigid plane, 3.9 m/s, μ = 0.092, e = 0.98 (Tsuji)")
    fig.tight_layout()
    fig.savefig(FIGURES / "chung_ooi_test_4.png", dpi=110)
    plt.close(fig)


def kharaz_fit(log: Log) -> None:
    """μ and the tangential stiffness fitted to Kharaz et al.'s three curves, for each Mindlin
    variant, on test 4's contact (alumina on a rigid plane: the measurements' glass anvil has
    constants the data do not carry) with its normal restitution e = 0.98 (Tsuji's dashpot). The
    normal damping is left out: the tangential curves hardly determine it (fitted too, it ran
    from e = 0.90 to 1 across the variants, with infinite errors for one)."""
    ball, plane = rigid_plane(ALUMINA)
    contact = jc.Contact.sphere_wall(ball, plane)
    data = jc.kharaz_measurements()
    k_mindlin = 8 * star(ball)[1]
    theta = np.radians(np.linspace(1.0, 70.0, 70))
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    log.say("")
    log.say("Kharaz et al. (measured, digitised by others), fitted on test 4's contact:")
    log.say("| variant | μ | k_t / Mindlin's 8G* | RMS residual (in σ) | steps (time) |")
    log.say("|---|---|---|---|---|")
    for v in TANGENTIAL[:4]:
        start = jc.Friction(mu=0.1, stiffness=k_mindlin, tangential=v)
        t0 = time.perf_counter()
        cal = jc.calibrate_oblique(
            jc.Tsuji.from_restitution(0.98, contact),
            start,
            contact,
            data,
            fit=("mu", "stiffness"),
            steps=100,
        )
        seconds = time.perf_counter() - t0
        mu, se = float(cal.friction.mu), np.asarray(cal.standard_errors)
        ratio = float(cal.friction.stiffness) / k_mindlin
        log.say(
            f"| {v} | {mu:.4f} ± {mu * se[0]:.4f} | {ratio:.3f} ± {ratio * se[1]:.3f} | "
            f"{float(cal.rms):.2f} | {int(cal.num_steps)}{'' if bool(cal.converged) else ' (not converged)'} "
            f"({seconds:.0f} s) |"
        )
        out = jc.collide_oblique(cal.model, cal.friction, contact, 3.9 * np.cos(theta), 3.9 * np.sin(theta))
        for ax, (key, *_) in zip(axes, PANELS, strict=True):
            ax.plot(np.degrees(theta), _series(out, key), label=f"{v}: μ = {mu:.3f}")
    measured = _measured()
    for ax, (_, ylabel, quantity, factor) in zip(axes, PANELS, strict=True):
        _plot_measured(ax, measured, quantity, factor)
        ax.set(xlabel="incidence angle Θ (°)", ylabel=ylabel)
        ax.legend(fontsize=7)
    fig.suptitle("μ and k_t fitted to Kharaz et al.'s measurements (e = 0.98), per Mindlin variant")
    fig.tight_layout()
    fig.savefig(FIGURES / "chung_ooi_kharaz_fit.png", dpi=110)
    plt.close(fig)


def test_5_and_6(log: Log) -> None:
    """Test 5's normalised angles, test 6's β."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    ball, plane = rigid_plane(STEEL)
    contact = jc.Contact.sphere_wall(ball, plane)
    fr = friction(0.3, star(ball)[1])
    vt = np.linspace(0.1, 21.0, 120)
    out = jc.collide_oblique(tsuji(), fr, contact, 5.0, vt, rtol=1e-10)
    e = np.asarray(out.normal.restitution)
    psi1 = vt / (0.3 * 5.0)
    psi2 = np.asarray(out.slip_velocity) / (e * 5.0) / 0.3
    spin = -STEEL.radius * np.asarray(out.spin) / (0.3 * 5.0)
    pick = np.array([0.3, 1.5, 4.5, 9.0, 15.0, 21.0])
    lam = _lammps_wall(jc.Hertz(), ball, plane, fr, 5.0, pick, 0.0)
    lam_psi2 = (lam["tangential_velocity"] + STEEL.radius * lam["spin"]) / (lam["restitution"] * 5.0) / 0.3
    core = jc.collide_oblique(tsuji(), fr, contact, 5.0, pick, rtol=1e-10)
    core_psi2 = np.asarray(core.slip_velocity) / (np.asarray(core.normal.restitution) * 5.0) / 0.3
    slid = np.asarray(out.stick_time) == 0
    d_lim = np.max(np.abs(psi2 - (psi1 - 3.5 * (1 + e)) / e)[slid & (psi1 > 8)])
    log.say(
        f"| test 5: steel, vn 5 m/s, vt 0.1-21 m/s, μ 0.3 | Ψ₂(Ψ₁ = 14) {np.interp(14, psi1, psi2):.6f} | "
        f"Ψ₁ − 7 where it slides | "
        f"6 speeds, mindlin | {d_lim:.1e} | {np.max(np.abs(lam_psi2 - core_psi2)) * 0.3:.1e} |"
    )
    thornton = jc.collide_oblique(
        tsuji(),
        jc.Friction(mu=0.3, stiffness=8 * star(ball)[1], tangential="mindlin_rescale/force"),
        contact,
        5.0,
        vt,
        rtol=1e-10,
    )
    thornton_psi2 = np.asarray(thornton.slip_velocity) / (np.asarray(thornton.normal.restitution) * 5.0) / 0.3
    e_star, g_star, _, m_star = star(ball)
    mbf = simulate(STEEL.radius, m_star, e_star, g_star, 0.3, 5.0, vt)
    mbf_psi2 = chung_ooi_psi2(mbf.slip_velocity, 5.0, 0.3)
    partial = mbf.gross_slip_fraction < 1
    log.say(
        "| test 5 against Maw, Barber & Fawcett (partial slip, tests/mbf_reference.py) | "
        f"largest |ΔΨ₂| where MBF's contact is not in gross slip: mindlin "
        f"{np.max(np.abs(psi2 - mbf_psi2)[partial]):.3f}, mindlin_rescale/force "
        f"{np.max(np.abs(thornton_psi2 - mbf_psi2)[partial]):.3f} | where it slides throughout: "
        f"{np.max(np.abs(psi2 - mbf_psi2)[~partial]):.1e} | | | |"
    )
    axes[0].plot(psi1, psi2, color=OURS, label="ours (mindlin)")
    axes[0].plot(psi1, thornton_psi2, "-.", color=OURS, label="ours (mindlin_rescale/force)")
    axes[0].plot(psi1, mbf_psi2, ":", color=LIMIT, lw=2, label="Maw, Barber & Fawcett (partial slip)")
    axes[0].plot(psi1, psi1 - 7, "--", color=LIMIT, label="sliding limit Ψ₁ − 7")
    axes[0].plot(pick / 1.5, lam_psi2, "x", color=LAMMPS, ms=8, label="LAMMPS (granular)")
    axes[0].set(
        xlabel="Ψ₁ = vt/(μ·vn)", ylabel="Ψ₂ = vs_end/(μ·e·vn)", title="test 5: rebound angle, normalised"
    )
    axes[1].plot(psi1, spin, color=OURS, label="ours (mindlin)")
    axes[1].plot(
        psi1,
        -STEEL.radius * np.asarray(thornton.spin) / 1.5,
        "-.",
        color=OURS,
        label="ours (mindlin_rescale/force)",
    )
    axes[1].plot(
        psi1,
        -STEEL.radius * mbf.omega / 1.5,
        ":",
        color=LIMIT,
        lw=2,
        label="Maw, Barber & Fawcett (partial slip)",
    )
    axes[1].axhline(5.0, ls="--", color=LIMIT, label="sliding limit 5")
    axes[1].plot(
        pick / 1.5, -STEEL.radius * lam["spin"] / 1.5, "x", color=LAMMPS, ms=8, label="LAMMPS (granular)"
    )
    axes[1].set(xlabel="Ψ₁", ylabel="−R·ω/(μ·vn)", title="test 5: rebound spin, normalised")
    for ax in axes[:2]:
        ax.legend(fontsize=8)
    ball, plane = rigid_plane(AL_ALLOY_33)
    contact = jc.Contact.sphere_wall(ball, plane)
    fr = friction(0.4, star(ball)[1])
    spins = np.geomspace(0.175, 21.0, 80)
    pick = np.array([0.3, 1.0, 3.0, 8.0, 21.0])
    ax = axes[2]
    worst = 0.0
    for e_in, style in ((0.5, "-"), (1.0, ":")):
        c = float(jc.Tsuji.from_restitution(e_in, contact).damping) if e_in < 1 else 0.0
        out = jc.collide_oblique(tsuji(c), fr, contact, 0.2, 0.0, spins, rtol=1e-10)
        beta = -np.asarray(out.slip_velocity) / (AL_ALLOY_33.radius * spins)
        ax.semilogx(spins, beta, style, color=OURS, label=f"ours, e = {e_in}")
        model = jc.Hertz() if e_in == 1 else jc.PowerLaw(1.5, 0.25, 1.0, c)
        lam = _lammps_wall(model, ball, plane, fr, 0.2, 0.0, pick)
        lam_beta = -(lam["tangential_velocity"] + AL_ALLOY_33.radius * lam["spin"]) / (
            AL_ALLOY_33.radius * pick
        )
        core = jc.collide_oblique(tsuji(c), fr, contact, 0.2, 0.0, pick, rtol=1e-10)
        worst = max(
            worst,
            np.max(
                np.abs(lam_beta - (-np.asarray(core.slip_velocity) / (AL_ALLOY_33.radius * pick)))
                * AL_ALLOY_33.radius
                * pick
                / 0.2
            ),
        )
        ax.semilogx(
            pick,
            lam_beta,
            "x",
            color=LAMMPS,
            ms=8,
            label=f"LAMMPS ({'granular' if e_in == 1 else 'plugin'}), e = {e_in}",
        )
        if e_in == 1:
            e = np.asarray(out.normal.restitution)
            slid = (np.asarray(out.stick_time) == 0) & (np.asarray(out.transitions) == 0)
            limit = 3.5 * 0.4 * (1 + e) * 0.2 / (AL_ALLOY_33.radius * spins) - 1
            d_lim = np.max(np.abs(beta - limit)[slid] * AL_ALLOY_33.radius * spins[slid] / 0.2)
            ax.semilogx(
                spins,
                3.5 * 0.4 * (1 + e) * 0.2 / (AL_ALLOY_33.radius * spins) - 1,
                "--",
                color=LIMIT,
                label="sliding limit, e = 1",
            )
    ax.set(
        xlabel="ω0 (rad/s)",
        ylabel="β = −vs_end/vs0",
        title="test 6: spin onto a rigid plane, 0.2 m/s",
        ylim=(-1.1, 1.1),
    )
    ax.legend(fontsize=7)
    log.say(
        f"| test 6: Al alloy, 0.2 m/s, ω 0.175-21 rad/s, μ 0.4, e 0.5 and 1 | β curves (figure) | "
        f"β's sliding limit (e = 1) | 5 spins × 2 | {d_lim:.1e} ({int(slid.sum())} slid) | {worst:.1e} |"
    )
    fig.tight_layout()
    fig.savefig(FIGURES / "chung_ooi_tests_5_6.png", dpi=110)
    plt.close(fig)


def test_7_and_8(log: Log) -> None:
    """Two spheres: test 7's rubbing and gear-like spins, test 8's heavy partner."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    spins = np.geomspace(0.175, 21.0, 80)
    pick = np.array([0.3, 2.0, 6.0, 21.0])
    worst = 0.0
    for ax_spin, (a, b, vn, sign_b, label) in zip(
        (0, 0, 2),
        [
            (AL_ALLOY_33, AL_ALLOY_33, 0.4, 1.0, "test 7: spins of one sign (rubbing)"),
            (AL_ALLOY_33, AL_ALLOY_33, 0.4, -1.0, "test 7: the script's opposite spins (gears)"),
            (AL_ALLOY_140, HEAVY, 0.2, 0.0, "test 8: onto a large heavy sphere"),
        ],
        strict=True,
    ):
        contact, bodies = jc.Contact.sphere_sphere(a, b), jc.Bodies.spheres(a, b)
        c = float(jc.Tsuji.from_restitution(0.5, contact).damping)
        fr = friction(0.4, star(a, b)[1])
        out = jc.collide_oblique(
            tsuji(c), fr, contact, vn, 0.0, spins, sign_b * spins, bodies=bodies, rtol=1e-10
        )
        core = jc.collide_oblique(
            tsuji(c), fr, contact, vn, 0.0, pick, sign_b * pick, bodies=bodies, rtol=1e-10
        )
        rows = [
            jl.oblique_collision(
                jc.PowerLaw(1.5, 0.25, 1.0, c), a, b, v0=vn, spin=w, spin_b=sign_b * w, friction=fr
            )
            for w in pick
        ]
        lam_spin = np.array([r.spin for r in rows])
        lam_vt = np.array([r.tangential_velocity for r in rows])
        worst = max(
            worst,
            np.max(np.abs(lam_spin - np.asarray(core.spin))) * a.radius / vn,
            np.max(np.abs(lam_vt - np.asarray(core.tangential_velocity))) / vn,
        )
        if sign_b < 0:
            gears = max(
                np.max(np.abs(np.asarray(out.spin) - spins)) * a.radius / vn,
                np.max(np.abs(np.asarray(out.tangential_velocity))) / vn,
            )
        if ax_spin == 0:
            axes[0].semilogx(
                spins, np.asarray(out.spin), color=OURS if sign_b > 0 else "C1", label=f"ours, {label[8:]}"
            )
            axes[0].semilogx(pick, lam_spin, "x", color=LAMMPS, ms=8)
            axes[1].semilogx(
                spins,
                np.asarray(out.tangential_velocity),
                color=OURS if sign_b > 0 else "C1",
                label=f"ours, {label[8:]}",
            )
            axes[1].semilogx(pick, lam_vt, "x", color=LAMMPS, ms=8)
        else:
            beta = -np.asarray(out.slip_velocity) / (a.radius * spins)
            axes[2].semilogx(spins, beta, color=OURS, label="ours")
            lam_beta = -(lam_vt + a.radius * lam_spin + b.radius * np.array([r.spin_b for r in rows])) / (
                a.radius * pick
            )
            axes[2].semilogx(pick, lam_beta, "x", color=LAMMPS, ms=8, label="LAMMPS (plugin)")
    axes[0].semilogx(spins, spins, ":", color=LIMIT, label="no slip: ω unchanged")
    axes[0].set(
        xlabel="ω0 (rad/s)", ylabel="ω_a after (rad/s)", title="test 7: two Al spheres, 0.4 m/s, e = 0.5"
    )
    axes[1].set(xlabel="ω0 (rad/s)", ylabel="vt after, a relative to b (m/s)", title="test 7")
    axes[2].set(
        xlabel="ω0 (rad/s)", ylabel="β = −vs_end/vs0", title="test 8: onto a 0.5 m sphere 1000× as dense"
    )
    for ax in axes:
        ax.legend(fontsize=7)
    axes[0].plot([], [], "x", color=LAMMPS, label="LAMMPS (plugin)")
    axes[0].legend(fontsize=7)
    log.say(
        f"| tests 7, 8: two spheres, e 0.5, μ 0.4 | ω, vt, β curves (figure) | gears: nothing changes | "
        f"4 spins × 3 | {gears:.1e} (gears) | {worst:.1e} |"
    )
    fig.tight_layout()
    fig.savefig(FIGURES / "chung_ooi_tests_7_8.png", dpi=110)
    plt.close(fig)


def main() -> None:
    FIGURES.mkdir(parents=True, exist_ok=True)
    log = Log(__file__)
    log.machine()
    log.say("| test | ours | analytical | LAMMPS | ours − analytical (scaled) | ours − LAMMPS (scaled) |")
    log.say("|---|---|---|---|---|---|")
    normal_tests(log)
    test_4(log)
    test_5_and_6(log)
    test_7_and_8(log)
    log.say("(scaled: restitutions as they are, velocities in vn, spins in vn/R; relative for δ_max and t_c)")
    kharaz_fit(log)
    log.append()


if __name__ == "__main__":
    main()
