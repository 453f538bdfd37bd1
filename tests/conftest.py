import os
import pathlib
import subprocess
import sys

import jax
import numpy as np
import pytest

# Tests run in float64. (jaxcontact itself never changes this setting.)
jax.config.update("jax_enable_x64", True)

# One cache of compiled executables for this test run's processes: jaxcontact's own (its eager
# entry points: `collide`, the fits, the samplers, with concrete inputs), shared by the
# two pytest workers and the CLI subprocesses and notebook kernels they start (which inherit the
# environment). It saves the tracing as well as XLA's compile, where JAX's persistent compilation
# cache saves only the compile (and, measured over the whole suite, served 29 of its 1600
# compiles). jaxcontact's cache writes nothing while JAX's is on, so JAX's is off here (a caller's
# JAX_COMPILATION_CACHE_DIR turns it back on, and then jaxcontact's only reads). Every result is
# still computed. tests/test_cache.py tests the cache itself in directories of its own.
_CACHE = pathlib.Path(__file__).resolve().parent.parent / ".pytest_cache" / "jaxcontact-executables"
os.environ.setdefault("JAXCONTACT_CACHE_DIR", str(_CACHE))
if os.environ.get("JAX_COMPILATION_CACHE_DIR"):
    jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])

# XLA's CPU compiler with its older (elemental) fusion emitters instead of the newer MLIR ones:
# about a third less compile time for our solves (docs/startup.md), the same results to the last
# bits. Compiles are most of this suite's time. Set in the environment before JAX starts its
# backend, so that the workers, CLI subprocesses and notebook kernels inherit it. A caller's own
# setting of the flag wins: `make test-isa` runs XLA's default emitters, so that the default
# code is tested too. An XLA that does not know the flag would abort the process: it is probed first.
_EMITTERS = "--xla_cpu_use_fusion_emitters=false"


def _xla_knows(flag: str) -> bool:
    env = {**os.environ, "XLA_FLAGS": flag}
    probe = "import jax; jax.devices()"
    return subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True).returncode == 0


if "xla_cpu_use_fusion_emitters" not in os.environ.get("XLA_FLAGS", "") and _xla_knows(_EMITTERS):
    os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} {_EMITTERS}".strip()


@pytest.fixture(scope="session")
def materials():
    import jaxcontact as jc

    return jc.materials()


@pytest.fixture(scope="session")
def table3(materials):
    """For every Table 1 sphere on the SS plate: contact, Table 3 model, and restitution generated
    from Table 3 at V0 (noise-free; these are not measurements)."""
    from helpers import TIGHT, V0
    import jaxcontact as jc

    params = jc.particle_wall_parameters()
    out = {}
    for abbr, sphere in materials.items():
        contact = jc.Contact.sphere_wall(sphere, materials["SS"])
        model = params[abbr].model()
        out[abbr] = (
            contact,
            model,
            np.asarray(jc.collide(model, contact, V0, **TIGHT).restitution),
        )
    return out
