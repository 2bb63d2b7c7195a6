"""One FMU instance behind one interface, whatever its FMI version: the FMI seam.

Everything that differs between FMI 2.0 and FMI 3.0 lives here, in :class:`Slave2` and
:class:`Slave3`; the blocks (:class:`~cosim_formation.fmu.block.FMUBlock`) only talk to the
:class:`Slave` interface, as libcosim keeps its v2 and v3 slaves behind one interface.
:func:`~cosim_formation.fmu.slave_factory.make_slave` picks the class from the model
description (and the Model Exchange slaves of :mod:`cosim_formation.fmu.model_exchange`).

The interface
-------------
Life cycle (every call checked): :meth:`Slave.instantiate`, :meth:`Slave.initialize`
(set up the experiment, start values, enter and exit initialisation mode),
:meth:`Slave.reset`, :meth:`Slave.terminate`, :meth:`Slave.free`. A status worse than
``warning`` raises :class:`~cosim_formation.errors.FMUError` naming the block, the FMI
function, the status, the time and the FMU's last log messages. After ``error`` the
instance is only freed (no terminate); after ``fatal`` nothing more is called, as the FMI
standard asks.

Typed values: :meth:`Slave.getter` / :meth:`Slave.setter` give a callable that reads or
writes a list of variables of one FMI type (FMI 2.0 Real, Integer, Boolean, String,
Enumeration; FMI 3.0 Float32/64, Int8..UInt64, Boolean, String, Binary, Enumeration),
``n`` values in all (an FMI 3.0 array contributes all its elements, in C order).

State: :meth:`Slave.get_state` / :meth:`Slave.set_state` move a serialised FMU state
(``bytes``); :meth:`Slave.can_save_state` says whether the FMU can.

Termination: :meth:`Slave.step_failed` turns the status of a do-step into the error, or
into :class:`~cosim_formation.master.block.EndRun` when the FMU asked to end the simulation
(FMI 2.0: ``discard`` with ``fmi2GetBooleanStatus(fmi2Terminated)`` true; FMI 3.0: the
``terminateSimulation`` flag of ``fmi3DoStep``), ``completed`` when the FMU reached the end
of the step first (FMI 2.0: ``fmi2LastSuccessfulTime`` is t + h; FMI 3.0: it did not
return early), so that the master records that step, as fmpy does.

What a fast path needs (Python or C)
------------------------------------
A stepping loop written in C calls the FMU's C functions directly, with no ctypes conversion:

- :meth:`Slave.float_functions` gives the raw ``SetReal``/``GetReal`` (FMI 2.0) or
  ``SetFloat64``/``GetFloat64`` (FMI 3.0) function pointers and their FMI names;
- :meth:`Slave.float_runs` turns ``(address, value reference, count)`` triples (where the
  master's buffer holds each variable's values) into one prebuilt argument tuple per run
  of adjacent memory: ``fn(*args)`` moves the whole run; FMI 2.0 takes
  ``(instance, vrs, nvr, values)``, FMI 3.0 ``(instance, vrs, nvr, values, nvalues)``;
- :meth:`Slave.step_call` gives the raw do-step pointer with its prebuilt arguments, the
  ``ctypes.c_double`` objects that hold the communication point and the step (write their
  ``.value`` before the call) and a ``ctypes.c_bool`` that is true when the FMU asked to
  terminate (always false for FMI 2.0, whose request comes as a ``discard`` status). The
  call returns the FMI status as an int: 0 ok, 1 warning, anything above is handed to
  :meth:`Slave.step_failed`. ``StepCall.native`` tells whether ``function`` is the FMU's
  C function (Co-Simulation: its address is ``ctypes.cast(function, c_void_p).value``) or
  a Python callable (Model Exchange, integrated by the slave), which a loop in C cannot
  call.

The raw pointers refer to the instance: they are valid from :meth:`Slave.instantiate` to
:meth:`Slave.free`, and the addresses in the runs must outlive their use.
"""

from __future__ import annotations

import ctypes
import functools
from _ctypes import CFuncPtr
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import ModelDescription, ModelVariable

from cosim_formation.errors import EndRun, FMUError
from cosim_formation.fmu.description import INTERFACES, model_identifier
from cosim_formation.fmu.isolation import Host, Isolation, proxy_folder
from cosim_formation.fmu.log import STATUS, FMULog, default_log

DISCARD, ERROR, FATAL = 2, 3, 4
#: relative tolerance for a do-step that ended the simulation to have reached t + h
END_TOLERANCE = 1e-9
#: fmi2StatusKind values
_FMI2_LAST_SUCCESSFUL_TIME, _FMI2_TERMINATED = 2, 3

