"""Every bad input we try, in one list: what it is, the call, and the words its error must contain
(the argument's name and the value given). `tests/test_bad_input.py` checks each one, and that
`docs/bad_input.md` lists the message each gets; `python tests/bad_input_cases.py` rewrites that
table."""

import pathlib

import jax.numpy as jnp

import jaxcontact as jc

ROOT = pathlib.Path(__file__).parent.parent
TABLE = ROOT / "docs" / "bad_input.md"


def _contact():
    return jc.Contact(1e-3, 1e-3, 1e11)


def _nn():
    return jc.NonNewtonianDashpot(1.6e5, 1.3)


def _file(text):
    def load(tmp):
        path = tmp / "data.csv"
        path.write_text(text)
        return jc.load_restitution(path)

    return load


# (what, call(tmp_path), words the message must contain)
CASES = [
    ("v0 negative", lambda t: jc.collide(_nn(), _contact(), [1.0, -1.0]), ["`v0`", "-1.0"]),
    ("v0 zero", lambda t: jc.collide(_nn(), _contact(), 0.0), ["`v0`", "0.0"]),
    ("v0 NaN", lambda t: jc.collide(_nn(), _contact(), float("nan")), ["`v0`", "nan"]),
    ("v0 infinite", lambda t: jc.collide(_nn(), _contact(), float("inf")), ["`v0`", "inf"]),
    ("μ negative", lambda t: jc.NonNewtonianDashpot(-1.0, 1.0), ["`mu`", "-1.0"]),
    ("μ zero", lambda t: jc.NonNewtonianDashpot(0.0, 1.0), ["`mu`", "0.0"]),
    ("μ NaN", lambda t: jc.NonNewtonianDashpot(float("nan"), 1.0), ["`mu`", "nan"]),
    ("n zero", lambda t: jc.NonNewtonianDashpot(1e5, 0.0), ["`n`", "0.0"]),
    ("n above 5", lambda t: jc.NonNewtonianDashpot(1e5, 5.5), ["`n`", "5.5"]),
    ("KK damping negative", lambda t: jc.KuwabaraKono(-5.0), ["`damping`", "-5.0"]),
    ("Tsuji damping infinite", lambda t: jc.Tsuji(float("inf")), ["`damping`", "inf"]),
    ("LH damping negative", lambda t: jc.LeeHerrmann(-1.0), ["`damping`", "-1.0"]),
    ("LSD stiffness zero", lambda t: jc.LinearSpringDashpot(0.0, 1.0), ["`stiffness`", "0.0"]),
    ("LSD damping negative", lambda t: jc.LinearSpringDashpot(1e6, -1.0), ["`damping`", "-1.0"]),
    ("PowerLaw α ≠ 3/2 without stiffness", lambda t: jc.PowerLaw(1.0, 0.0, 1.0, 1.0), ["`stiffness`", "1.0"]),
    ("E negative", lambda t: jc.Material(-1.0, 0.3, 8000.0, 2e-3), ["`youngs_modulus`", "-1.0"]),
    ("ρ zero", lambda t: jc.Material(2e11, 0.3, 0.0, 2e-3), ["`density`", "0.0"]),
    ("R negative", lambda t: jc.Material(2e11, 0.3, 8000.0, -2e-3), ["`radius`", "-0.002"]),
    ("ν = 0.5", lambda t: jc.Material(2e11, 0.5, 8000.0, 2e-3), ["`poisson_ratio`", "0.5"]),
    ("ν = -1", lambda t: jc.Material(2e11, -1.0, 8000.0, 2e-3), ["`poisson_ratio`", "-1.0"]),
    ("contact E* zero", lambda t: jc.Contact(1e-3, 1e-3, 0.0), ["`modulus`", "0.0"]),
    ("contact m* NaN", lambda t: jc.Contact(float("nan"), 1e-3, 1e11), ["`mass`", "nan"]),
    ("unknown material", lambda t: jc.material("XX"), ["'XX'", "SS, LCS, BR"]),
    ("rtol negative", lambda t: jc.collide(_nn(), _contact(), 1.0, rtol=-1e-8), ["`rtol`", "-1e-08"]),
    ("max_steps zero", lambda t: jc.collide(_nn(), _contact(), 1.0, max_steps=0), ["`max_steps`", "0"]),
    ("chunk_size zero", lambda t: jc.collide(_nn(), _contact(), 1.0, chunk_size=0), ["`chunk_size`", "0"]),
    (
        "calibrate: v0 and restitution of different lengths",
        lambda t: jc.calibrate(_nn(), _contact(), jnp.array([1.0, 2.0, 3.0]), jnp.array([0.8, 0.7])),
        ["matching shapes", "(3,)", "(2,)"],
    ),
    (
        "calibrate: restitution above 1",
        lambda t: jc.calibrate(_nn(), _contact(), jnp.array([1.0, 2.0]), jnp.array([0.8, 1.2])),
        ["`restitution`", "1.2"],
    ),
    ("data file empty", _file(""), ["data.csv", "empty file"]),
    ("data file: a field not a number", _file("v0,restitution\n1.0,0.9\n2.0,abc\n"), ["data.csv:3", "'abc'"]),
    ("data file: a missing field", _file("v0,restitution\n1.0,0.9\n2.0\n"), ["data.csv:3", "fields"]),
    ("data file: v0 negative", _file("v0,restitution\n-1.0,0.9\n"), ["data.csv:2", "-1.0"]),
]

