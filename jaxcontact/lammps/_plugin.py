"""Building the plugin (pair style `jc/powerlaw`, fix `jc/wall/powerlaw`) against the installed
LAMMPS wheel, once, into a user cache folder."""

import hashlib
import importlib.resources
import os
import pathlib
import shlex
import shutil
import subprocess
import tempfile

from .._util.files import user_cache_dir, write_atomic
from ._install import installation

SOURCES = ("jc_powerlaw.h", "jc_friction.h", "pair_jc_powerlaw.h", "pair_jc_powerlaw.cpp",
           "fix_jc_history.h", "fix_jc_history.cpp", "fix_jc_wall.h", "fix_jc_wall.cpp",
           "fix_jc_wall_powerlaw.h", "fix_jc_wall_powerlaw.cpp", "fix_jc_wall_region.h",
           "fix_jc_wall_region.cpp", "jcplugin.cpp")  # fmt: skip
COMPILED = tuple(name for name in SOURCES if name.endswith(".cpp"))
LIBRARY = "jcplugin.so"


class PluginBuildError(RuntimeError):
    """The C++ compiler failed to build the plugin; the message holds its whole output."""


def plugin_sources() -> pathlib.Path:
    """The folder of the plugin's C++ sources in the installed package (GPL-2.0, see its `COPYING`)."""
    folder = pathlib.Path(str(importlib.resources.files("jaxcontact").joinpath("lammps", "plugin")))
    missing = [name for name in SOURCES if not (folder / name).is_file()]
    if missing:
        raise FileNotFoundError(f"jaxcontact's LAMMPS plugin sources are missing: {', '.join(missing)}")
    return folder


def cache_root() -> pathlib.Path:
    """`$JAXCONTACT_CACHE_DIR` (where not empty), else the user's cache directory
    (`user_cache_dir`: `~/.cache/jaxcontact` on Linux)."""
    if os.environ.get("JAXCONTACT_CACHE_DIR"):
        return pathlib.Path(os.environ["JAXCONTACT_CACHE_DIR"]).expanduser()
    return user_cache_dir()


def compile_command(sources: pathlib.Path, output: pathlib.Path) -> list[str]:
    """The compiler command that builds the plugin into `output` (a plain g++ line: the wheel's
    CMake package configuration points one folder too high). `$CXX` names the compiler (default
    `g++`); it links `liblammps` and the MPI library by path, with run paths to their folders."""
    found = installation()
    compiler = os.environ.get("CXX", "g++")
    if shutil.which(compiler) is None:
        raise PluginBuildError(
            f"no C++ compiler {compiler!r} on PATH to build the LAMMPS plugin: install g++ or set $CXX"
        )
    includes = [f"-I{found.include}"] + ([f"-I{found.mpi_include}"] if found.mpi_include else [])
    libraries = [str(found.library), f"-Wl,-rpath,{found.library.parent}"]
    if found.mpi_library is not None:
        libraries += [str(found.mpi_library), f"-Wl,-rpath,{found.mpi_library.parent}"]
    flags = ["-std=c++17", "-O2", "-fPIC", "-shared", "-DLAMMPS_SMALLBIG", "-Wall"]
    return [compiler, *flags, *includes, *(str(sources / n) for n in COMPILED), "-o", str(output), *libraries]


def build_key(sources: pathlib.Path) -> str:
    """A hash of the sources, the LAMMPS version and library, and the compiler command: the name of
    the cache folder, so a change of any of them builds afresh."""
    found = installation()
    digest = hashlib.sha256()
    for name in SOURCES:
        digest.update(name.encode() + b"\0" + (sources / name).read_bytes() + b"\0")
    stat = found.library.stat()
    digest.update(f"{found.version}\0{found.library}\0{stat.st_size}\0{stat.st_mtime_ns}\0".encode())
    digest.update(" ".join(compile_command(sources, pathlib.Path(LIBRARY))).encode())
    return digest.hexdigest()[:16]


def plugin_path(rebuild: bool = False) -> pathlib.Path:
    """The jaxcontact LAMMPS plugin, built on first use against the installed LAMMPS wheel.

    The plugin adds pair style `jc/powerlaw` and fix `jc/wall/powerlaw` (the normal force
    F = K δ^α + C δ^β sign(v)|v|^γ between spheres, and between spheres and flat walls, described
    on the page *Using calibrated models in LAMMPS*). Its C++ sources ship in
    `jaxcontact/lammps/plugin/` under the GPL-2.0, because the plugin links LAMMPS. The first call
    compiles them with one `g++` command (`$CXX` to change it; a few seconds) into
    `~/.cache/jaxcontact/lammps-plugin/<hash>/jcplugin.so` (`$JAXCONTACT_CACHE_DIR` or
    `$XDG_CACHE_HOME` move the cache); the hash covers the sources, the LAMMPS version and library,
    and the compiler command, so any change of them builds afresh. The library is written through
    a temporary file and a rename, so concurrent callers never see half of one.

    **Arguments:**

    - `rebuild`: compile even when the cached library exists.

    **Returns:**

    The absolute path of `jcplugin.so`, for LAMMPS's `plugin load`.

    **Raises:** `LammpsNotInstalled` (an `ImportError`) without LAMMPS, whose one line says
    `pip install "jaxcontact[lammps]"`; `PluginBuildError` (a `RuntimeError`) when there is no
    compiler or it fails, with the compiler's whole output.
    """
    sources = plugin_sources()
    folder = cache_root() / "lammps-plugin" / build_key(sources)
    target = folder / LIBRARY
    if target.is_file() and not rebuild:
        return target
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{LIBRARY}.", suffix=".tmp")
    os.close(fd)
    command = compile_command(sources, pathlib.Path(tmp))
    try:
        proc = subprocess.run(command, capture_output=True, text=True)
        if proc.returncode != 0:
            raise PluginBuildError(
                f"building the LAMMPS plugin failed (exit status {proc.returncode}):\n"
                f"$ {shlex.join(command)}\n{proc.stdout}{proc.stderr}"
            )
        os.replace(tmp, target)
    finally:
        pathlib.Path(tmp).unlink(missing_ok=True)
    write_atomic(folder / "build-command.txt", lambda f: f.write(shlex.join(command) + "\n"))
    return target