#: FMI 2.0 type -> fmpy method suffix
_METHODS_2 = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer",
              "Boolean": "Boolean", "String": "String"}
#: FMI 3.0 type -> fmpy method suffix
_METHODS_3 = {"Float64": "Float64", "Float32": "Float32", "Int8": "Int8", "UInt8": "UInt8",
              "Int16": "Int16", "UInt16": "UInt16", "Int32": "Int32", "UInt32": "UInt32",
              "Int64": "Int64", "UInt64": "UInt64", "Enumeration": "Int64",
              "Boolean": "Boolean", "String": "String", "Binary": "Binary"}


def status_label(status: int) -> str:
    """Return ``'3 (error)'`` for a status code."""
    label = STATUS[status] if 0 <= status < len(STATUS) else "illegal status"
    return f"{status} ({label})"


@dataclass(frozen=True)
class StepCall:
    """The raw do-step of an instance with its prebuilt arguments.

    Attributes
    ----------
    function : ctypes function pointer
        ``fmi2DoStep`` / ``fmi3DoStep``, returning the status as an int.
    name : str
        Its FMI name.
    args : tuple
        The arguments to pass as ``function(*args)``.
    time, step : ctypes.c_double
        Hold the communication point and the step size (s) read by the call.
    terminate : ctypes.c_bool
        True after a call in which the FMU asked to end the simulation.
    native : bool
        True when ``function`` is the FMU's C function, False for a Python callable.

    """

    function: CFuncPtr | Callable[[], int]
    name: str
    args: tuple
    time: ctypes.c_double
    step: ctypes.c_double
    terminate: ctypes.c_bool
    native: bool = True


