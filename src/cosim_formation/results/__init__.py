"""Writing a run's time series: CSV at a chosen precision, or a binary ``.npz``.

- ``csv`` (the default): ``time`` then one column per signal, every number written by
  ``numpy.savetxt`` as ``'%.<digits>g'``; ``digits = 17`` (the default) round-trips
  float64 exactly, fewer digits only when asked (smaller files, not exact). At 17 digits
  the rows are formatted in C when a compiler is at hand (:mod:`.csv17`: the same bytes,
  several times faster; ``numpy.savetxt`` is the reference).
- ``npz``: one uncompressed NumPy archive (``numpy.savez``) with arrays ``time``
  (n_rows,), ``values`` (n_rows, n_columns) float64 and ``columns`` (n_columns,) str:
  exact, about 2.5 times smaller than the 17-digit CSV and written at disk speed, for
  large runs. Read it with ``numpy.load(path)`` (no pickle).

Files are written whole or not at all (:mod:`cosim_formation.atomic`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import numpy as np

from cosim_formation.atomic import atomic_open
from cosim_formation.errors import CosimError

#: the formats of :func:`write_table` and their file suffixes
FORMATS = {"csv": ".csv", "npz": ".npz"}
#: significant digits that round-trip float64
EXACT_DIGITS = 17


def write_csv(path: str | os.PathLike[str], *, time: np.ndarray, columns: Sequence[str],
              values: np.ndarray, digits: int = EXACT_DIGITS) -> Path:
    """Write ``time`` and the columns as CSV, ``digits`` significant digits per number.

    Parameters
    ----------
    path : path-like
        The file (written whole or not at all).
    time : ndarray, shape (n_rows,)
        Times, s.
    columns : sequence of str
        Column names (n_columns).
    values : ndarray, shape (n_rows, n_columns)
        The values.
    digits : int
        Significant digits, 1 to 17 (17: exact).

    Returns
    -------
    Path

    """
    check_digits(digits)
    time = np.asarray(time, dtype=float)
    table = np.column_stack([time, values]) if len(time) else np.empty((0, 1 + len(columns)))
    path = Path(path)
    header = csv_header(("time", *columns))
    with atomic_open(path, "w", newline="") as handle:
        write_csv_rows(handle, table, header=header, digits=digits)
    return path


def csv_header(names: Sequence[str]) -> str:
    """The CSV header line of ``names`` (no newline), as the recorder's CSV writes it.

    A name holding ``,`` or ``"`` is double-quoted, its ``"`` doubled (RFC 4180).
    """
    return ",".join('"' + n.replace('"', '""') + '"' if ("," in n or '"' in n) else n
                    for n in names)


def write_csv_rows(handle: IO[str], table: np.ndarray, *, header: str,
                   digits: int = EXACT_DIGITS) -> None:
    """Write ``header`` and the rows of ``table`` (n_rows, n_columns) to a text file.

    Every number as ``'%.<digits>g'`` (``numpy.savetxt``'s text); at 17 digits through the
    C formatter of :mod:`.csv17` when it is available (the same bytes).
    """
    from cosim_formation.results.csv17 import csv17_chunks

    chunks = csv17_chunks(table) if digits == EXACT_DIGITS else None
    if chunks is None:
        np.savetxt(handle, table, delimiter=",", header=header, comments="",
                   fmt=f"%.{digits}g")
        return
    handle.write(header + "\n")
    for text in chunks:
        handle.write(text)


def write_npz(path: str | os.PathLike[str], *, time: np.ndarray, columns: Sequence[str],
              values: np.ndarray) -> Path:
    """Write ``time``, ``values`` and ``columns`` as an uncompressed ``.npz`` (exact)."""
    path = Path(path)
    with atomic_open(path, "wb") as handle:
        np.savez(handle, time=np.asarray(time, dtype=float),
                 values=np.asarray(values, dtype=float).reshape(len(time), len(columns)),
                 columns=np.array(list(columns), dtype=str))
    return path


def check_digits(digits: object, *, what: str = "results: digits") -> int:
    """Return ``digits`` if it is a whole number 1..17, else raise CosimError naming ``what``."""
    if isinstance(digits, bool) or not isinstance(digits, int) or not 1 <= digits <= 17:
        raise CosimError(f"{what} must be a whole number from 1 to 17 "
                         f"(17 round-trips float64), got {digits!r}")
    return digits


def write_table(path: str | os.PathLike[str], *, time: np.ndarray, columns: Sequence[str],
                values: np.ndarray, format: str = "csv", digits: int = EXACT_DIGITS) -> Path:
    """Write a time series in ``format`` (``"csv"`` or ``"npz"``); see the module docstring."""
    if format == "csv":
        return write_csv(path, time=time, columns=columns, values=values, digits=digits)
    if format == "npz":
        return write_npz(path, time=time, columns=columns, values=values)
    raise CosimError(f"results: format must be one of {sorted(FORMATS)}, got {format!r}")
