"""notebooks/model_comparison.ipynb runs from top to bottom (fresh kernel, float64)."""

import pytest

from helpers import execute_notebook


@pytest.mark.slow
def test_model_comparison_notebook_executes():
    execute_notebook("model_comparison.ipynb")
