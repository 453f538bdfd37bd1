"""Restitution data in: CSV files of measured (or generated) coefficients of restitution."""

import csv
import dataclasses
import math
import pathlib

import numpy as np

from .files import write_table
from .validation import first_invalid


@dataclasses.dataclass(frozen=True)
class RestitutionData:
    """Restitution against impact velocity, as read by [`load_restitution`][].

    **Fields:**

    - `v0`: impact velocities, in m/s, shape `(N,)`.
    - `restitution`: the coefficients of restitution, dimensionless, shape `(N,)`.
    - `sigma`: their standard errors, dimensionless, shape `(N,)`, or `None`.
    - `source`: where the data came from (the file's path).
    - `comments`: the file's `#` comment lines (its provenance), without the `#`.
    """

    v0: np.ndarray
    restitution: np.ndarray
    sigma: np.ndarray | None
    source: str
    comments: tuple[str, ...] = ()


_HEADERS = (["v0", "restitution"], ["v0", "restitution", "sigma"])


def load_restitution(path: str | pathlib.Path) -> RestitutionData:
    """Read a CSV of restitution data: a header `v0,restitution` or `v0,restitution,sigma`, then one
    row per measurement, v0 in m/s. Lines starting with `#` are comments (keep the data's provenance
    there) and blank lines are skipped.

    **Arguments:**

    - `path`: the file.

    **Returns:**

    A [`RestitutionData`][].

    **Raises:**

    `FileNotFoundError` if there is no such file; `ValueError` naming the file and line for a missing
    or wrong header, a row with the wrong number of fields, a value that is not a finite number,
    v0 ≤ 0, restitution outside [0, 1], σ ≤ 0, or a file with no data rows. Nothing is dropped
    silently.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such data file: {path}")
    comments, header, rows = [], None, []
    with path.open(newline="", encoding="utf-8") as f:
        for lineno, fields in _numbered_rows(f):
            if fields[0].lstrip().startswith("#"):
                comments.append(",".join(fields).lstrip()[1:].strip())
                continue
            fields = [x.strip() for x in fields]
            if header is None:
                if fields not in _HEADERS:
                    raise ValueError(
                        f"{path}:{lineno}: the header must be 'v0,restitution' or 'v0,restitution,sigma', "
                        f"got {','.join(fields)!r}"
                    )
                header = fields
                continue
            if len(fields) != len(header):
                raise ValueError(f"{path}:{lineno}: expected {len(header)} fields, got {len(fields)}")
            rows.append(_parse_row(path, lineno, header, fields))
    if header is None:
        raise ValueError(f"{path}: empty file: no header 'v0,restitution[,sigma]'")
    if not rows:
        raise ValueError(f"{path}: no data rows after the header")
    values = np.array(rows, dtype=float)
    sigma = values[:, 2] if len(header) == 3 else None
    return RestitutionData(values[:, 0], values[:, 1], sigma, str(path), tuple(comments))


def _numbered_rows(f):
    reader = csv.reader(f)
    for fields in reader:
        if fields and any(x.strip() for x in fields):
            yield reader.line_num, fields


def _parse_row(path, lineno, header, fields):
    values = []
    for name, text in zip(header, fields, strict=True):
        try:
            x = float(text)
        except ValueError:
            raise ValueError(f"{path}:{lineno}: {name} is not a number: {text!r}") from None
        if not math.isfinite(x):
            raise ValueError(f"{path}:{lineno}: {name} must be finite, got {text!r}")
        values.append(x)
    bad = first_invalid(*[[x] for x in values])
    if bad is not None:
        name, _, what = bad
        value = values[header.index(name)]
        raise ValueError(f"{path}:{lineno}: {name} must be {what}, got {value!r}")
    return values


def write_restitution(f, v0, restitution, sigma=None, comments=()) -> None:
    """Write restitution data to the open text file `f` in the format [`load_restitution`][] reads:
    `comments` as `#` lines first (say there where the numbers come from), v0 in m/s."""
    names = _HEADERS[sigma is not None]
    columns = [v0, restitution] + ([] if sigma is None else [sigma])
    floats = [np.asarray(c, dtype=float).reshape(-1) for c in columns]
    if len({c.size for c in floats}) != 1:
        raise ValueError(f"the columns must have equal lengths, got {[c.size for c in floats]}")
    write_table(f, dict(zip(names, floats, strict=True)), comments)
