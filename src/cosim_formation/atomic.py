"""Files written whole or not at all.

A file is written to a temporary name in its target's folder and moved into place with
:func:`os.replace` only once it is complete, so a reader never sees half of it and a
failure leaves the previous file (if any) as it was. The file gets the permissions a
plain ``open(path, "w")`` would give (0666 less the umask), not the 0600 of a temporary
file.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any


def _default_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it to ``path`` when the block succeeds.

    Parameters
    ----------
    path : str or PathLike
        The file to write; its folder is created if missing.

    Yields
    ------
    Path
        Where to write the content. It is removed if the block raises.

    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part",
                                    dir=target.parent)
    os.close(handle)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, _default_mode())
        os.replace(temporary, target)
    finally:
        temporary.unlink(missing_ok=True)


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any
                ) -> Iterator[IO]:
    """Open a file for writing that appears at ``path`` only when closed without error.

    Parameters
    ----------
    path : str or PathLike
        The file to write.
    mode : str
        ``"w"`` (text) or ``"wb"`` (bytes).
    **kwargs
        Passed to :func:`open` (``encoding``, ``newline``).

    """
    with atomic_path(path) as temporary, open(temporary, mode, **kwargs) as stream:
        yield stream


def write_text_atomically(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all; return the path."""
    with atomic_open(path, "w", encoding="utf-8") as stream:
        stream.write(text)
    return Path(path)
