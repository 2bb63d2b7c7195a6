"""FMU archives extracted once per process and shared by the blocks that use them.

A formation of N vehicles flying the same plant FMU, or a campaign flying hundreds of runs
in one worker, needs that archive's files once, not once per block: :func:`acquire` hands
out one extracted folder per archive content (path, size and modification time), kept
until the process exits (then deleted).

Sharing a folder means sharing its loaded library (the dynamic loader opens one file once),
so an FMU whose model description sets ``canBeInstantiatedOnlyOncePerProcess`` gets a
folder of its own at every :func:`acquire`, deleted by its release, as before.
"""

from __future__ import annotations

import atexit
import os
import shutil
import threading
from collections.abc import Callable
from pathlib import Path

import fmpy

_lock = threading.Lock()
#: (resolved path, size, mtime_ns) -> extracted folder
_shared: dict[tuple[str, int, int], str] = {}


def _key(path: Path) -> tuple[str, int, int]:
    stat = os.stat(path)
    return (str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns)


def acquire(path: str | os.PathLike[str], *, shareable: bool) -> tuple[str, Callable[[], None]]:
    """Return an extracted folder of the FMU ``path`` and the call that releases it.

    Parameters
    ----------
    path : path-like
        The ``.fmu`` file.
    shareable : bool
        False for an FMU that may be instantiated only once per process: it gets a
        private folder, deleted on release.

    Returns
    -------
    folder : str
        The extracted archive.
    release : callable
        Call once when done (deletes a private folder; a shared one lives until exit).

    """
    if not shareable:
        folder = fmpy.extract(str(path))
        return folder, lambda: shutil.rmtree(folder, ignore_errors=True)
    key = _key(Path(path))
    with _lock:
        folder = _shared.get(key)
        if folder is None or not os.path.isdir(folder):
            folder = fmpy.extract(str(path))
            _shared[key] = folder
    return folder, lambda: None  # shared folders are deleted at exit


@atexit.register
def clear() -> None:
    """Delete every shared folder (registered to run at exit)."""
    with _lock:
        folders = list(_shared.values())
        _shared.clear()
    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)
