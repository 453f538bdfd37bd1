"""Every bad input in `tests/bad_input_cases.py` raises a `ValueError` (the command line: exit
status 2 and one line) that names the argument and the value, and `docs/bad_input.md` lists the
message each one gets."""

from concurrent.futures import ThreadPoolExecutor

from bad_input_cases import CASES, CLI_CASES, cli_row, message, run_cli, TABLE, table
import pytest

from helpers import FLOAT_FIELDS


@pytest.mark.parametrize("what, call, words", CASES, ids=[c[0] for c in CASES])
def test_bad_input_names_the_argument_and_the_value(tmp_path, what, call, words):
    text = message(call, tmp_path)
    for word in words:
        assert word in text, (what, text)


def test_the_table_is_current(tmp_path):
    text = TABLE.read_text(encoding="utf-8")
    assert text.startswith(table(tmp_path)), "run: python tests/bad_input_cases.py"


@pytest.fixture(scope="module")
def cli_results(tmp_path_factory):
    """Every command-line case, run as subprocesses three at a time (each starts Python and JAX)."""
    folders = [tmp_path_factory.mktemp("cli") for _ in CLI_CASES]
    with ThreadPoolExecutor(3) as pool:
        return list(pool.map(lambda c, f: run_cli(c[1], c[2], f), CLI_CASES, folders))


@pytest.mark.parametrize("k", range(len(CLI_CASES)), ids=[c[0] for c in CLI_CASES])
def test_cli_bad_input_exits_2_with_one_line(cli_results, k):
    what, arguments, _, words = CLI_CASES[k]
    status, stderr = cli_results[k]
    assert status == 2, (what, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("jaxcontact"), (what, stderr)
    for word in words:
        assert word in lines[0], (what, lines[0])
    assert cli_row(what, arguments, stderr) in TABLE.read_text(encoding="utf-8").splitlines(), (
        "run: python tests/bad_input_cases.py"
    )


def test_traced_invalid_input_is_nan_and_flagged():
    """Under the user's jit nothing is checked eagerly: an invalid element has NaN in every one of
    the eight float fields of `Collision`, `separated` False and `outcome == Outcome.INVALID`, and
    the valid elements keep the values (and finite gradients) of an eager call. An invalid model
    parameter makes every element invalid."""
    import dataclasses

    import jax
    import jax.numpy as jnp
    import numpy as np

    import jaxcontact as jc

    floats = list(FLOAT_FIELDS)
    # Every float field of the record is in the list (a field added later must be checked too).
    assert set(floats) == {f.name for f in dataclasses.fields(jc.Collision)} - {
        "outcome",
        "separated",
        "num_steps",
    }
    contact = jc.Contact(1e-3, 1e-3, 1e11)
    v0 = jnp.array([0.5, -1.0, jnp.nan, 2.0, 0.0, jnp.inf])
    valid = np.array([True, False, False, True, False, False])

    @jax.jit
    def run(mu, n, v0):
        return jc.collide(jc.NonNewtonianDashpot(mu, n), contact, v0)

    out = run(jnp.array(1.6e5), jnp.array(1.3), v0)
    eager = jc.collide(jc.NonNewtonianDashpot(1.6e5, 1.3), contact, jnp.where(valid, v0, 1.0))
    for name in floats:
        got, want = np.asarray(getattr(out, name)), np.asarray(getattr(eager, name))
        assert np.all(np.isnan(got[~valid])), name
        # The same values, computed by the same compiled solve: far below its tolerance.
        np.testing.assert_allclose(got[valid], want[valid], rtol=1e-12, err_msg=name)
    outcome = np.asarray(out.outcome)
    assert np.all(outcome[~valid] == jc.Outcome.INVALID), outcome
    assert np.all(outcome[valid] == jc.Outcome.SEPARATED), outcome
    assert not np.any(np.asarray(out.separated)[~valid]) and np.all(np.asarray(out.separated)[valid])
    for mu, n in ((-1e5, 1.3), (1.6e5, -1.0), (jnp.nan, 1.3)):
        bad = run(jnp.array(mu), jnp.array(n), v0)
        for name in floats:
            assert np.all(np.isnan(np.asarray(getattr(bad, name)))), (mu, n, name)
        assert np.all(np.asarray(bad.outcome) == jc.Outcome.INVALID) and not np.any(bad.separated), (mu, n)
    grad = jax.grad(lambda mu: jnp.nansum(run(mu, jnp.array(1.3), v0).restitution))(jnp.array(1.6e5))
    assert np.isfinite(float(grad)) and float(grad) < 0
