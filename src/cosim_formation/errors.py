"""The package's exception hierarchy.

Every error a user can cause derives from :class:`CosimError`; the command line prints
its message without a traceback. Each class also derives from the built-in type a caller
would expect, so ``except ValueError`` keeps working.
"""

from __future__ import annotations

from typing import Any


class CosimError(Exception):
    """Base class of every error this package raises on purpose."""


class ExportError(CosimError, RuntimeError):
    """A Modelica model could not be exported to an FMU (parse, front end, C compiler)."""


class CompileError(ExportError):
    """C code could not be compiled or loaded: no compiler, or it failed (its messages)."""


class FMUError(CosimError, RuntimeError):
    """An FMU could not be loaded, or an FMI call returned an error status."""


class PlantInterfaceError(FMUError, ValueError):
    """An FMU does not offer the plant interface (a name, causality or unit is missing)."""


class DiagramError(CosimError, ValueError):
    """A block diagram is wired wrongly: duplicate names, unwired inputs, loops, mismatches."""


class SimulationError(CosimError, RuntimeError):
    """A co-simulation stopped part way (a block failed, a state diverged)."""


class BlockFailedError(SimulationError):
    """A block raised during a run.

    Attributes
    ----------
    result : cosim_formation.master.Result
        The rows recorded before the failure (``complete`` False).
    block : str or None
        Name of the block that failed.
    phase : str
        ``"initialize"``, ``"output"`` or ``"update"``.
    time : float
        Communication point t_k of the failing call, s.
    step : int
        Its step count k.

    """

    def __init__(self, message: str, *, result: Any, block: str | None, phase: str,
                 time: float, step: int) -> None:
        super().__init__(message)
        self.result = result
        self.block = block
        self.phase = phase
        self.time = time
        self.step = step


class EndRun(Exception):  # noqa: N818 - a request, not an error
    """Raised by a block in its update at t_k to end the run, as complete.

    Not a :class:`CosimError`: a request of a block (an FMU that asks to end the
    simulation), which the master honours; it lives here, below the master and the
    compiled loop, so that both can catch it.

    Parameters
    ----------
    reason : str
        Who ended the run and why (goes into the result and the run's summary).
    time : float
        The communication point t_k of the update that asked, s.
    completed : bool
        True when the block completed its step to t_k + p*h before asking: the master
        then completes the step (every other update at t_k) and records t_{k+1}, the row
        in which the block ended the run; False: the rows end at t_k.

    """

    def __init__(self, reason: str, *, time: float, completed: bool = False) -> None:
        super().__init__(reason)
        self.reason = reason
        self.time = time
        self.completed = completed


class ControlDesignError(CosimError, ValueError):
    """A control design problem is ill-posed: wrong sizes, not stabilisable, R not definite."""


class ScenarioError(CosimError, ValueError):
    """A scenario or campaign file is invalid: unknown key, wrong type, value out of range."""


class BlockParameterError(CosimError, ValueError):
    """A block was given parameters it cannot work with (an unknown name, a bad value)."""


class SspError(CosimError, ValueError):
    """An SSP package that cannot be read or flown: names the file and the element."""


class ResultFileError(CosimError, ValueError):
    """A result file that is not in the cross-check form, or results that cannot be compared."""


class OutputError(CosimError, OSError):
    """An output location cannot be written: wrong kind, read-only, locked by another run."""
