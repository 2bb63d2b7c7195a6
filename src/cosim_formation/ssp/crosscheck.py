"""Results in the FMI cross-check form, and their comparison within a tolerance band.

The form of the FMI cross-check and of the Reference-FMUs' ``*_out.csv``: a CSV file whose
header names the columns (optionally in double quotes), whose first column is ``time``
(s) and whose other columns hold one variable each. The master's recorder writes this form
(:meth:`cosim_formation.master.Result.write_csv`, columns ``block.port[i]``); fmpy and ECOS
write it too, with their own column names, which ``columns`` maps onto each other.

:func:`compare_results` checks a result against a reference: at every time of the result
(the reference interpolated linearly in time onto it), ``|y - y_ref| <= atol + rtol |y_ref|``
for every compared column; the answer names the worst column, its time and its error.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from cosim_formation.errors import ResultFileError


@dataclass(frozen=True)
class ResultTable:
    """A result in the cross-check form.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Times of the rows, s, non-decreasing.
    names : tuple of str
        Column names, without ``time``.
    values : ndarray, shape (n, len(names))
        The values.

    """

    time: np.ndarray
    names: tuple[str, ...]
    values: np.ndarray

    def column(self, name: str) -> np.ndarray:
        """One column by name, shape (n,)."""
        try:
            return self.values[:, self.names.index(name)]
        except ValueError:
            raise ResultFileError(f"no column {name!r} (columns: {list(self.names)})") from None


def read_result_csv(path: str | os.PathLike[str]) -> ResultTable:
    """Read a result CSV in the cross-check form (or a run's ``.npz`` or ``.mat``).

    :func:`cosim_formation.results.read_table` reads it, as it reads every file
    ``run --results csv|npz|mat`` writes.

    Raises
    ------
    ResultFileError
        No header, a first column that is not ``time``, a row of another length, a value
        that is not a number, or times that decrease; the message names the file and line.

    """
    from cosim_formation.results import read_table

    time, names, values = read_table(path)
    return ResultTable(time=time, names=tuple(names), values=values)


@dataclass(frozen=True)
class Comparison:
    """The answer of :func:`compare_results`.

    Attributes
    ----------
    passed : bool
        Every compared value is inside the band.
    max_error : dict of str to float
        Largest absolute difference per compared column (result's name).
    worst : str
        The column whose value comes closest to the band's edge or goes furthest past it.
    worst_time : float
        Time of that value, s.
    n_points : int
        Rows compared.

    """

    passed: bool
    max_error: dict[str, float]
    worst: str
    worst_time: float
    n_points: int

    def __str__(self) -> str:
        verdict = "within" if self.passed else "OUTSIDE"
        return (f"{len(self.max_error)} columns, {self.n_points} points: {verdict} the band; "
                f"worst {self.worst} at t = {self.worst_time:.10g} s, error "
                f"{self.max_error[self.worst]:.3g}")


def compare_results(
    result: ResultTable,
    reference: ResultTable,
    *,
    rtol: float = 0.0,
    atol: float = 1e-9,
    columns: Mapping[str, str] | Sequence[str] | None = None,
) -> Comparison:
    """Compare ``result`` with ``reference`` within the band ``atol + rtol |y_ref|``.

    Parameters
    ----------
    result, reference : ResultTable
        The two results.
    rtol, atol : float
        Relative and absolute width of the band (>= 0).
    columns : mapping or sequence of str, optional
        Result column -> reference column (a sequence: the same names in both); by
        default every column the two have in common.

    Raises
    ------
    ResultFileError
        No column to compare, a named column missing, or result times outside the
        reference's time span.

    """
    if not (rtol >= 0 and atol >= 0):
        raise ResultFileError(f"the band needs rtol, atol >= 0, got {rtol!r}, {atol!r}")
    if columns is None:
        pairs = {n: n for n in result.names if n in reference.names}
    elif isinstance(columns, Mapping):
        pairs = dict(columns)
    else:
        pairs = {n: n for n in columns}
    if not pairs:
        raise ResultFileError(f"no column to compare: result has {list(result.names)}, "
                              f"reference has {list(reference.names)}")
    span = 1e-9 * max(1.0, float(np.abs(reference.time).max(initial=0.0)))
    if (result.time.size == 0 or result.time[0] < reference.time[0] - span
            or result.time[-1] > reference.time[-1] + span):
        raise ResultFileError("the result's times are outside the reference's time span "
                              f"[{reference.time[0]}, {reference.time[-1]}] s")
    max_error: dict[str, float] = {}
    worst, worst_time, worst_excess = "", math.nan, -math.inf
    for name, ref_name in pairs.items():
        y = result.column(name)
        y_ref = np.interp(result.time, reference.time, reference.column(ref_name))
        error = np.abs(y - y_ref)
        error[np.isnan(y) != np.isnan(y_ref)] = np.inf
        error[np.isnan(y) & np.isnan(y_ref)] = 0.0
        excess = error - (atol + rtol * np.abs(y_ref))
        k = int(np.argmax(excess))
        max_error[name] = float(error.max())
        if excess[k] > worst_excess:
            worst, worst_time, worst_excess = name, float(result.time[k]), float(excess[k])
    return Comparison(passed=worst_excess <= 0.0, max_error=max_error, worst=worst,
                      worst_time=worst_time, n_points=int(result.time.size))
