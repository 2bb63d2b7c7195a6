"""Record chosen signals in memory during a run and write them as CSV.

The :class:`Recorder` samples the master's signal buffer after the output phase of every
``every``-th step, so a row holds every recorded signal at the same communication point
t_k = t0 + k*h. Rows go into preallocated chunks (grown a chunk at a time); a run that fails
keeps every row taken before the failure.

CSV convention (:meth:`Result.write_csv`): the first column is ``time`` (s), then one column
per element, named ``block.port`` for a scalar port, ``block.port[i]`` for the elements of a
1-D port and ``block.port[i,j]`` (C order) for higher dimensions; a header name holding a
comma or a quote is double-quoted (a ``"`` doubled), as RFC 4180 says, so a CSV reader
gives one name per column. Numbers are written with
17 significant digits, so a file read back gives the same float64 values. Ports of other
dtypes are recorded too, each in its own array, and written in the order the signals were
asked for: float32 with 9 significant digits, integers exactly, booleans as 0/1, strings
double-quoted (a ``"`` doubled, as CSV does), binaries as hexadecimal digits. A file is
written whole or not at all (a temporary file in the same folder, then :func:`os.replace`).
"""

from __future__ import annotations

import ctypes
import itertools
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import numpy as np

from cosim_formation.atomic import atomic_open
from cosim_formation.errors import DiagramError
from cosim_formation.master.observers import Observer
from cosim_formation.results import csv_header

#: rows per chunk when the number of rows is not known in advance
CHUNK_ROWS = 4096
#: more runs of adjacent recorded signals than this: a row is copied with one np.take
GATHER_RUNS = 2


def column_names(endpoint: str, shape: tuple[int, ...]) -> list[str]:
    """Column names of one port: ``name``, ``name[i]`` or ``name[i,j]`` in C order."""
    if shape == ():
        return [endpoint]
    return [
        f"{endpoint}[{','.join(map(str, idx))}]"
        for idx in itertools.product(*(range(n) for n in shape))
    ]


