"""The on-disk cache of compiled executables (`jaxcontact/_util/compiled.py`): a hit, a miss, a
version change, damaged entries, two writers at once, the switch that turns it off, the CLI, a
fresh process's `collide`, and an import that loads neither matplotlib nor optax."""

import json
import os
import pathlib
import subprocess
import sys
import textwrap

import jax
from jax.experimental.compilation_cache import compilation_cache
import jax.numpy as jnp
import numpy as np
import pytest

from helpers import reference_collision
import jaxcontact as jc
from jaxcontact._cli.main import main
from jaxcontact._util import compiled as cache

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _scaled(x, factor):
    """The cached function of these tests: x·factor (an array and a static float)."""
    return jnp.sin(x) * factor


@pytest.fixture
def directory(tmp_path, monkeypatch):
    """A fresh, empty cache directory, nothing of this process's kept in memory, and JAX's own
    persistent compilation cache (which the test run turns on, see conftest.py) off.

    (JAX reads its cache's directory once, when it first compiles: setting it to None afterwards
    leaves the cache in use, until `reset_cache`. Without it, an executable that another test's
    process had put into JAX's cache came back from it here, and jaxcontact's cache wrote it
    incomplete: a new process refused to load it.)"""
    monkeypatch.setenv("JAXCONTACT_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR", raising=False)
    monkeypatch.setattr(cache, "_MEMORY", {})
    monkeypatch.setattr(cache, "_COUNTS", dict.fromkeys(cache._COUNTS, 0))
    jax_cache = jax.config.jax_compilation_cache_dir
    jax.config.update("jax_compilation_cache_dir", None)
    compilation_cache.reset_cache()
    yield tmp_path
    jax.config.update("jax_compilation_cache_dir", jax_cache)
    compilation_cache.reset_cache()


def test_nothing_is_written_while_jax_persistent_cache_is_on(directory, tmp_path_factory):
    jax.config.update("jax_compilation_cache_dir", str(tmp_path_factory.mktemp("jax-cache")))
    compilation_cache.reset_cache()
    x = np.linspace(0.0, 1.0, 5)
    np.testing.assert_allclose(_call(x), 3.0 * np.sin(x), rtol=1e-15)
    assert _counts() == (0, 1, 0, 0) and jc.cache_info().entries == 0


def _call(x, factor=3.0):
    return np.asarray(cache.compiled("test", _scaled, (jnp.asarray(x), factor)))


def _forget(monkeypatch):
    """What a new process starts with: nothing in memory."""
    monkeypatch.setattr(cache, "_MEMORY", {})


def _counts():
    info = jc.cache_info()
    return info.loaded, info.compiled, info.stored, info.refused


def test_a_miss_is_compiled_and_stored_and_a_new_process_loads_it(directory, monkeypatch):
    x = np.linspace(0.0, 1.0, 5)
    np.testing.assert_allclose(_call(x), 3.0 * np.sin(x), rtol=1e-15)
    assert _counts() == (0, 1, 1, 0)
    info = jc.cache_info()
    assert info.directory == directory and info.entries == 1 and info.size > 0
    _call(x)  # in memory: nothing more
    assert _counts() == (0, 1, 1, 0)
    _forget(monkeypatch)
    np.testing.assert_allclose(_call(x + 0.5), 3.0 * np.sin(x + 0.5), rtol=1e-15)
    assert _counts() == (1, 1, 1, 0)


def test_a_new_shape_a_new_static_value_or_a_new_version_is_a_new_entry(directory, monkeypatch):
    x = np.linspace(0.0, 1.0, 5)
    _call(x)
    _call(np.linspace(0.0, 1.0, 6))
    np.testing.assert_allclose(_call(x, factor=4.0), 4.0 * np.sin(x), rtol=1e-15)
    assert jc.cache_info().entries == 3
    machine = dict(cache._machine(), jax="0.0.0")
    monkeypatch.setattr(cache, "_machine", lambda: machine)
    _forget(monkeypatch)
    _call(x)
    assert jc.cache_info().entries == 4 and _counts() == (0, 4, 4, 0)


def _damage(kind: str, path: pathlib.Path, other: pathlib.Path) -> None:
    data = path.read_bytes()
    if kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "flipped":
        path.write_bytes(data[:-100] + bytes([data[-100] ^ 0xFF]) + data[-99:])
    elif kind == "foreign":
        path.write_bytes(other.read_bytes())
    elif kind == "empty":
        path.write_bytes(b"")
    else:
        path.write_bytes(os.urandom(len(data)))


@pytest.mark.parametrize("kind", ["truncated", "flipped", "foreign", "empty", "garbage"])
def test_a_damaged_entry_is_compiled_again_never_trusted(directory, monkeypatch, kind):
    x = np.linspace(0.0, 1.0, 5)
    _call(x)
    (entry,) = directory.glob("*.jxc")
    _call(x, factor=5.0)
    (other,) = set(directory.glob("*.jxc")) - {entry}
    _damage(kind, entry, other)
    _forget(monkeypatch)
    np.testing.assert_allclose(_call(x), 3.0 * np.sin(x), rtol=1e-15)
    assert _counts() == (0, 3, 3, 1)
    _forget(monkeypatch)  # the rewritten entry is whole again
    np.testing.assert_allclose(_call(x), 3.0 * np.sin(x), rtol=1e-15)
    assert _counts() == (1, 3, 3, 1)


