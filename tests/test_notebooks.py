"""The notebooks run from top to bottom without error (in a fresh kernel, float64)."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
# The kernels share XLA's compiles among themselves through JAX's persistent cache (what they
# compile outside jaxcontact's eager entry points: `collide_oblique`, `trajectory`, their own
# `jax.jit`), and read the executables the tests' processes keep in jaxcontact's cache
# (tests/conftest.py), which writes nothing while JAX's cache is on. Every result is still computed.
KERNEL_CACHE = ROOT / ".pytest_cache" / "jax-compilation-notebooks"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch):
    from nbclient import NotebookClient
    import nbformat

    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(KERNEL_CACHE))
    monkeypatch.setenv("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")

    nb = nbformat.read(path, as_version=4)
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    ).execute()
    errors = [
        o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"
    ]
    assert not errors
