"""Memory and disk a run will need, checked before it starts.

A run keeps every recorded row in memory (8 bytes per recorded column, all the signals
the summary needs) and writes timeseries.csv (at most 25 bytes per number: 17 significant
digits, sign, point, exponent and separator). :func:`check_resources` refuses a run whose
estimate exceeds half the available memory (``MemAvailable`` of ``/proc/meminfo``, else
the free physical pages) or the free disk space of the output's file system, naming the
``record_every`` (or a shorter ``record`` list) that would fit.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import kinds
from cosim_formation.scenario.loader import LoadedScenario

#: share of the available memory a run's recording may take
MEMORY_SHARE = 0.5
#: bytes of one number in timeseries.csv, at most
CSV_BYTES = 25


@dataclass(frozen=True)
class Estimate:
    """What a run will record.

    Attributes
    ----------
    rows : int
        Recorded rows.
    memory_columns : int
        Columns kept in memory (every vehicle signal).
    memory_bytes, disk_bytes : int
        The recording in memory and timeseries.csv on disk (time and the ``record``
        columns), bytes.

    """

    rows: int
    memory_columns: int
    memory_bytes: int
    disk_bytes: int


def estimate(loaded: LoadedScenario) -> Estimate:
    """Rows x columns of a run, in memory and in timeseries.csv."""
    sc = loaded.scenario
    rows = sc.steps // sc.simulation.record_every + 1
    memory_columns = sum(len(kinds.signal_names(sc, v)) for v in sc.vehicles)
    record = sc.simulation.record
    csv_columns = 1 + (memory_columns if record is None else len(set(record)))
    return Estimate(rows=rows, memory_columns=memory_columns,
                    memory_bytes=8 * rows * memory_columns,
                    disk_bytes=CSV_BYTES * rows * csv_columns)


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation, or None when unknown."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def free_disk(path: Path) -> int | None:
    """Free bytes on the file system of ``path`` (or its nearest existing parent)."""
    folder = Path(os.path.abspath(path))
    while not folder.exists():
        folder = folder.parent
    try:
        return shutil.disk_usage(folder).free
    except OSError:
        return None


def check_resources(loaded: LoadedScenario, out: Path | None, *,
                    memory: int | None = None, disk: int | None = None) -> None:
    """Refuse a run whose recording would not fit.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    out : Path or None
        Where timeseries.csv goes (None: not written).
    memory, disk : int, optional
        Bytes available (measured when omitted).

    Raises
    ------
    ScenarioError
        Naming the estimate, what is available and the ``record_every`` that fits.

    """
    need = estimate(loaded)
    memory = available_memory() if memory is None else memory
    problems = []
    if memory is not None and need.memory_bytes > MEMORY_SHARE * memory:
        problems.append(_refusal(loaded, need, "memory", need.memory_bytes,
                                 int(MEMORY_SHARE * memory)))
    if out is not None:
        disk = free_disk(out) if disk is None else disk
        if disk is not None and need.disk_bytes > disk:
            problems.append(_refusal(loaded, need, f"disk at {out}", need.disk_bytes, disk))
    if problems:
        raise ScenarioError(f"{loaded.path}: " + "; ".join(problems))


def _refusal(loaded: LoadedScenario, need: Estimate, what: str, bytes_needed: int,
             bytes_free: int) -> str:
    sim = loaded.scenario.simulation
    factor = bytes_needed / max(bytes_free, 1)
    every = max(sim.record_every + 1, math.ceil(sim.record_every * factor * 1.05))
    return (f"simulation.record_every: the run records {need.rows} rows of "
            f"{need.memory_columns} signals ({_size(bytes_needed)}), more than the "
            f"{_size(bytes_free)} of {what} it may use (allowed: record_every >= {every}, "
            "or a shorter simulation.record list for the file)")


def _size(n: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB"):
        if n < 1024 or unit == "TB":
            return f"{n:.3g} {unit}"
        n /= 1024
    return f"{n:.3g} TB"
