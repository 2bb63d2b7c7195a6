"""One FMU instance: checked life-cycle calls and the raw per-step function pointers.

:class:`Slave` hides the difference between FMI 2.0 and FMI 3.0 Co-Simulation for the
calls a block needs: instantiate, set start values, set up and initialise, terminate, free.
Every call's status is checked; anything worse than a warning raises
:class:`~cosim_formation.errors.FMUError` naming the block, the FMI function, the status and
the time. After ``error`` the instance is only freed (no terminate); after ``fatal`` nothing
more is called, as the FMI standard asks.

The per-step calls (set reals, do step, get reals) go through :meth:`Slave.raw`: the C
function of the loaded library with no ctypes argument conversion, called with prebuilt
ctypes arguments (about a fifth of the cost of fmpy's Python wrappers).
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import FMUError

STATUS = ("ok", "warning", "discard", "error", "fatal", "pending")
DISCARD, ERROR, FATAL = 2, 3, 4

_SETTERS_2 = {"Real": "setReal", "Integer": "setInteger", "Enumeration": "setInteger",
              "Boolean": "setBoolean", "String": "setString"}
_SETTERS_3 = {"Float64": "setFloat64", "Float32": "setFloat32", "Int8": "setInt8",
              "UInt8": "setUInt8", "Int16": "setInt16", "UInt16": "setUInt16",
              "Int32": "setInt32", "UInt32": "setUInt32", "Int64": "setInt64",
              "UInt64": "setUInt64", "Enumeration": "setInt64", "Boolean": "setBoolean",
              "String": "setString"}


def status_label(status: int) -> str:
    """Return ``'3 (error)'`` for a status code."""
    label = STATUS[status] if 0 <= status < len(STATUS) else "illegal status"
    return f"{status} ({label})"


class Slave:
    """A checked FMI 2.0 / 3.0 Co-Simulation instance owned by one block.

    Parameters
    ----------
    block : str
        Name of the owning block (used in every error message and as instance name).
    description : ModelDescription
        The FMU's model description.
    unzip_dir : str
        Folder the FMU was extracted into.

    """

    def __init__(self, *, block: str, description: ModelDescription, unzip_dir: str) -> None:
        self.block = block
        self.md = description
        self.version = 3 if description.fmiVersion.startswith("3") else 2
        self.prefix = f"fmi{self.version}"
        self.unzip_dir = unzip_dir
        self.fmu: FMU2Slave | FMU3Slave | None = None
        self.instantiated = False
        self.initialized = False
        self.worst = 0  # the worst status seen

    # --- errors -----------------------------------------------------------------------
    def error(self, function: str, status: int, t: float, detail: str = "") -> FMUError:
        """Record ``status`` and build the error for a failed call."""
        self.worst = max(self.worst, status)
        extra = f"; {detail}" if detail else ""
        return FMUError(
            f"block {self.block!r}: {function} returned status {status_label(status)} "
            f"at t = {t:.10g} s{extra}"
        )

    def _call(self, function: str, t: float, method: str, *args: object) -> object:
        try:
            return getattr(self.fmu, method)(*args)
        except FMICallException as exc:
            raise self.error(exc.function, exc.status, t) from exc

    # --- life cycle -------------------------------------------------------------------
    def instantiate(self) -> None:
        """Load the library and instantiate (FMUError on failure)."""
        cls = FMU3Slave if self.version == 3 else FMU2Slave
        try:
            self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzip_dir,
                           modelIdentifier=self.md.coSimulation.modelIdentifier,
                           instanceName=self.block)
        except Exception as exc:  # fmpy raises bare exceptions for a missing library
            raise FMUError(f"block {self.block!r}: cannot load the FMU's library: {exc}") from exc
        try:
            self.fmu.instantiate()
        except Exception as exc:
            raise FMUError(
                f"block {self.block!r}: {self.prefix}Instantiate failed (returned NULL)"
            ) from exc
        self.instantiated = True

    def set_values(self, values: Sequence[tuple[ModelVariable, object]], t: float) -> None:
        """Set start values or inputs of any type, one call per variable."""
        setters = _SETTERS_3 if self.version == 3 else _SETTERS_2
        for var, value in values:
            method = setters.get(var.type)
            if method is None:
                raise FMUError(f"block {self.block!r}: cannot set {var.name!r} of type {var.type}")
            function = self.prefix + method[0].upper() + method[1:]
            self._call(function, t, method, [var.valueReference], [value])

    def initialize(self, *, t0: float, tolerance: float | None,
                   values: Sequence[tuple[ModelVariable, object]]) -> None:
        """Set up the experiment, set the start values and initialise at ``t0`` (s)."""
        if self.version == 2:
            self._call("fmi2SetupExperiment", t0, "setupExperiment", tolerance, t0)
            self.set_values(values, t0)
            self._call("fmi2EnterInitializationMode", t0, "enterInitializationMode")
        else:
            self.set_values(values, t0)
            self._call("fmi3EnterInitializationMode", t0, "enterInitializationMode",
                       tolerance, t0)
        self._call(f"{self.prefix}ExitInitializationMode", t0, "exitInitializationMode")
        self.initialized = True

    def reset(self, t: float) -> None:
        """Return the instance to the instantiated state (fmi2Reset / fmi3Reset)."""
        self._call(f"{self.prefix}Reset", t, "reset")
        self.initialized = False
        self.worst = 0

    def terminate(self, t: float) -> None:
        """Terminate an initialised instance that has not failed with error or fatal."""
        if self.initialized and self.worst < ERROR:
            self.initialized = False
            self._call(f"{self.prefix}Terminate", t, "terminate")
        self.initialized = False

    def free(self) -> None:
        """Free the instance and unload the library (skipped after a fatal status)."""
        fmu, self.fmu = self.fmu, None
        if fmu is None or self.worst >= FATAL:
            return
        if self.instantiated:
            self.instantiated = False
            fmu.freeInstance()
        else:
            fmu.freeLibrary()

    # --- fast path --------------------------------------------------------------------
    def raw(self, function: str) -> ctypes._CFuncPtr:
        """Return the C function ``function`` of the library, without argument conversion."""
        fn = self.fmu.dll[function]
        fn.restype = ctypes.c_int
        fn.argtypes = None
        return fn

    def component(self) -> ctypes.c_void_p:
        """Return the instance pointer as a ctypes object (cheap to pass)."""
        return ctypes.c_void_p(self.fmu.component)

    def last_successful_time(self, t: float) -> float | None:
        """Return fmi2LastSuccessfulTime after a discarded step, or None if unavailable."""
        if self.version != 2:
            return None
        try:
            return float(self.fmu.getRealStatus(2))
        except Exception:  # optional in the standard
            return None
