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

import pathlib
import sys
import time

import jax

jax.config.update("jax_enable_x64", True)
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

import jaxcontact as jc  # noqa: E402

sys.path.insert(0, str(pathlib.Path(__file__).parent.parent / "tests"))
from _common import Log  # noqa: E402

from helpers import collision_invariants, KINDS, physical_rows  # noqa: E402


def draw(n, seed=0):
    """Random rows over the physical range (see `tests/helpers.py: physical_rows`), and the model
    kind of each row."""
    rng = np.random.default_rng(seed)
    kind = rng.choice(len(KINDS), n, p=[v[3] for v in KINDS.values()])
    return physical_rows(rng.uniform(size=(n, 6)), kind), np.array(list(KINDS))[kind]


@jax.jit
def _run(rows):
    def one(r):
        model = jc.PowerLaw(r["alpha"], r["beta"], r["gamma"], r["damping"], r["stiffness"])
        contact = jc.Contact(r["mass"], r["radius"], r["modulus"])
        return jc.collide(model, contact, r["v0"][None])

    out = jax.lax.map(one, rows, batch_size=128)
    return jax.tree_util.tree_map(lambda x: x[:, 0], out)


def check(rows, kinds, out):
    """A dict of counts: rows, separated, each invariant's violations, non-separations by model."""
    separated = np.asarray(out.separated)
    invariants = collision_invariants(out, rows["mass"], rows["v0"], rows["stiffness"], rows["alpha"])
    return {
        "rows": len(separated),
        "separated": int(separated.sum()),
        **invariants,
        "not separated, by model": {k: int(np.sum(~separated & (kinds == k))) for k in KINDS},
    }


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10**5
    rows, kinds = draw(n)
    t = time.perf_counter()
    out = jax.block_until_ready(_run({k: jnp.asarray(v) for k, v in rows.items()}))
    seconds = time.perf_counter() - t
    counts = check(rows, kinds, out)
    log = Log(__file__)
    log.say(f"{n} random rows (seed 0), one batched call: {seconds:.1f} s including the compile")
    for k, v in counts.items():
        log.say(f"  {k}: {v}")
    steps = np.asarray(out.num_steps)
    log.say(f"  solver steps per collision: median {np.median(steps):.0f}, max {steps.max()}")
    log.append()


if __name__ == "__main__":
    main()
