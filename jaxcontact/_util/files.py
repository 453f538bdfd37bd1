"""Files: writing outputs whole or not at all, the one CSV writer, and the bundled data."""

import csv
import importlib.resources
import os
import pathlib
import sys
import tempfile

import numpy as np


def user_cache_dir() -> pathlib.Path:
    """The platform's user cache directory for jaxcontact: `$XDG_CACHE_HOME/jaxcontact` or
    `~/.cache/jaxcontact` on Linux, `~/Library/Caches/jaxcontact` on macOS,
    `%LOCALAPPDATA%\\jaxcontact\\Cache` on Windows (`$JAXCONTACT_CACHE_DIR` overrides it where
    it is used)."""
    home = pathlib.Path.home()
    if sys.platform == "darwin":
        return home / "Library" / "Caches" / "jaxcontact"
    if sys.platform.startswith("win"):
        base = os.environ.get("LOCALAPPDATA")
        return (pathlib.Path(base) if base else home / "AppData" / "Local") / "jaxcontact" / "Cache"
    base = os.environ.get("XDG_CACHE_HOME")
    return (pathlib.Path(base).expanduser() if base else home / ".cache") / "jaxcontact"


def write_atomic(path: pathlib.Path, write, binary: bool = False) -> None:
    """Write `path` through a temporary sibling and a rename, so that an interrupted run never
    leaves a half-written file. `write(f)` gets the open temporary file (text, UTF-8, or binary
    when `binary`)."""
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


def write_table(f, columns: dict, comments=(), number=None) -> None:
    """Write `columns` (`{header: 1-D values}`, equal lengths) as CSV to the open text file `f`,
    after `comments` as `# ` lines (a string is split into lines). Floats are written with `number`
    (default `repr`, which round-trips exactly)."""
    if isinstance(comments, str):
        comments = comments.splitlines()
    names = list(columns)
    values = [np.asarray(columns[k]).reshape(-1).tolist() for k in names]
    number = repr if number is None else number
    for line in comments:
        f.write(f"# {line}\n")
    w = csv.writer(f, lineterminator="\n")
    w.writerow(names)
    w.writerows([number(x) if isinstance(x, float) else x for x in row] for row in zip(*values, strict=True))


def write_csv(path, columns: dict, comments=(), number=None) -> pathlib.Path:
    """`write_table` to the file `path`, atomically (the package's one CSV writer). Returns the
    path."""
    write_atomic(pathlib.Path(path), lambda f: write_table(f, columns, comments, number))
    return pathlib.Path(path)


def data_file(name: str):
    """A file bundled in `jaxcontact/data/` (read with `importlib.resources`)."""
    packaged = importlib.resources.files("jaxcontact").joinpath("data", name)
    if not packaged.is_file():
        raise FileNotFoundError(f"jaxcontact's bundled data file {name!r} is missing from the installation")
    return packaged


def read_table(name: str) -> list[dict[str, str]]:
    """The rows of a bundled CSV file as dicts, its `#` comment lines skipped."""
    with data_file(name).open("r", encoding="utf-8") as f:
        lines = [line for line in f if not line.startswith("#")]
    return list(csv.DictReader(lines))
