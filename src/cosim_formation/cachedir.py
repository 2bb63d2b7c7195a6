"""The user's cache folder of cosim-formation (designs, compiled libraries, block FMUs).

``$COSIM_FORMATION_CACHE_DIR`` when set (``off``: no cache), else
``$XDG_CACHE_HOME/cosim-formation``, else ``~/.cache/cosim-formation``.
"""

from __future__ import annotations

import os
from pathlib import Path

#: the environment variable naming the cache folder ("off": no cache)
ENV = "COSIM_FORMATION_CACHE_DIR"


def cache_dir() -> Path | None:
    """The cache folder (see the module docstring), or None when the cache is off."""
    chosen = os.environ.get(ENV)
    if chosen is not None:
        return None if chosen.strip().lower() in ("off", "0", "") else Path(chosen)
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg) if xdg else Path.home() / ".cache"
    return base / "cosim-formation"
