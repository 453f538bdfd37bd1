"""Every notebook in notebooks/ has a test (each notebook's test lives in its own file, see
`helpers.execute_notebook`), and the calibration notebook runs from top to bottom."""

import pathlib

import pytest

from helpers import execute_notebook

NOTEBOOKS = sorted(p.name for p in (pathlib.Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))
TESTED = {"calibration.ipynb", "restitution_curves.ipynb", "model_comparison.ipynb"}


def test_every_notebook_is_executed_by_a_test():
    assert set(NOTEBOOKS) == TESTED, "add a tests/test_notebook_<name>.py for each new notebook"


@pytest.mark.slow
def test_calibration_notebook_executes():
    execute_notebook("calibration.ipynb")
