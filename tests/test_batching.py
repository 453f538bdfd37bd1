"""Large batches: `chunk_size` (bounded memory) gives the same results as one vmap, to rounding, and
`mesh` splits the batch of `collide` and of `calibrate_batch` over devices (2 forced CPU devices, in a
subprocess) with the same results."""

import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

import jaxcontact as jc

ROOT = pathlib.Path(__file__).parent.parent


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


def test_bad_mesh_for_calibrate_batch(materials):
    contact = jc.Contact.sphere_wall(materials["BR"], materials["SS"])
    with pytest.raises(ValueError, match="`mesh` must be a one-axis jax.sharding.Mesh"):
        jc.calibrate_batch(jc.NonNewtonianDashpot(1.62e5, 1.30), contact, [[1.0, 2.0]], [[0.8, 0.7]], mesh=4)


def test_chunks_and_a_mesh_of_two_cpu_devices_give_the_same_results():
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
        one = jc.collide(model, contact, v0.reshape(1, 101))
        # chunk_size: 101 = 13 chunks of 8 (padded to 104); mesh: 2 devices with one chunk of 51
        # each. XLA vectorises other widths differently, so neither need be bit for bit: the values
        # agree to rounding (docs/solve.md, "Batches"; 1e-11 seen), far below the solve's tolerance.
        assert np.all(np.asarray(one.outcome) == jc.Outcome.SEPARATED)  # e 0.8-0.99: far from capture
        for kwargs, rtol in ((dict(chunk_size=8), 1e-12), (dict(mesh=jc.batch_mesh()), 1e-10)):
            other = jc.collide(model, contact, v0.reshape(1, 101), **kwargs)
            scale = float(np.max(np.asarray(one.impulse_repulsive)))
            for name in ("restitution", "contact_time", "repulsive_time", "impulse_repulsive",
                         "impulse_attractive", "max_force"):
                a, b = np.asarray(getattr(one, name)), np.asarray(getattr(other, name))
                assert a.shape == b.shape == (1, 101)
                atol = rtol * scale if name.startswith("impulse") else 0.0
                np.testing.assert_allclose(b, a, rtol=rtol, atol=atol, err_msg=f"{kwargs} {name}")
            # Rounding differences can move an accepted step or an event's Newton iterations, so the
            # step counts need not be equal on another CPU: within 5 % (and 3 steps) of each other.
            steps, steps_one = np.asarray(other.num_steps), np.asarray(one.num_steps)
            assert np.all(np.abs(steps - steps_one) <= 3 + 0.05 * steps_one), (kwargs, steps, steps_one)
            np.testing.assert_array_equal(np.asarray(other.outcome), np.asarray(one.outcome))

        # A mesh solves forward only, and says so, in one line, under differentiation in either mode.
        import jax.numpy as jnp
        mu = lambda th: jc.collide(jc.NonNewtonianDashpot(th, 1.48), contact, v0[:4],
                                   mesh=jc.batch_mesh()).restitution
        for derivative in (jax.jacfwd(mu), jax.grad(lambda th: mu(th).sum())):
            try:
                derivative(jnp.asarray(1.74e5))
                raise AssertionError("no error")
            except ValueError as error:
                assert "solves forward only" in str(error) and chr(10) not in str(error), error

        # calibrate_batch: 3 datasets (padded to 4 inside), split over the 2 devices. The data are
        # Table 3's SS curve and two scaled copies; LM from a common start.
        v = np.linspace(0.8, 2.6, 6)
        e = np.asarray(jc.collide(model, contact, v).restitution)
        sets = [e, 0.98 * e, 0.96 * e]
        start = jc.NonNewtonianDashpot(1e5, 1.3)
        fits = [jc.calibrate_batch(start, contact, [v] * 3, sets, method="lm", **kw)
                for kw in ({}, dict(mesh=jc.batch_mesh()))]
        assert fits[1].params.shape == (3, 2)
        assert all(bool(np.all(np.asarray(f.converged))) for f in fits), [f.reason for f in fits]
        np.testing.assert_allclose(np.asarray(fits[1].params), np.asarray(fits[0].params), rtol=1e-7)
        print("ok")
        """
    )
    # Two CPU devices, on top of the caller's XLA flags (`make test-isa` sets --xla_cpu_max_isa).
    flags = os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=2"
    env = dict(os.environ, XLA_FLAGS=flags.strip())
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600, cwd=ROOT
    )
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-3000:]
