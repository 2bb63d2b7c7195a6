"""Small C helpers of the package, compiled at first use and kept in the cache folder.

:func:`load` compiles a C source of the package with the C compiler (``$CC``, else
``gcc``, else ``cc``) into ``<cache folder>/native/`` (see :mod:`cosim_formation.cachedir`;
a temporary folder when the cache is off), named after the source and the SHA-256 of its
text and the platform (a changed source is compiled again), and loads it with ctypes. It
returns None when that is not possible (no compiler, Windows, a failed build): every caller
keeps a plain Python path for that case.

The flags (:data:`FLAGS`) keep IEEE arithmetic as written: ``-ffp-contract=off`` stops the
compiler from fusing a multiply and an add (GCC does by default outside ISO mode on
processors with FMA, clang within expressions), so a helper gives the same bits on every
machine. The flags are part of the cache key.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from cosim_formation.cachedir import cache_dir

#: compiler flags of every helper
FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")
_lock = threading.Lock()
_loaded: dict[str, ctypes.CDLL | None] = {}


def _compile(source: Path, target: Path) -> bool:
    compiler = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return False
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        done = subprocess.run([compiler, *FLAGS, "-o", tmp, str(source)],
                              capture_output=True, timeout=120, check=False)
        if done.returncode != 0:
            return False
        os.replace(tmp, target)
        return True
    except (OSError, subprocess.SubprocessError):
        return False
    finally:
        Path(tmp).unlink(missing_ok=True)


def load(source: Path) -> ctypes.CDLL | None:
    """The compiled library of the C file ``source`` (compiled once), or None.

    Parameters
    ----------
    source : Path
        A self-contained C file (no headers beyond the C library's).

    Returns
    -------
    ctypes.CDLL or None
        None when it cannot be compiled or loaded here.

    """
    key = str(source)
    with _lock:
        if key in _loaded:
            return _loaded[key]
        lib = None
        if sys.platform != "win32":
            text = source.read_bytes()
            tag = hashlib.sha256(text + " ".join(FLAGS).encode() + platform.machine().encode()
                                 + sys.platform.encode()).hexdigest()[:16]
            folder = cache_dir()
            base = Path(tempfile.mkdtemp(prefix="cosim-native-")) if folder is None \
                else folder / "native"
            target = base / f"{source.stem}-{tag}.so"
            try:  # an unwritable cache folder only costs the plain path
                lib = ctypes.CDLL(str(target)) if target.is_file() or _compile(source, target) \
                    else None
            except OSError:
                lib = None
        _loaded[key] = lib
        return lib
