"""Compiled executables kept between processes: the on-disk cache of jaxcontact's own entry points.

JAX compiles a function again in every new process (seconds for a solve, tens of seconds for a
fit). jaxcontact keeps the executables of the functions it calls eagerly (`collide` with concrete
inputs, the fits) in a directory of its own, and loads them in a later process instead of tracing
and compiling again. It never changes JAX's configuration (JAX's persistent compilation cache is
not used: it is global, and it keeps only XLA's part of the work, not the tracing).

**The mechanism.** `jax.experimental.serialize_executable`: the compiled XLA executable itself,
which loads in a fraction of a second with nothing to trace or compile. (`jax.export` keeps
StableHLO, portable across machines and versions, but loading it still runs XLA's compiler, the
larger part of the wait.) An executable is specific to the machine's backend and to the versions
that made it, so those are in the key.

**The key** holds everything that changes the executable: the entry point's name, the versions of
jax and jaxlib, a digest of jaxcontact's source files (so that an edited checkout never runs a stale
executable), the backend, its version, the device kind and count, the enabled float64 and
`XLA_FLAGS`, the structure, shapes and dtypes of the array arguments, and the values of the static
ones. Static values whose text names an object's identity (`<... at 0x...>`) are not cached on
disk.

**An entry** is one file: a header (a magic line, the key, the payload's length and SHA-256, the
custom calls the executable makes), then the payload. Only executables whose custom calls are
LAPACK's are kept (a host callback, for one, names a Python object of the process that made it).
It is written to a temporary sibling and renamed into place, so that two processes
filling the cache at once each leave a whole entry. An entry whose magic, key, length or checksum
does not match, or that does not load, is compiled again and rewritten, never trusted.

**The directory**: `$JAXCONTACT_CACHE_DIR` if set (the empty string turns the cache off), else the
platform's user cache directory: `$XDG_CACHE_HOME/jaxcontact` or `~/.cache/jaxcontact` on Linux,
`~/Library/Caches/jaxcontact` on macOS, `%LOCALAPPDATA%\\jaxcontact\\Cache` on Windows.

Nothing is written while JAX's own persistent compilation cache is on
(`jax_compilation_cache_dir`): an executable it hands back lacks, serialized again, parts of its
code. And the first run of a loaded executable is checked: one that fails is compiled again.

Under a user's own `jax.jit`, `vmap` or `grad` nothing here is used: the inputs are traced, and the
computation is part of the user's function.
"""

import functools
import hashlib
import importlib.metadata
import json
import os
import pathlib
import pickle
import re
import threading

import equinox as eqx
import jax
from jax.experimental import serialize_executable
import numpy as np

from .files import user_cache_dir, write_atomic

_MAGIC = b"jaxcontact-executable 1\n"
_SUFFIX = ".jxc"
_MEMORY: dict = {}
_STATIC_TEXT: dict = {}
_LOCK = threading.Lock()
# What this process did: executables loaded from disk, compiled, written, and entries refused.
_COUNTS = {"loaded": 0, "compiled": 0, "stored": 0, "refused": 0}


def cache_dir() -> pathlib.Path | None:
    """The directory of the compiled-executable cache: `$JAXCONTACT_CACHE_DIR`, else the user's
    cache directory (`user_cache_dir`); `None` where it is turned off (`JAXCONTACT_CACHE_DIR=""`)."""
    env = os.environ.get("JAXCONTACT_CACHE_DIR")
    if env is not None:
        return pathlib.Path(env).expanduser() if env else None
    return user_cache_dir()


@functools.cache
def _source_digest() -> str:
    """SHA-256 of jaxcontact's Python sources (names and contents), once per process."""
    package = pathlib.Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


@functools.cache
def _machine() -> dict:
    device = jax.devices()[0]
    return {
        "jax": jax.__version__,
        "jaxlib": importlib.metadata.version("jaxlib"),
        "jaxcontact": _source_digest(),
        "backend": device.platform,
        "backend_version": device.client.platform_version,
        "device_kind": device.device_kind,
        "devices": jax.device_count(),
    }


def _environment() -> dict:
    flags = os.environ.get("XLA_FLAGS", "")
    return {**_machine(), "x64": bool(jax.config.jax_enable_x64), "xla_flags": flags}


def _key(name: str, dynamic, static) -> tuple[str, bool]:
    """(The key text, whether it may go to disk) of the entry point `name` at the array
    arguments `dynamic` (a pytree) and the static arguments `static`."""
    shapes = [(tuple(x.shape), str(x.dtype)) for x in jax.tree.leaves(dynamic)]
    static_text = _static_text(jax.tree.structure(dynamic), static)
    text = json.dumps({"name": name, "env": _environment(), "shapes": shapes, "static": static_text})
    return text, " at 0x" not in static_text


