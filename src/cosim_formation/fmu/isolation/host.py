"""An isolated FMU instance seen from this process: its host, its failure, in words.

:class:`Host` wraps the functions the proxy library exports besides the FMI ones
(``cosim_proxy_*``, see ``proxy.h``), through the ctypes library fmpy loaded: the time
limit of the next instance's calls, the host's process id, a measured round trip, and
what happened when the host went away, turned by :meth:`Host.failure` into the one
sentence of the run's error: the FMU, the FMI function, the signal (or exit status, or
time limit) and the simulated time.
"""

from __future__ import annotations

import ctypes
import signal
from dataclasses import dataclass
from typing import Any

#: what ``cosim_proxy_failure`` returns
ALIVE, SIGNAL, EXITED, TIMEOUT, START = 0, 1, 2, 3, 4


@dataclass(frozen=True)
class HostFailure:
    """Why an isolated FMU's host process went away.

    Attributes
    ----------
    kind : int
        :data:`SIGNAL`, :data:`EXITED`, :data:`TIMEOUT` or :data:`START`.
    code : int
        The signal's number, or the exit status.
    call : str
        The FMI function that was running (empty when unknown).
    text : str
        The signal's description, the time limit, or why it could not start.

    """

    kind: int
    code: int
    call: str
    text: str

    @property
    def signal_name(self) -> str:
        """``SIGSEGV`` for signal 11, ``signal 99`` for one this system does not know."""
        try:
            return signal.Signals(self.code).name
        except ValueError:
            return f"signal {self.code}"

    def sentence(self, fmu: str, t: float, call_timeout: float) -> str:
        """What happened, in one sentence naming the FMU, the call, the signal, the time.

        For example ``the FMU Crasher.fmu crashed in fmi2DoStep at t = 5 s: its host
        process was killed by signal 11 (SIGSEGV, Segmentation fault)``.
        """
        call = self.call or "a call"
        at = f"at t = {t:.10g} s"
        if self.kind == SIGNAL:
            return (f"the FMU {fmu} crashed in {call} {at}: its host process was killed by "
                    f"signal {self.code} ({self.signal_name}, {self.text})")
        if self.kind == EXITED:
            return (f"the FMU {fmu} ended its host process in {call} {at}: exit status "
                    f"{self.code}")
        if self.kind == TIMEOUT:
            return (f"the FMU {fmu} did not return from {call} within {call_timeout:g} s "
                    f"(call_timeout) {at}: its host process was killed")
        return f"the host process of the FMU {fmu} failed in {call} {at}: {self.text}"


class Host:
    """The ``cosim_proxy_*`` functions of a loaded proxy library.

    Parameters
    ----------
    dll : ctypes.CDLL
        The proxy library, as fmpy loaded it (``fmu.dll``).

    """

    def __init__(self, dll: Any) -> None:
        def bound(name: str, restype: Any, *argtypes: Any) -> Any:
            function = getattr(dll, name)
            function.restype, function.argtypes = restype, list(argtypes)
            return function

        self._failure = bound("cosim_proxy_failure", ctypes.c_int, ctypes.c_void_p,
                              ctypes.POINTER(ctypes.c_int), ctypes.c_char_p, ctypes.c_size_t,
                              ctypes.c_char_p, ctypes.c_size_t)
        self._next = bound("cosim_proxy_next_timeout", None, ctypes.c_double)
        self._pid = bound("cosim_proxy_pid", ctypes.c_long, ctypes.c_void_p)
        self._ping = bound("cosim_proxy_ping", ctypes.c_double, ctypes.c_void_p, ctypes.c_long)
        #: ``int post(instance, t, h)``: post a doStep, take its reply with the next doStep
        #: (for the compiled loop, which calls it from C)
        self.step_post = bound("cosim_proxy_step_post", ctypes.c_int, ctypes.c_void_p,
                               ctypes.c_double, ctypes.c_double)

    def next_timeout(self, seconds: float) -> None:
        """The time limit of one call of the next instance this thread makes, s."""
        self._next(float(seconds))

    def failure(self, instance: int | None) -> HostFailure | None:
        """Why the host of ``instance`` is gone (None: it is alive).

        ``instance`` None: the last failed instantiation of this thread.
        """
        code = ctypes.c_int()
        call, text = ctypes.create_string_buffer(64), ctypes.create_string_buffer(300)
        kind = self._failure(instance, ctypes.byref(code), call, len(call), text, len(text))
        if kind == ALIVE:
            return None
        return HostFailure(kind, code.value, call.value.decode(errors="replace"),
                           text.value.decode(errors="replace"))

    def pid(self, instance: int) -> int:
        """The process id of the instance's host (0: none)."""
        return int(self._pid(instance))

    def ping(self, instance: int, n: int) -> float:
        """Seconds ``n`` empty round trips to the host took (-1: the host is gone)."""
        return float(self._ping(instance, n))
