"""Finding the installed LAMMPS (the `lammps` and `mpich` wheels of `pip install "jaxcontact[lammps]"`)
and loading its Python module, without importing it before it is needed."""

import ctypes
import dataclasses
import importlib
import importlib.metadata
import importlib.util
import pathlib

INSTALL_HINT = 'pip install "jaxcontact[lammps]" (or: pip install lammps mpich)'


class LammpsNotInstalled(ImportError):
    """LAMMPS, its Python module or the MPI library it links is not installed; the message (one
    line) says how to install them."""


@dataclasses.dataclass(frozen=True)
class Installation:
    """Where the LAMMPS wheel and the MPI it links are (absolute paths)."""

    version: str
    """The `lammps` distribution's version, e.g. `2025.7.22.4.0`."""
    package: pathlib.Path
    """The `lammps` Python package's folder (holds `liblammps.so`)."""
    library: pathlib.Path
    """`liblammps.so.0`, or `liblammps.so`."""
    include: pathlib.Path
    """The folder of LAMMPS's C++ headers (`pair.h`, `fix.h`, ...)."""
    mpi_library: pathlib.Path | None
    """The mpich wheel's `libmpi.so.12`, or `None` where no mpich wheel is installed (a LAMMPS
    built elsewhere, whose library finds its MPI itself)."""
    mpi_include: pathlib.Path | None
    """The folder of the mpich wheel's `mpi.h`, or `None`."""


def _mpich_file(name: str) -> pathlib.Path | None:
    """A file of the installed `mpich` distribution by its name, or `None`."""
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        return None
    for f in files:
        if f.name == name:
            path = pathlib.Path(f.locate()).resolve()
            if path.exists():
                return path
    return None


def installation() -> Installation:
    """The installed LAMMPS wheel, found through package metadata (nothing is imported or loaded).

    **Returns:**

    An `Installation`.

    **Raises:** `LammpsNotInstalled` (an `ImportError`) when the `lammps` package or its library
    is missing; its one line says `pip install "jaxcontact[lammps]"`.
    """
    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        raise LammpsNotInstalled(f"LAMMPS is not installed: {INSTALL_HINT}")
    package = pathlib.Path(spec.origin).resolve().parent
    library = next((p for p in (package / "liblammps.so.0", package / "liblammps.so") if p.exists()), None)
    if library is None:
        raise LammpsNotInstalled(
            f"the lammps Python package at {package} has no liblammps.so (not the PyPI wheel?): "
            + INSTALL_HINT
        )
    try:
        version = importlib.metadata.version("lammps")
    except importlib.metadata.PackageNotFoundError:
        version = "unknown"
    mpi_header = _mpich_file("mpi.h")
    return Installation(
        version=version,
        package=package,
        library=library,
        include=package / "include" / "lammps",
        mpi_library=_mpich_file("libmpi.so.12"),
        mpi_include=None if mpi_header is None else mpi_header.parent,
    )


def load_lammps():
    """The `lammps` Python module, importable and able to open its library.

    The wheel's `liblammps.so` needs the mpich wheel's `libmpi.so.12`, which lies in the
    environment's `lib/`, off the library search path; and `LD_LIBRARY_PATH` cannot be changed
    for a process after it started. So the MPI library is loaded first, by its absolute path and
    with `RTLD_GLOBAL` (`ctypes.CDLL`): the dynamic loader then finds it loaded when `liblammps.so`
    asks for it by name. (LAMMPS's own `lmp` launcher sets `LD_LIBRARY_PATH` for its child process
    instead.)

    **Returns:** the `lammps` module.

    **Raises:** `LammpsNotInstalled` (an `ImportError`, one line with the install command).
    """
    found = installation()
    if found.mpi_library is not None:
        ctypes.CDLL(str(found.mpi_library), mode=ctypes.RTLD_GLOBAL)
    try:
        return importlib.import_module("lammps")
    except ImportError as exc:  # pragma: no cover - a broken installation
        raise LammpsNotInstalled(
            f"the lammps Python module does not import ({exc}): {INSTALL_HINT}"
        ) from None


def lammps_instance(*args: str):
    """A new LAMMPS instance (`lammps.lammps`) in this process, its output silenced.

    **Arguments:**

    - `*args`: command-line arguments for LAMMPS, after the default `-log none -screen none`
        (later ones win, e.g. `"-screen", "stdout"`).

    **Returns:** a `lammps.lammps` object; run input with its `commands_string` or `file`, and
    `close()` it when done.

    **Raises:** `LammpsNotInstalled` (an `ImportError`, one line) when LAMMPS or the MPI library
    is missing.
    """
    module = load_lammps()
    try:
        return module.lammps(cmdargs=["-log", "none", "-screen", "none", *args])
    except OSError as exc:
        raise LammpsNotInstalled(f"the LAMMPS library does not load ({exc}): {INSTALL_HINT}") from None
