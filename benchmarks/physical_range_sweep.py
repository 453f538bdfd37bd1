"""A sweep of random parameter sets over the whole physical range (issue 6): every collision gives a
right answer or a flagged non-answer, never a NaN or a hang.

Each row draws a sphere on a wall and one force model:

- v0 log-uniform in [1e-4, 50] m/s; E* in [1e6, 1e12] Pa; R in [1e-5, 0.1] m; ρ in [100, 20000]
  kg/m³ (m* = ρ·4/3·π·R³);
- the non-Newtonian dashpot (40% of rows): μ log-uniform in [1, 1e9], n uniform in [0.1, 2.5];
- Kuwabara-Kono, Tsuji, Lee-Herrmann and the linear spring-dashpot (15% each): the damping C set
  from a dimensionless damping Λ (EQUATIONS.md, "Scaling") log-uniform in [1e-4, 1e2], which
  reaches far into the over-damped range, where δ need not return to 0 in finite time.

All rows run as `PowerLaw` models in batched calls (`jax.lax.map` over vmapped chunks). Checked for
every row: every field finite; 0 ≤ e ≤ 1; repulsive_time ≤ contact_time; max_force ≥ 0; max_overlap
at most the elastic bound (Hertz rows); for separated rows, the momentum identity
I_rep - I_att = m*·v0·(1 + e); for rows that did not separate, e = 0. Prints the counts, and appends
them to `benchmarks/RESULTS.md`.

Run: `.venv/bin/python benchmarks/physical_range_sweep.py [N]` (default 10^5).
"""

import dataclasses
import datetime
import pathlib
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

RESULTS = pathlib.Path(__file__).parent / "RESULTS.md"
KINDS = {  # name: (α, β, γ, share of rows)
    "nonnewtonian": (1.5, 1.0, None, 0.4),
    "kuwabara-kono": (1.5, 0.5, 1.0, 0.15),
    "tsuji": (1.5, 0.25, 1.0, 0.15),
    "lee-herrmann": (1.5, 0.0, 1.0, 0.15),
    "linear": (1.0, 0.0, 1.0, 0.15),
}
FIELDS = [f.name for f in dataclasses.fields(jc.Collision) if f.name not in ("separated", "num_steps")]


def draw(n, seed=0):
    """Random rows: a dict of float arrays (SI units) and the model kind of each row."""
    rng = np.random.default_rng(seed)
    logu = lambda lo, hi: np.exp(rng.uniform(np.log(lo), np.log(hi), n))  # noqa: E731
    names = list(KINDS)
    kind = rng.choice(len(names), n, p=[KINDS[k][3] for k in names])
    v0, modulus, radius, density = logu(1e-4, 50), logu(1e6, 1e12), logu(1e-5, 0.1), logu(100, 2e4)
    mass = density * 4.0 / 3.0 * np.pi * radius**3
    hertz = 4.0 / 3.0 * modulus * np.sqrt(radius)
    alpha = np.array([KINDS[names[k]][0] for k in kind])
    beta = np.array([KINDS[names[k]][1] for k in kind])
    gamma = np.array([KINDS[names[k]][2] or 1.0 for k in kind])
    nn = kind == names.index("nonnewtonian")
    gamma[nn] = rng.uniform(0.1, 2.5, nn.sum())
    # The linear spring takes the stiffness of the Hertz contact at its elastic maximum overlap.
    delta_h = (5.0 * mass * v0**2 / (4.0 * hertz)) ** 0.4
    stiffness = np.where(alpha == 1.0, hertz * np.sqrt(delta_h), hertz)
    length = (mass * v0**2 / stiffness) ** (1.0 / (1.0 + alpha))
    lam = logu(1e-4, 1e2)
    damping = lam * mass * v0 ** (2.0 - gamma) / length ** (1.0 + beta)
    damping[nn] = 4.0 * np.pi * logu(1.0, 1e9)[nn]
    rows = dict(
        v0=v0, mass=mass, radius=radius, modulus=modulus, alpha=alpha, beta=beta, gamma=gamma,
        damping=damping, stiffness=stiffness,
    )  # fmt: skip
    return rows, np.array(names)[kind]


@jax.jit
def _run(rows):
    def one(r):
        model = jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], r["damping"], r["stiffness"])
        contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
        return jc.collide(model, contact, r["v0"][None])

    out = jax.lax.map(one, rows, batch_size=128)
    return jax.tree_util.tree_map(lambda x: x[:, 0], out)


def check(rows, kinds, out):
    """A dict of counts: rows, separated, and each invariant's violations."""
    f = {name: np.asarray(getattr(out, name)) for name in FIELDS}
    separated = np.asarray(out.separated)
    e = f["restitution"]
    momentum = rows["mass"] * rows["v0"]
    identity = np.abs(f["impulse_repulsive"] - f["impulse_attractive"] - momentum * (1 + e))
    hertz = rows["alpha"] == 1.5
    bound = (5.0 * rows["mass"] * rows["v0"] ** 2 / (4.0 * rows["stiffness"])) ** 0.4
    return {
        "rows": len(e),
        "separated": int(separated.sum()),
        "non-finite": int(np.sum(~np.all([np.isfinite(x) for x in f.values()], axis=0))),
        "e outside [0, 1]": int(np.sum((e < 0) | (e > 1))),
        "repulsive_time > contact_time": int(np.sum(f["repulsive_time"] > f["contact_time"] * (1 + 1e-12))),
        "max_force < 0": int(np.sum(f["max_force"] < 0)),
        "max_overlap above the elastic bound": int(np.sum(hertz & (f["max_overlap"] > bound * (1 + 1e-9)))),
        "momentum identity off by > 1e-9 m*v0": int(np.sum(separated & (identity > 1e-9 * momentum))),
        "not separated but e != 0": int(np.sum(~separated & (e != 0))),
        "not separated, by model": {k: int(np.sum(~separated & (kinds == k))) for k in KINDS},
    }


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10**5
    rows, kinds = draw(n)
    t = time.perf_counter()
    out = jax.block_until_ready(_run({k: jnp.asarray(v) for k, v in rows.items()}))
    seconds = time.perf_counter() - t
    counts = check(rows, kinds, out)
    lines = [f"{n} random rows (seed 0), one batched call: {seconds:.1f} s including the compile"]
    lines += [f"  {k}: {v}" for k, v in counts.items()]
    steps = np.asarray(out.num_steps)
    lines.append(f"  solver steps per collision: median {np.median(steps):.0f}, max {steps.max()}")
    print("\n".join(lines))
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    with RESULTS.open("a", encoding="utf-8") as f:
        f.write(f"\n## physical_range_sweep.py, {stamp}\n\n```\n" + "\n".join(lines) + "\n```\n")


if __name__ == "__main__":
    main()
