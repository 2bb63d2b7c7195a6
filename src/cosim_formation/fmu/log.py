"""Where an FMU's own log messages go: stderr or a file, never stdout.

Every :class:`~cosim_formation.fmu.slave.Slave` hands its log callback to one
:class:`FMULog`. The log keeps the last :data:`KEEP` messages of every status (they are
quoted in the error of a failing FMI call) and writes those at or above its level to its
stream. The command line chooses the level (``--log-level``) and the stream
(``--log-file``) with :func:`configure`; the library default is ``warning`` on stderr.

Levels: ``off`` (write nothing), ``error``, ``warning``, ``info`` (every message; the FMU's
debug logging is switched on).
"""

from __future__ import annotations

import sys
from collections import deque
from typing import TextIO

#: the messages kept for error reports
KEEP = 5
#: log level name -> lowest FMI status written (None: nothing)
LEVELS: dict[str, int | None] = {"off": None, "error": 3, "warning": 1, "info": 0}
#: the FMI statuses' names, by value
STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")


class FMULog:
    """A sink for the messages of the FMU instances of one run.

    Parameters
    ----------
    level : {"off", "error", "warning", "info"}
        Lowest severity written to ``stream``.
    stream : text file, optional
        Where to write (default: ``sys.stderr`` at the time of writing).

    """

    def __init__(self, *, level: str = "warning", stream: TextIO | None = None) -> None:
        if level not in LEVELS:
            raise ValueError(f"log level {level!r}; expected one of {list(LEVELS)}")
        self.level = level
        self.stream = stream
        self.recent: deque[str] = deque(maxlen=KEEP)

    @property
    def debug(self) -> bool:
        """True when the FMU should switch its debug logging on."""
        return self.level == "info"

    def message(self, instance: str, status: int, category: str, text: str) -> None:
        """Receive one message from the FMU ``instance``."""
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        line = f"[{instance}] {label}: {text}" + (f" ({category})" if category else "")
        self.recent.append(line)
        lowest = LEVELS[self.level]
        if lowest is not None and status >= lowest:
            stream = self.stream if self.stream is not None else sys.stderr
            print(line, file=stream, flush=True)

    def tail(self) -> str:
        """The last messages, for an error report ("" when there were none)."""
        if not self.recent:
            return ""
        return "; the FMU's last log messages: " + " | ".join(self.recent)


_default = FMULog()


def default_log() -> FMULog:
    """The log that new slaves use unless given one."""
    return _default


def configure(*, level: str = "warning", stream: TextIO | None = None) -> FMULog:
    """Set the default log's level and stream (the command line's ``--log-level``)."""
    global _default
    _default = FMULog(level=level, stream=stream)
    return _default
