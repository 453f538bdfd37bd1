"""Every bad input in `tests/bad_input_cases.py` raises a `ValueError` that names the argument and
the value, and `docs/bad_input.md` lists the message each one gets."""

from bad_input_cases import CASES, message, TABLE, table
import pytest


@pytest.mark.parametrize("what, call, words", CASES, ids=[c[0] for c in CASES])
def test_bad_input_names_the_argument_and_the_value(tmp_path, what, call, words):
    text = message(call, tmp_path)
    for word in words:
        assert word in text, (what, text)


def test_the_table_is_current(tmp_path):
    assert TABLE.read_text(encoding="utf-8") == table(tmp_path), "run: python tests/bad_input_cases.py"