class Slave:
    """A checked FMU instance owned by one block; see the module docstring.

    Parameters
    ----------
    block : str
        Name of the owning block (used in every error message and as instance name).
    description : ModelDescription
        The FMU's model description.
    unzip_dir : str
        Folder the FMU was extracted into.
    log : FMULog, optional
        Where the FMU's messages go (the default log if omitted).

    """

    version = 0
    prefix = ""
    #: "cs" (Co-Simulation) or "me" (Model Exchange, integrated by the slave)
    interface = "cs"
    _methods: ClassVar[dict[str, str]] = {}
    #: whether fmpy's getters take the number of values besides the references (FMI 3.0)
    _counted: ClassVar[bool] = False
    #: fmpy's class of the instance
    _fmu_type: ClassVar[type]

    def __init__(self, *, block: str, description: ModelDescription, unzip_dir: str,
                 log: FMULog | None = None, isolation: Isolation | None = None) -> None:
        self.block = block
        self.md = description
        self.unzip_dir = unzip_dir
        self.log = default_log() if log is None else log
        #: None: the FMU runs in this process; else in a host process of its own
        self.isolation = isolation
        self.host: Host | None = None
        self.fmu: FMU2Slave | FMU3Slave | None = None
        self.instantiated = False
        self.initialized = False
        self.worst = 0  # the worst status seen

    # --- errors -----------------------------------------------------------------------
    def error(self, function: str, status: int, t: float, detail: str = "") -> FMUError:
        """Record ``status`` and build the error for a failed call.

        For an isolated FMU whose host process went away, the error says so instead: the
        FMU, the FMI function, the signal (exit status, time limit) and the time.
        """
        self.worst = max(self.worst, status)
        said = self._host_gone(t)
        if said is not None:
            return FMUError(f"block {self.block!r}: {said}{self.log.tail()}")
        extra = f"; {detail}" if detail else ""
        return FMUError(
            f"block {self.block!r}: {function} returned status {status_label(status)} "
            f"at t = {t:.10g} s{extra}{self.log.tail()}"
        )

    def _host_gone(self, t: float, *, instantiating: bool = False) -> str | None:
        """Why an isolated FMU's host went away at ``t`` (s), in words (None: in process, alive)."""
        instance = None if instantiating else getattr(self.fmu, "component", None)
        if self.host is None or self.isolation is None or (instance is None and not instantiating):
            return None
        gone = self.host.failure(instance)
        return None if gone is None else gone.sentence(self.isolation.fmu, t,
                                                       self.isolation.call_timeout)

    def host_pid(self) -> int:
        """The process id of an isolated FMU's host (0: in this process, or none)."""
        component = getattr(self.fmu, "component", None)
        return 0 if self.host is None or component is None else self.host.pid(component)

    def _live(self) -> Any:
        """The fmpy instance (an untyped object), or FMUError before instantiate/after free."""
        if self.fmu is None:
            raise FMUError(f"block {self.block!r}: the FMU is not instantiated")
        return self.fmu

    def _call(self, t: float, method: str, *args: object) -> Any:
        """Call fmpy's ``method`` (its result is untyped) and check the status."""
        try:
            return getattr(self.fmu, method)(*args)
        except FMICallException as exc:
            raise self.error(exc.function, exc.status, t) from exc

    # --- life cycle -------------------------------------------------------------------
    def instantiate(self) -> None:
        """Load the library and instantiate (FMUError on failure).

        An isolated FMU is loaded through its proxy FMU (:mod:`cosim_formation.fmu.isolation`),
        whose instance starts the host process.
        """
        cls = self._fmu_type
        folder = self.unzip_dir
        if self.isolation is not None:
            folder = proxy_folder(self.unzip_dir, self.md, self.interface,
                                  timeout=self.isolation.call_timeout)
        try:
            self.fmu = cls(guid=self.md.guid, unzipDirectory=folder,
                           modelIdentifier=model_identifier(self.md, self.interface),
                           instanceName=self.block)
        except Exception as exc:  # fmpy raises bare exceptions for a missing library
            raise FMUError(f"block {self.block!r}: cannot load the FMU's library: {exc}") from exc
        if self.isolation is not None:
            self.host = Host(self._live().dll)
            self.host.next_timeout(self.isolation.call_timeout)
        try:
            self._instantiate()
        except Exception as exc:
            said = self._host_gone(0.0, instantiating=True)
            if said is not None:
                raise FMUError(f"block {self.block!r}: {self.prefix}Instantiate failed: "
                               f"{said}{self.log.tail()}") from exc
            raise FMUError(
                f"block {self.block!r}: {self.prefix}Instantiate failed (returned NULL; "
                f"a wrong GUID or missing resources?){self.log.tail()}"
            ) from exc
        self.instantiated = True

    def initialize(self, *, t0: float, tolerance: float | None,
                   values: Sequence[tuple[ModelVariable, object]]) -> None:
        """Set up the experiment, set the start values and initialise at ``t0`` (s)."""
        raise NotImplementedError

    def set_values(self, values: Sequence[tuple[ModelVariable, object]], t: float) -> None:
        """Set start values or inputs of any type, one call per variable."""
        for var, value in values:
            items = value if isinstance(value, list) else [value]
            self.setter(var.type, [var.valueReference], len(items), t)(items)

    def reset(self, t: float) -> None:
        """Return the instance to the instantiated state (fmi2Reset / fmi3Reset)."""
        self._call(t, "reset")
        self.initialized = False
        self.worst = 0

    def terminate(self, t: float) -> None:
        """Terminate an initialised instance that has not failed with error or fatal."""
        if self.initialized and self.worst < ERROR:
            self.initialized = False
            self._call(t, "terminate")
        self.initialized = False

    def free(self) -> None:
        """Free the instance and unload the library (skipped after a fatal status)."""
        if _FMI2_LOGS.get(self.block) is self.log:
            del _FMI2_LOGS[self.block]
        fmu, self.fmu = self.fmu, None
        if fmu is None or self.worst >= FATAL:
            return
        if self.instantiated:
            self.instantiated = False
            fmu.freeInstance()
        else:
            fmu.freeLibrary()

    # --- typed values -----------------------------------------------------------------
    def _checked(self, action: str, fmi_type: str, t: float) -> Callable[..., Any]:
        """The fmpy ``action`` (``get``/``set``) of ``fmi_type``; its failure the error at ``t``."""
        suffix = self._methods.get(fmi_type)
        if suffix is None:
            raise FMUError(f"block {self.block!r}: FMI {self.md.fmiVersion} values of type "
                           f"{fmi_type} cannot be read or written")
        return functools.partial(self._call, t, action + suffix)

    def getter(self, fmi_type: str, vrs: Sequence[int], n: int,
               t: float = 0.0) -> Callable[[], list]:
        """A callable returning the ``n`` values of ``vrs`` (one FMI type) as a list."""
        method = self._checked("get", fmi_type, t)
        args = (list(vrs), n) if self._counted else (list(vrs),)
        return lambda: list(method(*args))

    def setter(self, fmi_type: str, vrs: Sequence[int], n: int,
               t: float = 0.0) -> Callable[[Sequence[object]], None]:
        """A callable writing ``n`` values to ``vrs`` (one FMI type)."""
        method = self._checked("set", fmi_type, t)
        vrs = list(vrs)
        return lambda values: method(vrs, list(values))

    # --- state ------------------------------------------------------------------------
    def can_save_state(self) -> bool:
        """True when the FMU can get, set and serialise its state (by its interface's element)."""
        element = getattr(self.md, INTERFACES[self.interface])
        return bool(getattr(element, "canGetAndSetFMUstate", False)
                    and getattr(element, "canSerializeFMUstate", False))

    #: fmpy's names of get, serialise, deserialise, set and free FMU state (the spelling
    #: differs between the versions: FMUstate / FMUState)
    _state_methods: ClassVar[tuple[str, str, str, str, str]] = ("", "", "", "", "")
    #: the C names of the 64-bit real setter and getter
    _float_names: ClassVar[tuple[str, str]] = ("", "")

    def get_state(self) -> bytes:
        """Return the FMU's state, serialised (get, then serialise the FMU state)."""
        get, serialize, _, _, free = self._state_methods
        fmu = self._live()
        state = self._call(0.0, get)
        try:
            return bytes(self._call(0.0, serialize, state))
        finally:
            getattr(fmu, free)(state)

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state`."""
        _, _, deserialize, put, free = self._state_methods
        fmu = self._live()
        fmu_state = self._call(0.0, deserialize, state)
        try:
            self._call(0.0, put, fmu_state)
        finally:
            getattr(fmu, free)(fmu_state)

    # --- fast path --------------------------------------------------------------------
    def raw(self, function: str) -> CFuncPtr:
        """Return the C function ``function`` of the library, without argument conversion."""
        fn: CFuncPtr = self._live().dll[function]
        fn.restype = ctypes.c_int
        # None (no conversion) is what ctypes documents; typeshed allows sequences only
        fn.argtypes = None  # type: ignore[assignment]
        return fn

    def component(self) -> ctypes.c_void_p:
        """Return the instance pointer as a ctypes object (cheap to pass)."""
        return ctypes.c_void_p(self._live().component)

    def float_functions(self) -> tuple[tuple[str, CFuncPtr], tuple[str, CFuncPtr]]:
        """``((set name, set function), (get name, get function))`` of 64-bit reals."""
        set_name, get_name = self._float_names
        return ((set_name, self.raw(set_name)), (get_name, self.raw(get_name)))

    def float_runs(self, elements: Sequence[tuple[int, int, int]]) -> list[tuple]:
        """Prebuilt arguments of the float functions, one tuple per run of adjacent memory.

        Parameters
        ----------
        elements : sequence of (int, int, int)
            (address of the first value, value reference, number of values) per variable.

        """
        runs: list[list[tuple[int, int, int]]] = []
        for addr, vr, count in elements:
            if runs and runs[-1][-1][0] + 8 * runs[-1][-1][2] == addr:
                runs[-1].append((addr, vr, count))
            else:
                runs.append([(addr, vr, count)])
        comp = self.component()
        return [self._float_args(comp, run) for run in runs]

    def _float_args(self, comp: ctypes.c_void_p, run: list[tuple[int, int, int]]) -> tuple:
        """FMI 2.0's arguments of a run: (instance, vrs, nvr, values)."""
        vrs = (ctypes.c_uint * len(run))(*[vr for _, vr, _ in run])
        return (comp, vrs, ctypes.c_size_t(len(run)), ctypes.c_void_p(run[0][0]))

    def step_call(self) -> StepCall:
        """The raw do-step with its prebuilt arguments (see the module docstring)."""
        raise NotImplementedError

    def do_step(self, t: float, h: float) -> None:
        """One checked step from ``t`` to ``t + h`` (s): the plain path beside the raw one."""
        call = self.__dict__.get("_plain_step") or self.step_call()
        self._plain_step = call
        call.time.value = t
        call.step.value = h
        status = call.function(*call.args)
        if status > 1 or call.terminate.value:
            self.step_failed(call, status, t)

    def set_last_successful(self, time: float, *, early_return: bool = False) -> None:
        """Keep what a do-step made outside :attr:`step_call`'s args report.

        The compiled loop calls the FMU's do-step itself; FMI 3.0 reports the last
        successful time and an early return through output arguments of that call, which
        this stores for :meth:`step_failed`.
        """

    def step_failed(self, call: StepCall, status: int, t: float) -> None:
        """Raise what a do-step from ``t`` with ``status`` (> 1, or terminate set) means.

        ``call.time`` and ``call.step`` hold the step's communication point and size.

        Raises
        ------
        EndRun
            When the FMU asked to end the simulation; ``completed`` when it reached the
            end of the step (t + h) first (see :meth:`_step_completed`).
        FMUError
            Otherwise, with the last successful time when the FMU reports one.

        """
        if self._terminated(call, status, t):
            self.worst = max(self.worst, min(status, DISCARD))
            last = self._last_successful_time(call)
            end = t + float(call.step.value)
            if self._step_completed(call, last, end):
                raise EndRun(f"block {self.block!r}: the FMU ended the simulation at "
                             f"t = {end:.10g} s, at the end of its step from t = {t:.10g} s",
                             time=t, completed=True)
            when = f" (FMU time {last:.10g} s)" if last is not None else ""
            raise EndRun(f"block {self.block!r}: the FMU asked to end the simulation at "
                         f"t = {t:.10g} s{when}", time=t)
        detail = ""
        if status == DISCARD:
            last = self._last_successful_time(call)
            when = f" (last successful time {last:.10g} s)" if last is not None else ""
            detail = (f"the FMU could not complete the step{when}; the master's step is "
                      "fixed, so the run stops")
        raise self.error(call.name, status, t, detail)

    def _step_completed(self, call: StepCall, last: float | None, end: float) -> bool:
        """True when a do-step that asked to end the simulation reached ``end`` (s) first.

        By default when its last successful time is ``end`` (within 1e-9 relative) or
        later: FMI 2.0's ``fmi2LastSuccessfulTime``, as fmpy samples the step there.
        """
        return last is not None and last >= end - END_TOLERANCE * max(1.0, abs(end))

    def _terminated(self, call: StepCall, status: int, t: float) -> bool:
        raise NotImplementedError

    def _last_successful_time(self, call: StepCall) -> float | None:
        raise NotImplementedError

    def _instantiate(self) -> None:
        raise NotImplementedError


class Slave2(Slave):
    """An FMI 2.0 Co-Simulation instance."""

    version = 2
    prefix = "fmi2"
    _methods: ClassVar[dict[str, str]] = _METHODS_2
    _state_methods = ("getFMUstate", "serializeFMUstate", "deSerializeFMUstate",
                      "setFMUstate", "freeFMUstate")
    _float_names = ("fmi2SetReal", "fmi2GetReal")
    _fmu_type = FMU2Slave

    def _instantiate(self) -> None:
        _FMI2_LOGS[self.block] = self.log
        self._callbacks = _fmi2_callbacks()  # the FMU keeps a pointer to it
        self._live().instantiate(callbacks=self._callbacks, loggingOn=self.log.debug)

    def initialize(self, *, t0: float, tolerance: float | None,
                   values: Sequence[tuple[ModelVariable, object]]) -> None:
        """Set up the experiment, set the start values and initialise at ``t0`` (s)."""
        self._call(t0, "setupExperiment", tolerance, t0)
        self.set_values(values, t0)
        self._call(t0, "enterInitializationMode")
        self._call(t0, "exitInitializationMode")
        self.initialized = True

    def getter(self, fmi_type: str, vrs: Sequence[int], n: int,
               t: float = 0.0) -> Callable[[], list]:
        """The base's; strings, which fmpy gives as bytes for FMI 2.0, decoded."""
        get = super().getter(fmi_type, vrs, n, t)
        if fmi_type == "String":
            return lambda: [b.decode("utf-8", "replace") if b is not None else ""
                            for b in get()]
        return get

    def setter(self, fmi_type: str, vrs: Sequence[int], n: int,
               t: float = 0.0) -> Callable[[Sequence[object]], None]:
        """The base's; booleans given to fmpy as 0 or 1 for FMI 2.0."""
        put = super().setter(fmi_type, vrs, n, t)
        if fmi_type == "Boolean":
            return lambda values: put([int(bool(v)) for v in values])
        return put

    def step_call(self) -> StepCall:
        """fmi2DoStep(instance, t, h, noSetFMUStatePriorToCurrentPoint = true)."""
        tc, hc = ctypes.c_double(), ctypes.c_double()
        args = (self.component(), tc, hc, ctypes.c_int(1))
        return StepCall(self.raw("fmi2DoStep"), "fmi2DoStep", args, tc, hc, ctypes.c_bool())

    def _terminated(self, call: StepCall, status: int, t: float) -> bool:
        if status != DISCARD:
            return False
        try:
            return bool(self._live().getBooleanStatus(_FMI2_TERMINATED))
        except Exception:  # optional in the standard
            return False

    def _last_successful_time(self, call: StepCall) -> float | None:
        try:
            return float(self._live().getRealStatus(_FMI2_LAST_SUCCESSFUL_TIME))
        except Exception:  # optional in the standard
            return None


class Slave3(Slave):
    """An FMI 3.0 Co-Simulation instance."""

    version = 3
    prefix = "fmi3"
    _methods: ClassVar[dict[str, str]] = _METHODS_3
    _counted = True
    _state_methods = ("getFMUState", "serializeFMUState", "deserializeFMUState",
                      "setFMUState", "freeFMUState")
    _float_names = ("fmi3SetFloat64", "fmi3GetFloat64")
    _fmu_type = FMU3Slave

    def _instantiate(self) -> None:
        def log_message(env: object, status: int, category: bytes, message: bytes) -> None:
            self.log.message(self.block, int(status), _text(category), _text(message))

        self._live().instantiate(loggingOn=self.log.debug, logMessage=log_message)

    def initialize(self, *, t0: float, tolerance: float | None,
                   values: Sequence[tuple[ModelVariable, object]]) -> None:
        """Set the start values, enter initialisation at ``t0`` (s) and exit it."""
        self.set_values(values, t0)
        self._call(t0, "enterInitializationMode", tolerance, t0)
        self._call(t0, "exitInitializationMode")
        self.initialized = True

    def _float_args(self, comp: ctypes.c_void_p, run: list[tuple[int, int, int]]) -> tuple:
        """FMI 3.0's: FMI 2.0's and the number of values, nvalues."""
        return (*super()._float_args(comp, run), ctypes.c_size_t(sum(c for _, _, c in run)))

    def step_call(self) -> StepCall:
        """fmi3DoStep(instance, t, h, true, &event, &terminate, &early, &lastTime)."""
        tc, hc = ctypes.c_double(), ctypes.c_double()
        event, terminate, early = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
        self._last_time = ctypes.c_double()
        self._early = early
        args = (self.component(), tc, hc, ctypes.c_bool(True), ctypes.byref(event),
                ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(self._last_time))
        return StepCall(self.raw("fmi3DoStep"), "fmi3DoStep", args, tc, hc, terminate)

    def _terminated(self, call: StepCall, status: int, t: float) -> bool:
        return status <= DISCARD and bool(call.terminate.value)

    def _last_successful_time(self, call: StepCall) -> float | None:
        return float(self._last_time.value)

    def set_last_successful(self, time: float, *,  # noqa: D102 - the base's
                            early_return: bool = False) -> None:
        self._last_time.value = time
        self._early.value = early_return

    def _step_completed(self, call: StepCall, last: float | None, end: float) -> bool:
        """FMI 3.0: unless the FMU returned early, before ``end`` (fmpy samples ``end``)."""
        if not self._early.value:
            return True
        return super()._step_completed(call, last, end)


#: FMI 2.0 instance name -> the log its messages go to
_FMI2_LOGS: dict[str, FMULog] = {}


def _text(b: bytes | None) -> str:
    """An FMU's C string as text ("" for NULL)."""
    return "" if not b else b.decode("utf-8", "replace")


def _fmi2_message(env: object, name: bytes | None, status: int, category: bytes | None,
                  message: bytes | None) -> None:
    """The one FMI 2.0 logger of the process (fmpy's proxy has formatted the message)."""
    instance = _text(name)
    log = _FMI2_LOGS.get(instance) or default_log()
    log.message(instance, int(status), _text(category), _text(message))


# Kept for the life of the process: fmpy's proxy (which formats the variadic message)
# holds one logger for every FMI 2.0 FMU of the process.
_FMI2_LOGGER = fmi2CallbackLoggerTYPE(_fmi2_message)


def _fmi2_callbacks() -> fmi2CallbackFunctions:
    """FMI 2.0 callbacks whose logger is :func:`_fmi2_message`, behind fmpy's proxy.

    The proxy keeps a single logger for the whole process; it is pointed at the immortal
    :data:`_FMI2_LOGGER` at every instantiation, so that no FMU ever calls a logger that
    was freed (another caller of the proxy, e.g. ``fmpy.simulate_fmu``, may have pointed it
    at one of its own).
    """
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions(logger=_FMI2_LOGGER,  # fmpy's calloc and free
                                      allocateMemory=defaultCallbacks.allocateMemory,
                                      freeMemory=defaultCallbacks.freeMemory)
    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks
