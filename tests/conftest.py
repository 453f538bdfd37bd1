import os
import pathlib

import jax
import numpy as np
import pytest

# Tests run in float64. (jaxcontact itself never changes this setting.)
jax.config.update("jax_enable_x64", True)

# One persistent compilation cache for this test run's processes: the pytest workers, and the CLI
# subprocesses and notebook kernels they start (which inherit the environment). It only saves XLA
# compile time; every result is still computed.
_CACHE = pathlib.Path(__file__).resolve().parent.parent / ".pytest_cache" / "jax-compilation"
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR", str(_CACHE))
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.5")
jax.config.update("jax_compilation_cache_dir", os.environ["JAX_COMPILATION_CACHE_DIR"])
jax.config.update(
    "jax_persistent_cache_min_compile_time_secs",
    float(os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"]),
)

# jaxcontact's own cache of compiled executables is off for the tests' processes (it writes nothing
# while JAX's persistent cache above is on anyway); tests/test_cache.py turns it on in directories
# of its own.
os.environ["JAXCONTACT_CACHE_DIR"] = ""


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
