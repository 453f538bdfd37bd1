"""Large batches: `chunk_size` (bounded memory) gives the same results as one vmap, to rounding, and
`mesh` splits the batch over devices (2 forced CPU devices, in a subprocess) with the same results."""

import os
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import jaxcontact as jc

ROOT = pathlib.Path(__file__).parent.parent


def test_chunked_gives_the_same_results(materials):
    contact = jc.Contact.sphere_wall(materials["BR"], materials["SS"])
    model = jc.NonNewtonianDashpot(1.62e5, 1.30)
    v0 = np.linspace(0.05, 3.0, 21).reshape(3, 7)
    plain = jc.collide(model, contact, v0)
    chunked = jc.collide(model, contact, v0, chunk_size=4)  # 21 = 5 chunks of 4 and a remainder
    for name in ("restitution", "contact_time", "repulsive_time", "impulse_attractive", "num_steps"):
        a, b = np.asarray(getattr(plain, name)), np.asarray(getattr(chunked, name))
        assert a.shape == b.shape == (3, 7)
        # Equal to rounding: the remainder chunk is a vmap of another width, which XLA vectorises
        # differently (2e-14 seen).
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(chunk_size=0), "`chunk_size` must be a positive integer"),
        (dict(chunk_size=2.5), "`chunk_size` must be a positive integer"),
        (dict(mesh="all"), "`mesh` must be a one-axis jax.sharding.Mesh"),
    ],
)
def test_bad_batching_arguments(materials, kwargs, message):
    contact = jc.Contact.sphere_wall(materials["BR"], materials["SS"])
    with pytest.raises(ValueError, match=message):
        jc.collide(jc.NonNewtonianDashpot(1.62e5, 1.30), contact, [1.0], **kwargs)


def test_mesh_of_two_cpu_devices_gives_the_same_results():
    code = textwrap.dedent(
        """
        import jax
        jax.config.update("jax_enable_x64", True)
        import numpy as np
        import jaxcontact as jc

        assert len(jax.devices()) == 2, jax.devices()
        m = jc.materials()
        contact = jc.Contact.sphere_wall(m["SS"], m["SS"])
        model = jc.NonNewtonianDashpot(1.74e5, 1.48)
        v0 = np.linspace(0.05, 3.0, 101)  # odd: padded to a multiple of 2 inside
        one = jc.collide(model, contact, v0)
        mesh = jc.batch_mesh()
        for kwargs in (dict(mesh=mesh), dict(mesh=mesh, chunk_size=8)):
            two = jc.collide(model, contact, v0, **kwargs)
            for name in ("restitution", "contact_time", "impulse_repulsive", "max_force"):
                a, b = np.asarray(getattr(one, name)), np.asarray(getattr(two, name))
                assert a.shape == b.shape == (101,)
                # Not bit for bit: XLA compiles the partitioned program differently (1e-11 seen).
                np.testing.assert_allclose(b, a, rtol=1e-10, atol=0)
            np.testing.assert_array_equal(np.asarray(two.num_steps), np.asarray(one.num_steps))
        print("ok")
        """
    )
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2")
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600, cwd=ROOT
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]
