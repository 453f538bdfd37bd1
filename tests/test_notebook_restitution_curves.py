"""notebooks/restitution_curves.ipynb runs from top to bottom (fresh kernel, float64)."""

import pytest

from helpers import execute_notebook


@pytest.mark.slow
def test_restitution_curves_notebook_executes():
    execute_notebook("restitution_curves.ipynb")
