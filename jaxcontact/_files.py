"""Writing output files so that an interrupted run never leaves a half-written one."""

import os
import pathlib
import tempfile


def write_atomic(path: pathlib.Path, write, binary: bool = False) -> None:
    """Write `path` through a temporary sibling and a rename. `write(f)` gets the open temporary
    file (text, UTF-8, or binary when `binary`)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        pathlib.Path(tmp).unlink(missing_ok=True)
        raise
