"""The 17-digit CSV rows of a float64 table, formatted in C.

``numpy.savetxt(..., fmt="%.17g")`` formats each number with Python's ``%`` operator,
about 0.4 microseconds a number: for Table 1 (950,000 numbers) longer than the run's
stepping. :func:`csv17_text` writes the same characters, byte for byte, from a small C
formatter (``format17.c``, compiled at first use by :mod:`cosim_formation.native`) whose
digits come from exact integer arithmetic (see its header). It returns None when the
execution policy asks for numpy's (:mod:`cosim_formation.policy`: ``csv = "numpy"``), or
when the formatter cannot be compiled here (said once on stderr); the callers then keep
``numpy.savetxt``, the tested reference.
"""

from __future__ import annotations

import ctypes
import os
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import numpy as np

from cosim_formation import policy
from cosim_formation.errors import CompileError
from cosim_formation.native import library

#: bytes one number may take, its separator included ("-1.2345678901234567e-308,")
WIDTH = 25
#: numbers formatted per C call (bounds the text buffer to about 6 MB)
CHUNK = 1 << 18
#: threads formatting chunks at once (the formatter runs without the GIL)
THREADS = min(2, os.cpu_count() or 1)
_SOURCE = Path(__file__).with_name("format17.c")


def _load(execution: policy.ExecutionPolicy | None) -> tuple[ctypes.CDLL | None, str | None]:
    """The C formatter's library (None: numpy.savetxt writes) and why not, if it was asked."""
    chosen = policy.default_policy() if execution is None else execution
    if chosen.csv == "numpy":
        return None, None
    try:
        lib = library("format17", {_SOURCE.name: _SOURCE.read_text(encoding="utf-8")})
    except (CompileError, OSError) as exc:
        reason = f"the C CSV formatter is not used (numpy.savetxt writes): {exc}"
        policy.fallback(reason)
        return None, reason
    # the same library object each time: setting the types is cheap
    lib.cf_format_rows.restype = ctypes.c_long
    lib.cf_format_rows.argtypes = [ctypes.c_void_p, ctypes.c_long, ctypes.c_long,
                                   ctypes.c_void_p]
    return lib, None


def formatter(execution: policy.ExecutionPolicy | None = None) -> dict[str, str | None]:
    """Which formatter writes a 17-digit CSV under ``execution`` (default: the env's policy).

    Returns
    -------
    dict
        ``asked`` (the policy's ``csv``: ``"c"`` or ``"numpy"``), ``ran`` (the one that
        writes) and ``reason`` (why that is not the one asked for; None when it is).

    """
    chosen = policy.default_policy() if execution is None else execution
    lib, reason = _load(chosen)
    return {"asked": chosen.csv, "ran": "numpy" if lib is None else "c", "reason": reason}


def available(execution: policy.ExecutionPolicy | None = None) -> bool:
    """Tell whether the C formatter is used here (by ``execution``, default the env's)."""
    return _load(execution)[0] is not None


def csv17_chunks(table: np.ndarray, *, execution: policy.ExecutionPolicy | None = None
                 ) -> Iterator[str] | None:
    """The rows of ``table`` as CSV lines, as ``'%.17g'`` formats each number, in chunks.

    Parameters
    ----------
    table : ndarray, shape (n_rows, n_columns)
        The numbers (converted to C-contiguous float64).
    execution : ExecutionPolicy, optional
        Which formatter (default: the environment's policy).

    Returns
    -------
    iterator of str or None
        Pieces of text whose concatenation is every row, ``,``-separated, each ended by
        a newline; None when the C formatter is not available (see the module docstring).

    """
    lib = _load(execution)[0]
    if lib is None:
        return None
    data = np.ascontiguousarray(table, dtype=np.float64)
    if data.ndim != 2:
        raise ValueError(f"expected a 2-D table, got shape {data.shape}")
    return _chunks(lib, data)


def _chunks(lib: ctypes.CDLL, data: np.ndarray) -> Iterator[str]:
    """The chunks in order, formatted by up to :data:`THREADS` threads at a time.

    ctypes releases the GIL while the C formatter runs, so two chunks format at once on
    two CPUs; at most ``2 * THREADS`` chunks are held, whatever the table's size.
    """
    rows, cols = data.shape
    if rows == 0 or cols == 0:
        return
    step = max(1, CHUNK // cols)

    def format_rows(first: int) -> str:
        part = data[first:first + step]
        out = np.empty(part.shape[0] * cols * WIDTH, dtype=np.uint8)
        n = lib.cf_format_rows(part.ctypes.data, part.shape[0], cols, out.ctypes.data)
        return out[:n].tobytes().decode("ascii")

    firsts = range(0, rows, step)
    if THREADS < 2 or len(firsts) < 2:
        yield from map(format_rows, firsts)
        return
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        pending: deque[Future[str]] = deque()
        for first in firsts:
            pending.append(pool.submit(format_rows, first))
            if len(pending) >= 2 * THREADS:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
