import jax
import pytest

# Tests run in float64. (jaxcontact itself never changes this setting.)
jax.config.update("jax_enable_x64", True)


@pytest.fixture(scope="session")
def materials():
    import jaxcontact as jc

    return jc.materials()
