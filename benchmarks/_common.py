"""What the benchmark scripts share: the machine line, a log of the printed figures that is appended
to `benchmarks/RESULTS.md`, and running a snippet in a fresh Python (for peak memory, float32
without x64, or forced CPU devices)."""

import datetime
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import textwrap
import time

import jax

RESULTS = pathlib.Path(__file__).parent / "RESULTS.md"
TWO_CPU_DEVICES = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")


class Log:
    """Prints each figure as it comes and appends them all, under the script's name and the time,
    to `RESULTS.md`."""

    def __init__(self, script: str):
        self.script = pathlib.Path(script).name
        self.lines: list[str] = []

    def say(self, text: str) -> None:
        print(text, flush=True)
        self.lines.append(text)

    def machine(self) -> None:
        cpu = f"{platform.machine()} {platform.processor() or ''}, {os.cpu_count()} cores".replace(" ,", ",")
        self.say(
            f"machine: {cpu}; {jax.device_count()} {jax.default_backend()} device(s); jax {jax.__version__}"
        )

    def append(self) -> None:
        stamp = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
        with RESULTS.open("a", encoding="utf-8") as f:
            f.write(f"\n## {self.script}, {stamp}\n\n```\n" + "\n".join(self.lines) + "\n```\n")
        print(f"appended to {RESULTS}")


def run_json(code: str, *args, env=None):
    """Run `code` in a fresh Python with `args`: (its last stdout line parsed as JSON, None), or
    (None, the last line of its error)."""
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        cwd=pathlib.Path(__file__).parent,
    )
    if proc.returncode != 0:
        return None, (proc.stderr.strip().splitlines() or ["no output"])[-1]
    return json.loads(proc.stdout.strip().splitlines()[-1]), None


def median_time(fn, repeats=5) -> float:
    """The median wall time of `repeats` calls of `fn` (each blocked until its result is ready), in s."""
    runs = []
    for _ in range(repeats):
        t = time.perf_counter()
        jax.block_until_ready(fn())
        runs.append(time.perf_counter() - t)
    return statistics.median(runs)