def _static_text(structure, static) -> str:
    """The text of the static arguments in the key, worked out once per distinct value (by hash and
    equality, as `jax.jit` tells static arguments apart): `repr` of a large static part (a master
    table's grids) takes 20 ms, as long as the whole call on the master path."""
    try:
        return _STATIC_TEXT[structure, static]
    except KeyError:
        text = _STATIC_TEXT[structure, static] = f"{structure}|{static!r}"
        return text
    except TypeError:  # unhashable static values: nothing to remember them by
        return f"{structure}|{static!r}"


def _path(directory: pathlib.Path, key: str) -> pathlib.Path:
    return directory / (hashlib.sha256(key.encode()).hexdigest()[:40] + _SUFFIX)


def _load(path: pathlib.Path, key: str):
    """(The executable, its output's structure) in the entry at `path`, or `None` where there is
    none, or it is not whole, not this key's, or does not load."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    try:
        if not data.startswith(_MAGIC):
            return None
        header_end = data.index(b"\n", len(_MAGIC))
        header = json.loads(data[len(_MAGIC) : header_end])
        payload = data[header_end + 1 :]
        if header["key"] != key or header["length"] != len(payload):
            return None
        if header["sha256"] != hashlib.sha256(payload).hexdigest():
            return None
        if not _portable(header["targets"]):
            return None
        serialized, in_tree, out_tree, skeleton = pickle.loads(payload)
        _prepare(header["targets"])
        executable = serialize_executable.deserialize_and_load(serialized, in_tree, out_tree)
        return executable, jax.tree.structure(skeleton), tuple(header["targets"])
    except Exception:  # noqa: BLE001 (a damaged entry of any kind is recompiled, never trusted)
        return None


def _store(path: pathlib.Path, key: str, executable, out_structure, targets) -> bool:
    """Write the entry atomically (a temporary sibling, renamed into place). `False` where the
    executable cannot be serialized or the directory not written (the cache is an optimisation:
    nothing fails for it). The output's structure is kept as an instance with integer leaves (the
    pytree definitions of equinox Modules do not survive pickling). Nothing is written while JAX's
    own persistent compilation cache is on: an executable it hands back, serialized again, lacks
    parts of its code (it fails in a later process with "Function ... not found")."""
    if not _portable(targets) or jax.config.jax_compilation_cache_dir:
        return False
    try:
        skeleton = jax.tree.unflatten(out_structure, range(out_structure.num_leaves))
        payload = pickle.dumps((*serialize_executable.serialize(executable), skeleton))
    except Exception:  # noqa: BLE001
        return False
    digest = hashlib.sha256(payload).hexdigest()
    header = json.dumps({"key": key, "length": len(payload), "sha256": digest, "targets": list(targets)})
    try:
        write_atomic(path, lambda f: f.write(_MAGIC + header.encode() + b"\n" + payload), binary=True)
    except OSError:
        return False
    return True


def flat_function(fn, structure, static):
    """`fn` as a function of the flat array leaves (of `structure`, with the `static` rest)
    returning flat leaves, and a list that receives its output's structure when it is traced."""
    out_structure = []

    def flat(*xs):
        out = fn(*eqx.combine(jax.tree.unflatten(structure, xs), static))
        out_leaves, tree = jax.tree.flatten(out)
        out_structure.append(tree)
        return tuple(out_leaves)

    return flat, out_structure


def _compile(fn, leaves, structure, static):
    """`fn` compiled at the array `leaves` (of `structure`) and the `static` rest, as a function of
    the flat leaves returning flat leaves: (the executable, its output's structure, the custom
    calls it makes)."""
    flat, out_structure = flat_function(fn, structure, static)
    lowered = jax.jit(flat).lower(*leaves)
    targets = tuple(sorted(set(re.findall(r"custom_call @(\w+)", lowered.as_text()))))
    options = compiler_options()
    if not options:
        return lowered.compile(), out_structure[0], targets
    try:
        executable = lowered.compile(compiler_options=options)
    except Exception:  # noqa: BLE001 (an XLA that does not know the option: its defaults)
        executable = lowered.compile()
    return executable, out_structure[0], targets


