"""This tree's compile times and steady speeds against an earlier revision's, measured in one run
(issue 22's target: within 10 % of the revision before it). Each figure comes from a fresh Python
process, the two trees alternating, three rounds by default; the medians are printed with their
ratio.

- compile of `jc.collide` under `jax.jit` at 128 velocities, forward and `jax.jacfwd` in
  θ = (log μ, n), LCS on SS (n = 1.72), as in `compile_timing.py` (1);
- steady forward solve and `jax.jacfwd`, per collision, at 10^4 velocities, SS on SS (Table 3,
  n = 1.48), as in `compile_timing.py` (4);
- the same steady figures for a soft sphere, PP on SS (n = 0.21, the reproduction's assumed
  properties), whose derivatives the earlier revision may get wrong (its time is then that of a
  wrong answer).

The earlier revision is checked out with `git worktree` into a temporary folder and imported from
there (`PYTHONPATH`), with this tree's virtual environment.

Run: `.venv/bin/python benchmarks/before_after.py [REV] [ROUNDS]` (default `793ee82`, before issue
22, and 3 rounds).
"""

import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

from _common import Log, run_json
from compile_timing import COMPILE, STEADY

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _measure(env):
    """One round in one tree: (forward compile, jacfwd compile, SS forward, SS jacfwd, PP forward,
    PP jacfwd), in s (the steady ones per collision)."""
    figures = []
    for case in ("forward", "jacfwd"):
        out, error = run_json(COMPILE, case, env=env)
        if error:
            raise RuntimeError(f"compile {case}: {error}")
        figures.append(out)
    for sphere in ("SS", "PP"):
        out, error = run_json(STEADY, sphere, env=env)
        if error:
            raise RuntimeError(f"steady {sphere}: {error}")
        figures += out
    return figures


NAMES = (
    "compile, forward (s)",
    "compile, jacfwd (s)",
    "SS steady forward (us/collision)",
    "SS steady jacfwd (us/collision)",
    "PP steady forward (us/collision)",
    "PP steady jacfwd (us/collision)",
)


def main():
    rev = sys.argv[1] if len(sys.argv) > 1 else "793ee82"
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    log = Log(__file__)
    log.machine()
    with tempfile.TemporaryDirectory() as tmp:
        old = pathlib.Path(tmp) / "old"
        subprocess.run(["git", "worktree", "add", "--detach", str(old), rev], cwd=ROOT, check=True)
        try:
            trees = {"this tree": None, rev: dict(os.environ, PYTHONPATH=str(old))}
            runs = {name: [] for name in trees}
            for r in range(rounds):
                for name, env in trees.items():
                    runs[name].append(_measure(env))
                    print(f"round {r + 1}/{rounds}, {name}: done", flush=True)
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, check=False)
    log.say(f"This tree against {rev}, medians of {rounds} alternating rounds, each figure a fresh process:")
    log.say(f"  {'':34} {'this tree':>10} {rev:>10} {'ratio':>7}")
    for i, name in enumerate(NAMES):
        ours = statistics.median(run[i] for run in runs["this tree"])
        theirs = statistics.median(run[i] for run in runs[rev])
        scale = 1e6 if "us" in name else 1.0
        log.say(f"  {name:34} {ours * scale:10.1f} {theirs * scale:10.1f} {ours / theirs:7.2f}")
    log.append()


if __name__ == "__main__":
    main()