# The command line: (what, arguments, files to write first as {name: text}, words its one line must
# contain). "{tmp}" in an argument is the folder the files are in. Each runs as a subprocess (about
# 2.5 s each, mostly starting JAX), so this samples each kind of bad input; the CLI passes values to
# the same validators as the Python API, whose table above covers every argument.
EXAMPLE = "data/example_LCS_on_SS_generated_from_table3.csv"
CLI_CASES = [
    ("no command", [], {}, ["required: command"]),
    ("--mu negative", ["curve", "--sphere", "SS", "--mu", "-1", "--n", "1"], {}, ["`mu`", "-1.0"]),
    ("--mu not a number", ["curve", "--sphere", "SS", "--mu", "abc"], {}, ["--mu", "'abc'"]),
    ("--n above 5", ["curve", "--sphere", "SS", "--mu", "1e5", "--n", "7"], {}, ["`n`", "7.0"]),
    ("--v zero", ["curve", "--sphere", "SS", "--v", "0:1:10"], {}, ["--v", "'0:1:10'"]),
    ("--radius negative", ["curve", "--sphere", "SS", "--radius", "-1"], {}, ["`radius`", "-1.0"]),
    ("--youngs infinite", ["curve", "--sphere", "SS", "--youngs", "inf"], {}, ["`youngs_modulus`", "inf"]),
    ("--poisson 0.6", ["curve", "--sphere", "SS", "--poisson", "0.6"], {}, ["`poisson_ratio`", "0.6"]),
    ("unknown --sphere", ["curve", "--sphere", "XX"], {}, ["'XX'", "SS, LCS, BR"]),
    ("fit: empty file", ["fit", "{tmp}/data.csv", "--sphere", "SS"], {"data.csv": ""}, ["data.csv", "empty"]),
    (
        "fit: a field not a number",
        ["fit", "{tmp}/data.csv", "--sphere", "SS"],
        {"data.csv": "v0,restitution\n1.0,0.9\n2.0,abc\n"},
        ["data.csv:3", "'abc'"],
    ),
    ("fit: --steps 0", ["fit", EXAMPLE, "--sphere", "LCS", "--steps", "0"], {}, ["--steps", "'0'"]),
    ("demo: --points 1", ["demo", "--points", "1", "--out", "{tmp}/demo"], {}, ["--points", "'1'"]),
]


def run_cli(arguments, files, tmp):
    """Run `python -m jaxcontact` in a subprocess: (exit status, stderr with `tmp` removed)."""
    import subprocess
    import sys

    for name, text in files.items():
        (tmp / name).write_text(text)
    argv = [a.replace("{tmp}", str(tmp)) for a in arguments]
    proc = subprocess.run(
        [sys.executable, "-m", "jaxcontact", *argv], capture_output=True, text=True, cwd=ROOT, timeout=300
    )
    return proc.returncode, proc.stderr.replace(str(tmp) + "/", "")


def cli_row(what, arguments, stderr: str) -> str:
    """The table row of one command-line case."""
    command = " ".join(["jaxcontact", *arguments]).replace("{tmp}/", "")
    return f"| {what} | `{command}` | `` {stderr.strip().replace('|', '/')} `` |"


def message(call, tmp):
    """The `ValueError` message `call` raises (an AssertionError if it raises nothing)."""
    try:
        call(tmp)
    except ValueError as error:
        return str(error).replace(str(tmp) + "/", "")
    raise AssertionError("no ValueError")


def table(tmp) -> str:
    """The Markdown table of every case and the message it gets."""
    rows = ["| bad input | message |", "|---|---|"]
    for what, call, _ in CASES:
        rows.append(f"| {what} | `` {message(call, tmp).replace('|', '/')} `` |")
    head = (
        "# Bad input and the errors it gets\n\nEvery case in `tests/bad_input_cases.py`, with the "
        "`ValueError` message the eager API gives (checked by `tests/test_bad_input.py`; the CLI "
        "prints the same message as one line and exits with status 2, below). "
        "Under the user's own `jit`/`vmap`/`grad` values are traced and cannot be checked eagerly; "
        "`collide` then follows NaN + flag semantics (every float field of an invalid collision is NaN "
        "and `separated` is False; nothing is thrown inside `jit`), tested by "
        "`test_traced_invalid_input_is_nan_and_flagged`. See `collide`'s docstring.\n\n"
    )
    return head + "\n".join(rows) + "\n"


def cli_table(tmp) -> str:
    """The Markdown table of every command-line case and the line it prints (runs each)."""
    rows = ["| bad input | command | stderr (exit status 2) |", "|---|---|---|"]
    for what, arguments, files, _ in CLI_CASES:
        case = tmp / str(len(rows))
        case.mkdir()
        rows.append(cli_row(what, arguments, run_cli(arguments, files, case)[1]))
    head = (
        "\n## The command line\n\nEvery case in `CLI_CASES`, run as a subprocess by "
        "`tests/test_bad_input.py`: exit status 2 and this one line on stderr.\n\n"
    )
    return head + "\n".join(rows) + "\n"


if __name__ == "__main__":
    import tempfile

    import jax

    jax.config.update("jax_enable_x64", True)
    with tempfile.TemporaryDirectory() as tmp:
        TABLE.parent.mkdir(exist_ok=True)
        tmp = pathlib.Path(tmp)
        TABLE.write_text(table(tmp) + cli_table(tmp), encoding="utf-8")
    print(f"wrote {TABLE}")