def compiler_options() -> dict:
    """XLA's options for jaxcontact's own executables (this call's only: JAX's configuration and
    the environment are left as they are). On CPU, XLA's elemental fusion emitters instead of its
    default MLIR ones: XLA's step of a first call takes about two thirds of the time with them (the
    whole first call, tracing included, 19-27 % less), steady calls are as fast within this
    machine's noise, and the results agree to the last bits (docs/startup.md,
    `benchmarks/fusion_emitters.py`). Where `XLA_FLAGS` sets the emitters, that setting is kept."""
    if jax.default_backend() != "cpu" or "xla_cpu_use_fusion_emitters" in os.environ.get("XLA_FLAGS", ""):
        return {}
    return {"xla_cpu_use_fusion_emitters": False}


def _portable(targets) -> bool:
    """Whether an executable making these custom calls may be kept on disk: LAPACK's (prepared
    before loading, `_prepare`) and no other (a host callback, for one, names a Python object of
    the process that compiled it)."""
    return all(t.startswith("lapack_") for t in targets)


def _prepare(targets) -> None:
    """Make the custom calls of a loaded executable callable in this process: LAPACK's functions
    are found when a computation that uses them is first lowered, which a loaded executable
    never is (and calling them before that crashes the process)."""
    if any(t.startswith("lapack_") for t in targets):
        from jaxlib import lapack

        lapack.prepare_lapack_call("getrf_ffi", np.dtype("float64"))


def compiled(name: str, fn, args):
    """`fn(*args)` through a compiled executable kept in memory and, where the cache is on, on disk
    (see the module docstring). `args` are concrete: their arrays are the executable's inputs,
    everything else is static. (Under a user's own transformations the caller does not come here.)
    """
    dynamic, static = eqx.partition(args, eqx.is_array)
    leaves, structure = jax.tree.flatten(dynamic)
    key, durable = _key(name, dynamic, static)
    with _LOCK:
        entry = _MEMORY.get(key)
    out = None
    if entry is None:
        entry, out = _load_or_compile(fn, leaves, structure, static, key, durable)
        with _LOCK:
            _MEMORY[key] = entry
    executable, out_structure, _ = entry
    return jax.tree.unflatten(out_structure, executable(*leaves) if out is None else out)


def _load_or_compile(fn, leaves, structure, static, key, durable):
    """(The entry, and its outputs at `leaves` where they were computed to check a loaded one):
    from disk where a whole entry of `key` loads and runs, else compiled (and stored)."""
    directory = cache_dir() if durable else None
    path = None if directory is None else _path(directory, key)
    existed = path is not None and path.exists()
    entry = None if path is None else _load(path, key)
    if entry is not None:
        # A loaded executable's first run is checked: one that fails is recompiled, never trusted.
        try:
            out = jax.block_until_ready(entry[0](*leaves))
            _COUNTS["loaded"] += 1
            return entry, out
        except Exception:  # noqa: BLE001
            path.unlink(missing_ok=True)
    _COUNTS["refused"] += existed
    entry = _compile(fn, leaves, structure, static)
    _COUNTS["compiled"] += 1
    if path is not None and _store(path, key, *entry):
        _COUNTS["stored"] += 1
    return entry, None


class CacheInfo(eqx.Module):
    """What the compiled-executable cache holds, and what this process did with it.

    - `directory`: where it lives (`None` when turned off by `JAXCONTACT_CACHE_DIR=""`).
    - `entries`, `size`: the number of entries on disk and their total size, in bytes.
    - `loaded`, `compiled`, `stored`, `refused`: in this process, the executables loaded from
      disk, compiled, written, and the entries found but not trusted (damaged, or another key's).
    """

    directory: pathlib.Path | None
    entries: int
    size: int
    loaded: int
    compiled: int
    stored: int
    refused: int


def cache_info() -> CacheInfo:
    """The compiled-executable cache: its directory, entries and size on disk (bytes), and what
    this process loaded, compiled, stored and refused (see [`CacheInfo`][jaxcontact.CacheInfo])."""
    directory = cache_dir()
    files = [] if directory is None or not directory.is_dir() else sorted(directory.glob("*" + _SUFFIX))
    size = 0
    for f in files:
        try:
            size += f.stat().st_size
        except OSError:  # removed meanwhile by another process
            pass
    return CacheInfo(directory, len(files), size, **_COUNTS)


def clear_cache() -> CacheInfo:
    """Remove every entry (and stale temporary files) from the compiled-executable cache, and the
    executables kept in this process's memory. Returns the [`CacheInfo`][jaxcontact.CacheInfo]
    from before (what was removed)."""
    info = cache_info()
    with _LOCK:
        _MEMORY.clear()
    if info.directory is not None and info.directory.is_dir():
        for f in list(info.directory.glob("*" + _SUFFIX)) + list(info.directory.glob(".*.tmp")):
            f.unlink(missing_ok=True)
    return info
