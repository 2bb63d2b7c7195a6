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
- ``mat``: a MATLAB file (``scipy.io.savemat``) with ``time`` and one struct per vehicle
  (``leader.x``), for MATLAB and Octave (:mod:`.mat`).

:func:`read_table` reads any of the three back.

Files are written whole or not at all (:mod:`cosim_formation.atomic`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import numpy as np

from cosim_formation.atomic import atomic_open
from cosim_formation.errors import CosimError, ResultFileError
from cosim_formation.policy import ExecutionPolicy

#: the formats of :func:`write_table` and their file suffixes
FORMATS = {"csv": ".csv", "npz": ".npz", "mat": ".mat"}
#: significant digits that round-trip float64
EXACT_DIGITS = 17


def write_csv(path: str | os.PathLike[str], *, time: np.ndarray, columns: Sequence[str],
              values: np.ndarray, digits: int = EXACT_DIGITS,
              execution: ExecutionPolicy | None = None) -> Path:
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
    execution : ExecutionPolicy, optional
        Its ``csv`` chooses the 17-digit formatter (default: the environment's policy).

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
        write_csv_rows(handle, table, header=header, digits=digits, execution=execution)
    return path


def csv_header(names: Sequence[str]) -> str:
    """The CSV header line of ``names`` (no newline), as the recorder's CSV writes it.

    A name holding ``,`` or ``"`` is double-quoted, its ``"`` doubled (RFC 4180).
    """
    return ",".join('"' + n.replace('"', '""') + '"' if ("," in n or '"' in n) else n
                    for n in names)


def write_csv_rows(handle: IO[str], table: np.ndarray, *, header: str,
                   digits: int = EXACT_DIGITS,
                   execution: ExecutionPolicy | None = None) -> None:
    """Write ``header`` and the rows of ``table`` (n_rows, n_columns) to a text file.

    Every number as ``'%.<digits>g'`` (``numpy.savetxt``'s text); at 17 digits through the
    C formatter of :mod:`.csv17` when ``execution`` (default: the environment's policy)
    asks for it and it is available (the same bytes).
    """
    from cosim_formation.results.csv17 import csv17_chunks

    chunks = csv17_chunks(table, execution=execution) if digits == EXACT_DIGITS else None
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
                values: np.ndarray, format: str = "csv", digits: int = EXACT_DIGITS,
                execution: ExecutionPolicy | None = None) -> Path:
    """Write a time series in ``format`` (``"csv"``, ``"npz"``, ``"mat"``; module docstring).

    ``execution``: the policy whose ``csv`` chooses the 17-digit CSV formatter (default:
    the environment's).
    """
    if format == "csv":
        return write_csv(path, time=time, columns=columns, values=values, digits=digits,
                         execution=execution)
    if format == "npz":
        return write_npz(path, time=time, columns=columns, values=values)
    if format == "mat":
        from cosim_formation.results.mat import write_mat

        return write_mat(path, time=time, columns=columns, values=values)
    raise CosimError(f"results: format must be one of {sorted(FORMATS)}, got {format!r}")


def read_table(path: str | os.PathLike[str]) -> tuple[np.ndarray, list[str], np.ndarray]:
    """Read a time series of any format :func:`write_table` writes, by its suffix.

    Returns
    -------
    time : ndarray, shape (n_rows,)
        s.
    columns : list of str
        The column names (n_columns), without ``time``.
    values : ndarray, shape (n_rows, n_columns)

    Raises
    ------
    ResultFileError
        A missing file, or a file not of its suffix's form (naming the file); every suffix
        but ``.mat`` and ``.npz`` is read as CSV.

    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(f"no result file {str(path)!r}")
    suffix = path.suffix.lower()
    if suffix == ".mat":
        from cosim_formation.results.mat import read_mat

        return read_mat(path)
    if suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as data:
                return (np.asarray(data["time"], dtype=float),
                        [str(c) for c in data["columns"].tolist()],
                        np.asarray(data["values"], dtype=float))
        except (OSError, ValueError, KeyError) as exc:
            raise ResultFileError(f"{path}: not a time series .npz of cosim-formation "
                                  f"(time, values, columns): {exc}") from exc
    return _read_csv(path)  # any other suffix is read as CSV


def _read_csv(path: Path) -> tuple[np.ndarray, list[str], np.ndarray]:
    """A CSV time series: a header ``time,...``, then rows of numbers, times not decreasing.

    The header is read as CSV (a quoted name may hold a comma); a problem is named with its
    line.
    """
    import csv

    try:
        with path.open(newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle, skipinitialspace=True))
    except UnicodeDecodeError as exc:
        raise ResultFileError(f"{path}: not a UTF-8 text file ({exc.reason} at byte "
                              f"{exc.start}; a time series is .csv, .npz or .mat)") from exc
    except csv.Error as exc:
        raise ResultFileError(f"{path}: not a CSV file: {exc}") from exc
    if not rows:
        raise ResultFileError(f"{path}: empty file; expected a header starting with 'time'")
    header = [name.strip() for name in rows[0]]
    if header[0] != "time":
        raise ResultFileError(f"{path}, line 1: the first column must be 'time', "
                              f"found {header[0]!r}")
    try:
        data = np.array(rows[1:], dtype=float).reshape(len(rows) - 1, len(header))
    except ValueError as exc:
        _bad_row(path, rows, len(header))
        raise ResultFileError(f"{path}: not a table of numbers: {exc}") from exc
    if np.any(np.diff(data[:, 0]) < 0):
        bad = int(np.argmax(np.diff(data[:, 0]) < 0)) + 3
        raise ResultFileError(f"{path}, line {bad}: time decreases")
    return data[:, 0].copy(), header[1:], data[:, 1:].copy()


def _bad_row(path: Path, rows: list[list[str]], width: int) -> None:
    """Raise ResultFileError naming the first row that is not ``width`` numbers."""
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != width:
            raise ResultFileError(f"{path}, line {line}: {len(row)} values for "
                                  f"{width} columns")
        try:
            [float(v) for v in row]
        except ValueError:
            raise ResultFileError(f"{path}, line {line}: a value is not a number: "
                                  f"{row}") from None
