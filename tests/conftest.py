import os
import pathlib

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
