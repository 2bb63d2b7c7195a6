"""FMU instances kept across the runs of one process, reset instead of instantiated again.

A campaign flies hundreds of runs of the same diagram in a worker. Inside
:func:`reused_instances` (or after :func:`keep_for_process`, on a campaign's Dask worker),
a Co-Simulation :class:`~cosim_formation.fmu.block.FMUBlock` that terminates without an
error parks its terminated instance here instead of freeing it; the next block of the same
FMU folder, FMI version, interface (and Model Exchange solver), instance name and log
takes it, calls ``fmi2Reset`` / ``fmi3Reset`` (the FMI state machine allows it from the
terminated state: every variable back to its start value) and initialises it as a new one
(a Model Exchange slave sets its integrator up again there). An FMU whose reset fails is
freed and instantiated again, as outside the scope; an FMU that may be instantiated only
once per process (it never shares its folder) is never parked, nor is an instance that
reported a discard, error or fatal status. The parked instances are freed when the
outermost scope ends, or at exit.

Saved per run: the instantiation (library symbol lookup, the FMU's allocation and
defaults); the library stays loaded either way (its extracted folder is shared).
"""

from __future__ import annotations

import atexit
import contextlib
import threading
from collections.abc import Hashable, Iterator
from typing import Any

_lock = threading.Lock()
_parked: dict[Hashable, list[Any]] = {}
_depth = 0
_process_wide = False


@contextlib.contextmanager
def reused_instances() -> Iterator[None]:
    """Within the block, terminated FMU instances are parked and reused (see above)."""
    global _depth
    with _lock:
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            done = _depth == 0 and not _process_wide
        if done:
            free_parked()


def keep_for_process() -> None:
    """Park and reuse instances for the rest of the process (a campaign's worker)."""
    global _process_wide
    _process_wide = True


def active() -> bool:
    """Tell whether instances are parked and reused now."""
    return _process_wide or _depth > 0


def park(key: Hashable, slave: Any) -> bool:
    """Keep a terminated instance for reuse; False when reuse is off (free it then)."""
    with _lock:
        if not (_process_wide or _depth > 0):
            return False
        _parked.setdefault(key, []).append(slave)
    return True


def take(key: Hashable) -> Any | None:
    """A parked instance for ``key`` (to reset), or None."""
    with _lock:
        waiting = _parked.get(key)
        return waiting.pop() if waiting else None


def parked() -> int:
    """Number of instances parked now."""
    with _lock:
        return sum(len(v) for v in _parked.values())


@atexit.register
def free_parked() -> None:
    """Free every parked instance."""
    with _lock:
        slaves = [s for waiting in _parked.values() for s in waiting]
        _parked.clear()
    for slave in slaves:
        with contextlib.suppress(Exception):  # freeing must not stop the others
            slave.free()