_WRITER = """
import sys
import jax
import jax
from jax.experimental.compilation_cache import compilation_cache
import jax.numpy as jnp
from jaxcontact._util import compiled as cache
x = jnp.linspace(0.0, 1.0, 64)
key, _ = cache._key("race", x, None)
path = cache._path(cache.cache_dir(), key)
entry = cache._compile(jnp.sin, [x], jax.tree.structure((x,)), (None,))
bad = 0
for _ in range(int(sys.argv[1])):
    cache._store(path, key, *entry)
    loaded = cache._load(path, key)
    bad += loaded is None or float(jnp.max(jnp.abs(loaded[0](x)[0] - jnp.sin(x)))) > 0.0
print(bad)
"""


@pytest.mark.subprocess
def test_two_processes_filling_the_cache_at_once_corrupt_nothing(directory):
    env = dict(os.environ, JAXCONTACT_CACHE_DIR=str(directory))
    writers = [
        subprocess.Popen([sys.executable, "-c", _WRITER, "40"], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outputs = [w.communicate(timeout=300)[0] for w in writers]
    assert [w.returncode for w in writers] == [0, 0]
    assert [int(o.split()[-1]) for o in outputs] == [0, 0]  # every read saw a whole entry
    assert len(list(directory.glob("*.jxc"))) == 1
    assert not list(directory.glob(".*.tmp"))


def test_an_empty_cache_dir_turns_the_cache_off(tmp_path, monkeypatch):
    monkeypatch.setenv("JAXCONTACT_CACHE_DIR", "")
    monkeypatch.setattr(cache, "_MEMORY", {})
    monkeypatch.setattr(cache, "_COUNTS", dict.fromkeys(cache._COUNTS, 0))
    monkeypatch.chdir(tmp_path)
    x = np.linspace(0.0, 1.0, 5)
    np.testing.assert_allclose(_call(x), 3.0 * np.sin(x), rtol=1e-15)
    info = jc.cache_info()
    assert info.directory is None and (info.compiled, info.stored) == (1, 0)
    assert not list(tmp_path.rglob("*.jxc"))


def test_the_cli_shows_and_clears_the_cache(directory, capsys):
    _call(np.linspace(0.0, 1.0, 5))
    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert str(directory) in out and "entries: 1" in out
    assert main(["cache", "clear"]) == 0
    assert "cleared 1 entries" in capsys.readouterr().out
    assert jc.cache_info().entries == 0


_COLLIDE = """
import json, math, sys
import jax
jax.config.update("jax_enable_x64", True)
import jaxcontact as jc
mats = jc.materials()
contact = jc.Contact.sphere_wall(mats["SS"], mats["SS"])
model = jc.particle_wall_parameters()["SS"].model()
out = jc.collide(model, contact, [0.3, 1.2, 2.5])
# Four velocities share the bucket of three (padded to 4): nothing more is compiled or loaded.
four = jc.collide(model, contact, [0.3, 1.2, 2.5, 3.1])
assert four.restitution.shape == (4,)
assert abs(four.restitution[:3] - out.restitution).max() <= 1e-14 * abs(out.restitution).max()
# collide_oblique: elastic (Hertz) on Chung & Ooi's alumina, sliding throughout at 60° and 80°.
alumina = jc.Material(name="alumina", youngs_modulus=3.8e11, poisson_ratio=0.23, density=4000.0,
                      radius=2.5e-3)
friction = jc.Friction(mu=0.092, stiffness=jc.mindlin_stiffness(alumina, alumina))
theta = [1.0471975511965976, 1.3962634015954636]
slid = jc.collide_oblique(jc.Hertz(), friction, jc.Contact.sphere_wall(alumina, alumina),
                          [3.9 * math.cos(t) for t in theta], [3.9 * math.sin(t) for t in theta])
from jaxcontact._util.compiled import compiler_options
info = jc.cache_info()
print(json.dumps([out.restitution.tolist(), info.loaded, info.compiled, compiler_options(),
                  slid.tangential_restitution.tolist()]))
"""


@pytest.mark.slow
def test_the_master_path_is_kept_and_one_entry_serves_every_length_up_to_its_bucket(
    directory, monkeypatch, materials
):
    """`collide(method="master")` with concrete inputs: compiled once for lengths 1-128 (padded,
    cut back), a new process loads it, and the answers are an independent solve's (scipy) to the
    table's 1e-7."""
    contact = jc.Contact.sphere_wall(materials["LCS"], materials["SS"])
    model = jc.NonNewtonianDashpot(1.35e5, 1.72)
    v = np.linspace(0.8, 2.6, 7)
    first = np.asarray(jc.collide(model, contact, v, method="master").restitution)
    assert _counts() == (0, 1, 1, 0)
    shorter = np.asarray(jc.collide(model, contact, v[:3], method="master").restitution)
    assert shorter.shape == (3,) and _counts() == (0, 1, 1, 0)
    np.testing.assert_allclose(shorter, first[:3], rtol=1e-14)
    _forget(monkeypatch)
    again = np.asarray(jc.collide(model, contact, v, method="master").restitution)
    assert _counts() == (1, 1, 1, 0)
    np.testing.assert_allclose(again, first, rtol=1e-14)
    k, c = float(model.stiffness(contact)), float(model.damping_coefficient(contact))
    reference = [
        reference_collision(float(contact.mass), k, c, 1.5, 1.0, 1.72, u, rtol=1e-11).restitution for u in v
    ]
    np.testing.assert_allclose(first, reference, rtol=0, atol=2e-7)


@pytest.mark.subprocess
def test_a_fresh_process_loads_collide_and_gets_the_same_answer(directory, materials):
    # A user's environment: XLA's flags without the test run's choice of fusion emitters
    # (conftest.py), so that jaxcontact's own compiler options are the ones in use.
    flags = " ".join(f for f in os.environ.get("XLA_FLAGS", "").split() if "fusion_emitters" not in f)
    env = dict(os.environ, JAXCONTACT_CACHE_DIR=str(directory), XLA_FLAGS=flags)

    def run():
        done = subprocess.run([sys.executable, "-c", _COLLIDE], env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout.splitlines()[-1])

    cold, warm = run(), run()
    on_cpu = jax.default_backend() == "cpu"
    assert cold[1:4] == [0, 2, {"xla_cpu_use_fusion_emitters": False} if on_cpu else {}]
    assert warm[1:3] == [2, 0]  # collide's executable and collide_oblique's, loaded
    np.testing.assert_allclose(warm[0], cold[0], rtol=1e-12)
    np.testing.assert_allclose(warm[4], cold[4], rtol=1e-12)
    # Sliding throughout, elastic: e_t = 1 - μ(1 + e)·cot Θ with e = 1 (Chung & Ooi's test 4 limit).
    theta = np.array([np.pi / 3, 4 * np.pi / 9])
    np.testing.assert_allclose(warm[4], 1 - 2 * 0.092 / np.tan(theta), rtol=0, atol=1e-9)
    # And the loaded executable's answer is the collision's: against an independent reference.
    contact = jc.Contact.sphere_wall(materials["SS"], materials["SS"])
    model = jc.particle_wall_parameters()["SS"].model()
    ref = reference_collision(
        float(contact.mass), float(model.stiffness(contact)), float(model.damping_coefficient(contact)),
        1.5, 1.0, float(model.n), 1.2, rtol=1e-11,
    )  # fmt: skip
    assert abs(warm[0][1] - ref.restitution) < 1e-7


def test_an_option_xla_does_not_know_falls_back_to_its_defaults(directory, monkeypatch):
    """An XLA that rejects jaxcontact's compiler options ("No such compile option") compiles
    with its defaults, and the call gives its answer."""
    monkeypatch.setattr(cache, "compiler_options", lambda: {"xla_no_such_option": False})
    x = np.linspace(0.0, 1.0, 4)
    np.testing.assert_allclose(_call(x, 2.0), 2.0 * np.sin(x), rtol=1e-15)
    assert _counts()[1] == 1


def test_the_callers_own_choice_of_emitters_is_kept(monkeypatch):
    monkeypatch.setenv("XLA_FLAGS", "--xla_cpu_use_fusion_emitters=true")
    assert cache.compiler_options() == {}


@pytest.mark.subprocess
def test_import_loads_neither_matplotlib_nor_optax():
    code = textwrap.dedent(
        """
        import json, sys
        import jaxcontact
        print(json.dumps([m for m in ("matplotlib", "optax") if m in sys.modules]))
        """
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == []


def test_warmup_covers_each_model_class_and_fit_method_and_fills_the_cache(directory, capsys):
    from jaxcontact._cli import warmup

    cases = warmup._cases()
    labels = [label for label, _ in cases]
    for cls in (*warmup.MODELS, jc.LinearSpringDashpot, jc.Hertz):
        assert f"collide, {cls.__name__}" in labels
    for cls in warmup.MODELS:
        assert f"collide master, {cls.__name__}" in labels
    for method in ("lm", "optax", "master"):
        assert any(label.startswith(f"calibrate {method}, NonNewtonianDashpot") for label in labels)
    label, first = cases[0]
    before = jc.cache_info()  # (the starting models' scales are kept too)
    restitution = np.asarray(first())
    assert np.all((restitution > 0) & (restitution < 1))  # the example's LCS sphere rebounds
    after = jc.cache_info()
    assert after.stored == before.stored + 1 and after.entries == before.entries + 1
