"""A run's time series as a MATLAB file (``timeseries.mat``, level 5, ``scipy.io``).

MATLAB and Octave load it with ``load('timeseries.mat')`` and get

- ``time``: a column vector (n_rows x 1), s;
- one struct per vehicle, each signal a column vector of its field: ``leader.x``,
  ``follower1.u1`` (a column ``vehicle.signal`` of the CSV is ``vehicle.signal`` here);
  a column without a dot is a variable of its own;
- ``columns``: the CSV's column names in order (a cell array of char), and ``fields``:
  the ``struct.field`` each is stored in, for a reader that wants the CSV's order back.

Every name is a valid MATLAB identifier (a letter, then letters, digits and ``_``; at
most 63 characters); a name that is not one is made one (other characters become ``_``,
``x`` put before a leading digit or ``_``), and ``fields`` says where it went.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import atomic_path
from cosim_formation.errors import ResultFileError

#: the longest MATLAB identifier
MAX_NAME = 63
#: variables of the file besides the vehicles' structs
RESERVED = ("time", "columns", "fields")


def identifier(name: str) -> str:
    """``name`` as a valid MATLAB identifier (unchanged when it is one)."""
    text = re.sub(r"[^A-Za-z0-9_]", "_", name) or "x"
    if not text[0].isalpha():
        text = "x" + text
    return text[:MAX_NAME]


def _place(column: str, taken: dict[str, dict[str, Any] | None]) -> tuple[str, str | None]:
    """The variable (struct) and field of a column, unique in the file."""
    owner, dot, signal = column.partition(".")
    if dot and signal:
        var = identifier(owner)
        if var in RESERVED:
            var = identifier("v_" + owner)
        fields = taken.setdefault(var, {})
        while fields is None:  # a plain variable holds that name already
            var = identifier(var + "_")
            fields = taken.setdefault(var, {})
        field = identifier(signal)
        while field in fields:
            field = identifier(field + "_")
        fields[field] = None
        return var, field
    var = identifier(column)
    while var in taken or var in RESERVED:
        var = identifier(var + "_")
    taken[var] = None
    return var, None


def write_mat(path: str | os.PathLike[str], *, time: np.ndarray, columns: Sequence[str],
              values: np.ndarray) -> Path:
    """Write ``time`` and the columns as ``.mat`` (see the module docstring).

    Parameters
    ----------
    path : path-like
        The file (written whole or not at all).
    time : ndarray, shape (n_rows,)
        Times, s.
    columns : sequence of str
        Column names (n_columns), ``vehicle.signal``.
    values : ndarray, shape (n_rows, n_columns)
        The values (float64, exact).

    Returns
    -------
    Path

    """
    from scipy.io import savemat

    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float).reshape(len(time), len(columns))
    taken: dict[str, dict[str, Any] | None] = {}
    content: dict[str, Any] = {"time": time.reshape(-1, 1)}
    places = []
    for j, column in enumerate(columns):
        var, field = _place(column, taken)
        places.append(var if field is None else f"{var}.{field}")
        if field is None:
            content[var] = values[:, j].reshape(-1, 1)
        else:
            content.setdefault(var, {})[field] = values[:, j].reshape(-1, 1)
    content["columns"] = np.array(list(columns), dtype=object).reshape(-1, 1)
    content["fields"] = np.array(places, dtype=object).reshape(-1, 1)
    path = Path(path)
    with atomic_path(path) as staging, open(staging, "wb") as handle:
        savemat(handle, content, oned_as="column", long_field_names=True,
                do_compression=False)
    return path


def read_mat(path: str | os.PathLike[str]) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Read a ``timeseries.mat`` back: time (n_rows,), the column names, values.

    Raises
    ------
    ResultFileError
        Not a MATLAB file of this form (no ``time``, ``columns`` or ``fields``).

    """
    from scipy.io import loadmat

    try:
        data = loadmat(path, simplify_cells=True)
    except (ValueError, OSError, TypeError) as exc:
        raise ResultFileError(f"{path}: not a MATLAB file ({exc})") from exc
    missing = [k for k in RESERVED if k not in data]
    if missing:
        raise ResultFileError(f"{path}: not a time series of cosim-formation: no "
                              f"{missing} (found {sorted(k for k in data if k[0] != '_')})")
    time = np.atleast_1d(np.asarray(data["time"], dtype=float)).reshape(-1)
    columns = [str(c) for c in np.atleast_1d(data["columns"]).tolist()]
    places = [str(c) for c in np.atleast_1d(data["fields"]).tolist()]
    values = np.empty((len(time), len(columns)))
    for j, place in enumerate(places):
        var, _, field = place.partition(".")
        try:
            column = data[var][field] if field else data[var]
        except (KeyError, TypeError, IndexError):
            raise ResultFileError(f"{path}: no variable {place!r} for column "
                                  f"{columns[j]!r}") from None
        values[:, j] = np.asarray(column, dtype=float).reshape(-1)
    return time, columns, values