@dataclass(frozen=True)
class Result:
    """Recorded signals of one run.

    Attributes
    ----------
    time : ndarray, shape (n_rows,)
        Communication points of the rows, s.
    columns : tuple of str
        Column names (see the module docstring), one per column of ``values``.
    values : ndarray, shape (n_rows, n_columns)
        The recorded values, float64.
    ports : dict of str to tuple
        For each recorded ``block.port``: (first column, port shape).
    complete : bool
        False when the run stopped early (the rows end at the last step before the failure).
    typed : dict of str to ndarray
        Each recorded port of another dtype than float64: its samples, shape
        ``(n_rows,) + port.shape``, in that dtype (``object`` for str and bytes).
    order : tuple of str
        Every recorded port in the order asked for (float64 and typed), for the CSV.
    ended : str or None
        Who ended the run early, when and why, when a block did (the run is complete).
    end_time : float or None
        The communication point at which a block ended the run, s.

    """

    time: np.ndarray
    columns: tuple[str, ...]
    values: np.ndarray
    ports: dict[str, tuple[int, tuple[int, ...]]]
    complete: bool = True
    typed: dict[str, np.ndarray] = field(default_factory=dict)
    order: tuple[str, ...] = ()
    ended: str | None = None
    end_time: float | None = None

    def __len__(self) -> int:
        return self.time.shape[0]

    def __getitem__(self, name: str) -> np.ndarray:
        """One port's samples, shape ``(n_rows,) + port.shape``, or one column by name."""
        if name == "time":
            return self.time
        if name in self.typed:
            return self.typed[name]
        if name in self.ports:
            first, shape = self.ports[name]
            size = int(np.prod(shape, dtype=int))
            return self.values[:, first:first + size].reshape((len(self), *shape))
        if name in self.columns:
            return self.values[:, self.columns.index(name)]
        raise KeyError(f"no recorded signal {name!r} (recorded: {list(self.ports)})")

    def write_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write ``time`` and every column to ``path`` (whole or not at all).

        Returns
        -------
        Path
            The file written.

        """
        path = Path(path)
        with atomic_open(path, "w", newline="") as handle:
            self.write_csv_to(handle)
        return path

    def write_csv_to(self, handle: IO[str]) -> None:
        """Write the CSV (see the module docstring) to an open text file."""
        if not self.typed:
            header = csv_header(("time", *self.columns))
            table = np.column_stack([self.time, self.values]) if len(self) else np.empty(
                (0, 1 + len(self.columns)))
            np.savetxt(handle, table, delimiter=",", header=header, comments="", fmt="%.17g")
            return
        names, cells = ["time"], [[f"{t:.17g}" for t in self.time.tolist()]]
        for port in self.order:
            samples = self[port]
            names += column_names(port, samples.shape[1:])
            cell = format_cell if port in self.typed else "{:.17g}".format
            flat = samples.reshape(len(self), int(np.prod(samples.shape[1:], dtype=int)))
            cells += [[cell(v) for v in flat[:, j]] for j in range(flat.shape[1])]
        handle.write(csv_header(names) + "\n")
        for row in zip(*cells, strict=True):
            handle.write(",".join(row) + "\n")


def format_cell(value: object) -> str:
    """One CSV cell of a typed signal (see the module docstring)."""
    if isinstance(value, bytes):
        return value.hex()
    if isinstance(value, str):
        return '"' + value.replace('"', '""') + '"'
    if isinstance(value, np.bool_ | bool):
        return "1" if value else "0"
    if isinstance(value, np.floating):
        return f"{float(value):.9g}"
    return str(value)


class Recorder(Observer):
    """Keeps chosen output signals of a run in memory; an observer of the master.

    The master attaches it to its buffer (:meth:`attach`) and calls :meth:`step` every
    ``every``-th step (never when it records nothing).

    Parameters
    ----------
    signals : sequence of str, optional
        ``"block.port"`` names of outputs, or of inputs (recorded as their source); all
        outputs of the diagram when omitted.
    every : int
        Decimation: record the steps k with ``k % every == 0`` (1: every step).

    """

    def __init__(self, signals: Sequence[str] | None = None, *, every: int = 1) -> None:
        if isinstance(every, bool) or not isinstance(every, int) or every < 1:
            raise DiagramError(f"recorder: every must be a whole number >= 1, got {every!r}")
        self.signals = None if signals is None else tuple(signals)
        self.every = every
        self._buffer = np.empty(0)
        self._index = np.empty(0, dtype=np.intp)
        self._chunks: list[np.ndarray] = []
        self._rows = 0
        self._columns: tuple[str, ...] = ()
        self._ports: dict[str, tuple[int, tuple[int, ...]]] = {}
        self._t0 = 0.0
        self._h = 0.0
        self._rows_in_chunk = 0
        self._order: tuple[str, ...] = ()
        self._typed: list[tuple[str, np.ndarray]] = []
        self._typed_rows: list[list[np.ndarray]] = []

    def attach(
        self,
        buffer: np.ndarray,
        slots: dict[str, tuple[int, tuple[int, ...]]],
        *,
        t0: float,
        h: float,
        expected_rows: int | None = None,
        default: Sequence[str] | None = None,
        typed: Mapping[str, np.ndarray] | None = None,
    ) -> None:
        """Bind to the master's signal buffer before a run.

        Parameters
        ----------
        buffer : ndarray, shape (n,)
            The master's flat signal buffer.
        slots : dict of str to (int, tuple)
            For each ``block.port`` that can be recorded: (offset in ``buffer``, shape).
        t0, h : float
            Start time and base step, s.
        expected_rows : int, optional
            Rows the run will produce; the first chunk is allocated to that size.
        default : sequence of str, optional
            What to record when no signals were chosen (all of ``slots`` if omitted).
        typed : mapping of str to ndarray, optional
            The ports of other dtypes than float64 that can be recorded, by ``block.port``.

        """
        typed = dict(typed or {})
        if self.signals is not None:
            names = list(self.signals)
        else:
            names = list(slots) if default is None else list(default)
        unknown = [n for n in names if n not in slots and n not in typed]
        if unknown:
            raise DiagramError(
                f"recorder: unknown signals {unknown} (known: {sorted([*slots, *typed])})"
            )
        self._order = tuple(names)
        self._typed = [(n, typed[n]) for n in names if n in typed]
        self._typed_rows = [[] for _ in self._typed]
        names = [n for n in names if n not in typed]
        index: list[int] = []
        columns: list[str] = []
        ports: dict[str, tuple[int, tuple[int, ...]]] = {}
        for name in names:
            offset, shape = slots[name]
            ports[name] = (len(columns), shape)
            size = int(np.prod(shape, dtype=int))
            index.extend(range(offset, offset + size))
            columns.extend(column_names(name, shape))
        self._buffer = buffer
        self._index = np.asarray(index, dtype=np.intp)
        self._columns = tuple(columns)
        self._ports = ports
        self._t0, self._h = float(t0), float(h)
        self._rows = 0
        self._runs = _copy_runs(buffer, self._index)
        # a few runs of adjacent signals: one memmove each; many: one gather (np.take)
        self._gather = len(self._runs) > GATHER_RUNS
        self._new_chunk(max(1, expected_rows or CHUNK_ROWS))
        self.__dict__.pop("sample", None)
        if self._typed:
            self.sample = self._sample_typed  # type: ignore[method-assign]
        self.step = self.sample  # type: ignore[method-assign]  # the observer hook, direct

    def _sample_typed(self, k: int = 0, t: float = 0.0) -> None:
        """:meth:`sample` when typed ports are recorded: also copy each of them."""
        Recorder.sample(self)
        for rows, (_, array) in zip(self._typed_rows, self._typed, strict=True):
            rows.append(array.copy())

    @property
    def period(self) -> int:  # type: ignore[override]
        """Steps between two rows; 0 when nothing is recorded."""
        return self.every if self.signals is None or self.signals else 0

    def _new_chunk(self, rows: int) -> None:
        chunk = np.empty((rows, self._index.size))
        if not self._rows:
            self._chunks = []
        self._chunks.append(chunk)
        self._chunk = chunk
        self._capacity = rows
        self._rows_in_chunk = 0
        self._row_bytes = 8 * self._index.size
        self._next_row = chunk.__array_interface__["data"][0]

    def sample(self, k: int = 0, t: float = 0.0) -> None:
        """Append one row: the recorded signals as they are now in the buffer.

        The observer hook :meth:`step` is this method; ``k`` and ``t`` are not used (a
        row's time follows from its index).
        """
        if self._rows_in_chunk == self._capacity:
            self._new_chunk(CHUNK_ROWS)
        if self._gather:
            np.take(self._buffer, self._index, out=self._chunk[self._rows_in_chunk],
                    mode="clip")
        else:
            row = self._next_row
            for src, dst, size in self._runs:
                _memmove(row + dst, src, size)
            self._next_row = row + self._row_bytes
        self._rows_in_chunk += 1
        self._rows += 1

    step = sample  # the observer hook; attach() binds it to the instance's sample

    # --- the compiled loop writes rows itself (cosim_formation.loop) ---------
    @property
    def index(self) -> np.ndarray:
        """Buffer index of each recorded column, shape (n_columns,)."""
        return self._index

    @property
    def records_typed(self) -> bool:
        """True when ports of other dtypes than float64 are recorded."""
        return bool(self._typed)

    def reserve(self) -> tuple[int, int]:
        """Room for rows written from outside: (address of the next row, rows free).

        A new chunk is taken when the current one is full. Rows written there count once
        :meth:`advance` is told how many.
        """
        if self._rows_in_chunk == self._capacity:
            self._new_chunk(CHUNK_ROWS)
        address = self._chunk.__array_interface__["data"][0]
        return address + self._rows_in_chunk * self._row_bytes, \
            self._capacity - self._rows_in_chunk

    def advance(self, rows: int) -> None:
        """Count ``rows`` rows written at the address :meth:`reserve` gave."""
        self._rows_in_chunk += rows
        self._rows += rows
        self._next_row += rows * self._row_bytes

    def result(self, *, complete: bool = True, ended: str | None = None,
               end_time: float | None = None) -> Result:
        """Return the rows recorded so far as a :class:`Result`."""
        if self._chunks:
            last = self._chunks[-1][: self._rows_in_chunk]
            # one chunk: its rows as they are (a later run writes into new chunks)
            values = last if len(self._chunks) == 1 else np.concatenate(
                [*self._chunks[:-1], last], axis=0)
        else:
            values = np.empty((0, len(self._columns)))
        steps = np.arange(self._rows, dtype=float) * self.every
        time = self._t0 + steps * self._h
        typed = {name: np.stack(rows) if rows
                 else np.empty((0, *array.shape), dtype=array.dtype)
                 for rows, (name, array) in zip(self._typed_rows, self._typed, strict=True)}
        return Result(time=time, columns=self._columns, values=values,
                      ports=dict(self._ports), complete=complete, typed=typed,
                      order=self._order or tuple(self._ports), ended=ended,
                      end_time=end_time)


_memmove = ctypes.memmove


def _copy_runs(buffer: np.ndarray, index: np.ndarray) -> list[tuple[int, int, int]]:
    """(source address, byte offset in the row, bytes) for each run of adjacent indices."""
    base = buffer.__array_interface__["data"][0]
    starts = np.flatnonzero(np.diff(index, prepend=-2) != 1)  # the columns that begin a run
    sizes = np.diff(starts, append=index.size)
    return [(base + 8 * int(index[column]), 8 * int(column), 8 * int(n))
            for column, n in zip(starts, sizes, strict=True)]
