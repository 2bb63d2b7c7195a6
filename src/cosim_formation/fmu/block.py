"""An FMI 2.0 / 3.0 FMU as a block of the master: Co-Simulation, or Model Exchange.

:class:`FMUBlock` exposes chosen variables of an FMU as ports, of every FMI type (the port's
dtype follows the variable's type: see :data:`~cosim_formation.fmu.description.DTYPES`):
by default every input and every output as a port named after the variable (non-identifier
characters become ``_``), an FMI 3.0 array as a port of its shape (fixed dimensions, or set
by structural parameters, whose start values may be given in ``start``); or named groups,
e.g. ``outputs={"X": ["x", "vx", ...]}``, as vector ports of scalars of one type, whose unit
is the tuple of the variables' units. Inputs that are not exposed keep their start values
(set them with ``start``).

Semantics in the master's phases (see :mod:`cosim_formation.master.block`):

- ``initialize(t0)``: extract once, load and instantiate, set the start values, set up the
  experiment, enter and exit initialisation mode;
- ``output(t_k)``: (for an FMU with direct feedthrough, set the inputs first) get the
  outputs straight into the master's signal buffer;
- ``update(t_k, h)``: set the inputs, ``doStep(t_k, h)``;
- ``terminate()``: terminate (when allowed) and always free the instance.

Every FMI call goes through the instance's :class:`~cosim_formation.fmu.slave.Slave`, which
hides the FMI version: this module has no FMI 2.0 / 3.0 branch. Value references are
resolved once; float64 inputs and outputs are moved with one raw set/get call per run of
adjacent memory (usually one), with prebuilt ctypes arguments and no allocation per step;
ports of other types go through the slave's typed getters and setters. A status worse than
``warning`` raises :class:`~cosim_formation.errors.FMUError` with the block, the function,
the status, the time and the FMU's last log messages. A ``discard`` from ``doStep`` (the FMU
could not complete the step) is an error too: the master has a fixed step and does not
retry; the message gives the FMU's last successful time when it reports one. An FMU that
asks to end the simulation (FMI 2.0: ``discard`` and ``fmi2Terminated``; FMI 3.0:
``terminateSimulation``) ends the run, as a complete run
(:class:`~cosim_formation.master.block.EndRun`): with the row of that step when the FMU
reached its end (FMI 2.0: its last successful time is t + h; FMI 3.0: no early return), at
that communication point otherwise.
"""

from __future__ import annotations

import os
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from fmpy.model_description import ModelVariable

from cosim_formation.errors import FMUError
from cosim_formation.fmu import extracted, reuse
from cosim_formation.fmu.description import (
    check_binary,
    choose_interface,
    load_description,
    port_name,
    settable,
    unknown_name_error,
    variable_dtype,
    variable_shape,
    variable_unit,
    variables_by_name,
)
from cosim_formation.fmu.isolation import Isolation, choose
from cosim_formation.fmu.isolation.choice import check_mode, check_timeout
from cosim_formation.fmu.log import FMULog
from cosim_formation.fmu.slave import DISCARD, Slave, status_label
from cosim_formation.fmu.slave_factory import make_slave
from cosim_formation.loop.kernels import FmuKernel, Kernel, Slots
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import FmuComponent, FmuForm
from cosim_formation.policy import default_policy, fallback

PortSpec = Sequence[str] | Mapping[str, str | Sequence[str]] | None
#: the compiled loop's codes of the FMI call that failed (loop/fmu_calls.c)
_CF_SET, _CF_GET, _CF_STEP, _CF_TERMINATE = 1, 2, 3, 4
#: (port name, variables, shape, dtype)
Group = tuple[str, list[ModelVariable], tuple[int, ...], str]


class FMUBlock(Block):
    """An FMU stepped by the master.

    Parameters
    ----------
    name : str
        Block name (also the FMU instance name).
    path : path-like
        The ``.fmu`` file (FMI 2.0 or 3.0, Co-Simulation or Model Exchange).
    inputs, outputs : sequence of str or mapping, optional
        Variables to expose: a list of variable names (one port each, of the variable's
        type and shape), or a mapping port name -> variable name (one port) or list of
        scalar variable names of one type (a vector port, also for a list of one).
        Default: every input / every output, of every type.
    start : mapping of str to value, optional
        Start values (parameters, structural parameters, inputs, initial values) set
        before initialisation; a list for an array variable.
    tolerance : float, optional
        Relative tolerance passed to the FMU's setup (its own default if omitted).
    period : int
        The block steps every ``period`` base steps.
    log : FMULog, optional
        Where the FMU's log messages go (default: :func:`~cosim_formation.fmu.log.default_log`).
    interface : {"cs", "me"}, optional
        Co-Simulation, or Model Exchange integrated inside the block between
        communication points (:mod:`~cosim_formation.fmu.model_exchange`); by default the
        FMU's only interface, or Co-Simulation when it has both.
    solver : str
        The integrator of a Model Exchange FMU (see
        :data:`~cosim_formation.fmu.model_exchange.SOLVERS`).
    isolation : {"process", "none"}, optional
        Run the FMU in a host process of its own, or in this one
        (:mod:`cosim_formation.fmu.isolation`); by default the run's execution policy
        decides (:attr:`~cosim_formation.policy.ExecutionPolicy.isolation`: the FMUs this
        package did not build are isolated).
    call_timeout : float, optional
        The time limit of one FMI call of the isolated FMU, s: a call that takes longer
        kills its host and fails. Refused for an FMU that runs in this process, where it
        cannot be enforced. Default: the policy's (60 s).

    """

    def __init__(
        self,
        name: str,
        path: str | os.PathLike[str],
        *,
        inputs: PortSpec = None,
        outputs: PortSpec = None,
        start: Mapping[str, Any] | None = None,
        tolerance: float | None = None,
        period: int = 1,
        log: FMULog | None = None,
        interface: str | None = None,
        solver: str = "LSODA",
        isolation: str | None = None,
        call_timeout: float | None = None,
    ) -> None:
        self.path = Path(path)
        check_mode(isolation, where=f"block {name!r}")
        check_timeout(call_timeout, where=f"block {name!r}")
        if isolation == "none" and call_timeout is not None:
            raise FMUError(f"block {name!r}: call_timeout {call_timeout:g} s cannot be "
                           "enforced for an FMU that runs in this process (isolation = none)")
        self.isolation, self.call_timeout = isolation, call_timeout
        md = load_description(self.path)
        self.interface = choose_interface(md, interface, path=self.path)
        self.solver = solver
        check_binary(self.path, md, self.interface)
        self.description = md
        self._vars = variables_by_name(md)
        self._given = dict(start or {})
        in_groups = self._groups(name, inputs, ("input",), "input")
        out_groups = self._groups(name, outputs, ("output", "local"), "output")
        feed = self._feedthrough(in_groups, out_groups)
        super().__init__(
            name,
            inputs=[self._port(g) for g in in_groups],
            outputs=[self._port(g) for g in out_groups],
            feedthrough=feed,
            period=period,
        )
        self._in_groups, self._out_groups = in_groups, out_groups
        self._start = self._start_values(self._given)
        self.tolerance = tolerance
        self.log = log
        # extracted once per process and FMU file (see cosim_formation.fmu.extracted)
        once = any(getattr(x, "canBeInstantiatedOnlyOncePerProcess", False)
                   for x in (md.coSimulation, md.modelExchange))
        self._unzip, release = extracted.acquire(self.path, shareable=not once)
        # a parked instance of cosim_formation.fmu.reuse fits a block with this key
        self._reuse_key = None if once else (
            self._unzip, md.guid, md.fmiVersion, self.interface, solver, name, id(self.log))
        self._cleanup = weakref.finalize(self, release)
        self._slave: Slave | None = None
        self._kernel: FmuKernel | None = None
        self._isolated: Isolation | None = None
        self._isolation_reason = ""

    # --- construction helpers ---------------------------------------------------------
    def _groups(self, block: str, spec: PortSpec, causalities: tuple[str, ...],
                what: str) -> list[Group]:
        md = self.description
        if spec is None:
            chosen = [v for v in md.modelVariables
                      if v.causality == causalities[0] and v.type != "Clock"]
            return [self._group(block, port_name(v.name), [v], False) for v in chosen]
        items = spec.items() if isinstance(spec, Mapping) else [(port_name(n), n) for n in spec]
        groups = []
        for port, names in items:
            vector = not isinstance(names, str)
            listed = [names] if isinstance(names, str) else list(names)
            found = []
            for var_name in listed:
                var = self._vars.get(var_name)
                if var is None or var.causality not in causalities:
                    raise unknown_name_error(block, var_name, md, what=what,
                                             causalities=causalities)
                found.append(var)
            groups.append(self._group(block, port, found, vector))
        return groups

    def _group(self, block: str, port: str, variables: list[ModelVariable],
               vector: bool) -> Group:
        dtypes = {variable_dtype(v, self.description) for v in variables}
        shapes = [variable_shape(v, self._vars, self._given) for v in variables]
        if len(dtypes) > 1:
            raise FMUError(f"block {block!r}: port {port!r} groups variables of types "
                           f"{sorted({v.type for v in variables})}; a port has one type")
        if vector and any(shapes):
            raise FMUError(f"block {block!r}: port {port!r}: an array variable is a port of "
                           "its own shape and cannot be grouped")
        shape = (len(variables),) if vector else shapes[0]
        return port, variables, shape, dtypes.pop()

    @staticmethod
    def _port(group: Group) -> Port:
        port, variables, shape, dtype = group
        if dtype != "float64":
            return Port(port, shape, None, dtype)
        units = [variable_unit(v) for v in variables]
        unit: Any = None if any(u is None for u in units) else tuple(units)
        if len(shape) == 1 and len(variables) == shape[0]:
            return Port(port, shape, unit)
        return Port(port, shape, None if unit is None else unit[0])

    def _feedthrough(self, in_groups: list[Group], out_groups: list[Group]) -> list[str]:
        """Input ports that some exposed output depends on (all, if undeclared)."""
        deps: dict[str, list[ModelVariable] | None] = {
            o.variable.name: o.dependencies for o in self.description.outputs}
        out_names = {v.name for _, vs, _, _ in out_groups for v in vs}
        feed = []
        for port, variables, _, _ in in_groups:
            names = {v.name for v in variables}
            for out in out_names:
                listed = deps.get(out, [])
                if listed is None or names & {d.name for d in listed}:
                    feed.append(port)
                    break
        return feed

    def _start_values(self, start: Mapping[str, Any]) -> list[tuple[ModelVariable, Any]]:
        values = []
        for var_name, value in start.items():
            var = self._vars.get(var_name)
            if var is None:
                offered = [v.name for v in self.description.modelVariables if settable(v)]
                raise FMUError(f"block {self.name!r}: no variable {var_name!r} to set "
                               f"(settable: {offered})")
            if not settable(var):
                raise FMUError(f"block {self.name!r}: {var_name!r} ({var.causality}, "
                               f"{var.variability}) cannot be given a start value")
            values.append((var, _convert(self.name, var, value)))
        return values

    # --- life cycle -------------------------------------------------------------------
    def initialize(self, t0: float) -> None:
        """Instantiate, set the start values and initialise the FMU at ``t0`` (s)."""
        self.terminate()
        self._isolated = self._choose_isolation()
        slave = self._reset_parked(t0)
        if slave is None:
            slave = make_slave(block=self.name, description=self.description,
                               unzip_dir=self._unzip, log=self.log,
                               interface=self.interface, solver=self.solver,
                               isolation=self._isolated)
            self._slave = slave
            slave.instantiate()
        self._slave = slave
        slave.initialize(t0=t0, tolerance=self.tolerance, values=self._start)
        self._install_fast_path(slave)

    def _choose_isolation(self) -> Isolation | None:
        """The isolation of the FMU in this run: the block's, else its policy's rule."""
        run = self.policy or default_policy()
        isolated, reason, unable = choose(self.description, asked=self.isolation,
                                          rule=run.isolation)
        if unable is not None:
            if self.isolation == "process":
                raise FMUError(f"block {self.name!r}: cannot be isolated: {unable}")
            fallback(f"FMUs run in this process: {unable}")
        if not isolated and self.call_timeout is not None:
            raise FMUError(f"block {self.name!r}: call_timeout {self.call_timeout:g} s cannot "
                           f"be enforced: the FMU runs in this process ({reason}); give "
                           "isolation = process")
        self._isolation_reason = reason
        if not isolated:
            return None
        timeout = run.call_timeout if self.call_timeout is None else self.call_timeout
        return Isolation(fmu=self.path.name, call_timeout=float(timeout))

    @property
    def _key(self) -> tuple | None:
        """The reuse key of this run's instance (the isolation is part of it)."""
        if self._reuse_key is None:
            return None
        return (*self._reuse_key, self._isolated)

    def _reset_parked(self, t0: float) -> Slave | None:
        """A parked instance of this FMU, reset (see :mod:`cosim_formation.fmu.reuse`)."""
        if self._key is None or not reuse.active():
            return None
        slave = reuse.take(self._key)
        if slave is None:
            return None
        try:
            slave.reset(t0)
        except FMUError:  # this FMU cannot reset: a new instance instead
            slave.free()
            return None
        return slave

    def terminate(self) -> None:
        """Terminate when allowed, then always free the instance."""
        slave, self._slave = self._slave, None
        self.__dict__.pop("output", None)
        self.__dict__.pop("update", None)
        self._kernel = None
        if slave is None:
            return
        parked = False
        try:
            slave.terminate(self.t0)
            key = self._key
            parked = slave.worst < DISCARD and key is not None and reuse.park(key, slave)
        finally:
            if not parked:
                slave.free()

    def close(self) -> None:
        """Free any instance and delete the extracted FMU folder."""
        self.terminate()
        self._cleanup()

    def __enter__(self) -> FMUBlock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def output(self, t: float) -> None:
        """Get the outputs at ``t`` (replaced by the fast path while initialised)."""
        raise FMUError(f"block {self.name!r}: output() called before initialize()")

    def update(self, t: float, h: float) -> None:
        """Set the inputs and step from ``t`` to ``t + h`` (replaced by the fast path)."""
        raise FMUError(f"block {self.name!r}: update() called before initialize()")

    # --- state ------------------------------------------------------------------------
    def get_state(self) -> bytes:
        """Return a serialised FMU state (needs canGetAndSetFMUstate, canSerializeFMUstate)."""
        return self._require_state_support().get_state()

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state`."""
        self._require_state_support().set_state(state)

    def reset(self) -> None:
        """Reset the instance and initialise it again at the run's start time."""
        if self._slave is None:
            raise FMUError(f"block {self.name!r}: reset() needs an initialised instance")
        self._slave.reset(self.t0)
        self._slave.initialize(t0=self.t0, tolerance=self.tolerance, values=self._start)

    def _require_state_support(self) -> Slave:
        if self._slave is None:
            raise FMUError(f"block {self.name!r}: state needs an initialised instance")
        if not self._slave.can_save_state():
            raise FMUError(f"block {self.name!r}: {self.description.modelName} cannot get, "
                           "set and serialise its state")
        return self._slave

    # --- fast path --------------------------------------------------------------------
    @staticmethod
    def _split(slave: Slave, groups: list[Group], views: Mapping[str, np.ndarray], *,
               setting: bool) -> tuple[list[tuple[int, int, int]], list[tuple]]:
        """Float64 variables as (address, vr, count); typed ports as (accessor, view)."""
        floats: list[tuple[int, int, int]] = []
        typed: list[tuple] = []
        for port, variables, shape, dtype in groups:
            view = views[port]
            if dtype == "float64":
                base = view.__array_interface__["data"][0]
                per = int(np.prod(shape, dtype=int)) // len(variables)
                floats += [(base + 8 * per * i, v.valueReference, per)
                           for i, v in enumerate(variables)]
                continue
            vrs = [v.valueReference for v in variables]
            n = view.size
            access = (slave.setter if setting else slave.getter)(variables[0].type, vrs, n)
            typed.append((access, view))
        return floats, typed

    def _install_fast_path(self, slave: Slave) -> None:
        float_ins, typed_ins = self._split(slave, self._in_groups, self.u, setting=True)
        float_outs, typed_outs = self._split(slave, self._out_groups, self.y, setting=False)
        ins, outs = slave.float_runs(float_ins), slave.float_runs(float_outs)
        (set_name, set_fn), (get_name, get_fn) = slave.float_functions()
        call = slave.step_call()
        step_fn, step_args, tc, hc = call.function, call.args, call.time, call.step
        terminate_flag = call.terminate
        self._keep = (ins, outs, self.u, self.y, call)  # the pointers refer to these
        fail = self._fail
        failed = slave.step_failed
        feed = bool(self.feedthrough)

        def set_inputs(t: float) -> None:
            for a in ins:
                s = set_fn(*a)
                if s > 1:
                    fail(set_name, s, t)
            for put, view in typed_ins:
                put(view.reshape(-1).tolist())

        def get_outputs(t: float) -> None:
            for a in outs:
                s = get_fn(*a)
                if s > 1:
                    fail(get_name, s, t)
            for get, view in typed_outs:
                _store(view, get())

        def output_typed(t: float) -> None:
            if feed:
                set_inputs(t)
            get_outputs(t)

        def update_typed(t: float, h: float) -> None:
            set_inputs(t)
            tc.value = t
            hc.value = h
            s = step_fn(*step_args)
            if s > 1 or terminate_flag.value:
                failed(call, s, t)

        # float64 ports only (the plants): the same calls, inline
        def output(t: float) -> None:
            if feed:
                for a in ins:
                    s = set_fn(*a)
                    if s > 1:
                        fail(set_name, s, t)
            for a in outs:
                s = get_fn(*a)
                if s > 1:
                    fail(get_name, s, t)

        def update(t: float, h: float) -> None:
            for a in ins:
                s = set_fn(*a)
                if s > 1:
                    fail(set_name, s, t)
            tc.value = t
            hc.value = h
            s = step_fn(*step_args)
            if s > 1 or terminate_flag.value:
                failed(call, s, t)

        typed = bool(typed_ins or typed_outs)
        # instance attributes shadowing the methods, removed again by terminate()
        self.__dict__["output"] = output_typed if typed else output
        self.__dict__["update"] = update_typed if typed else update
        # the compiled loop's form of output() and update() above (None: not drivable)
        version = 3 if len(step_args) == 8 else 2

        def loop_failed(function: int, status: int, t: float, h: float, last: float,
                        early: bool) -> NoReturn:
            if function in (_CF_SET, _CF_GET):
                fail(set_name if function == _CF_SET else get_name, status, t)
            tc.value, hc.value = t, h  # what the plain call would have left in its args
            if version == 3:  # and in its flags
                slave.set_last_successful(last, early_return=early)
                terminate_flag.value = function == _CF_TERMINATE
            failed(call, status, t)
            raise FMUError(f"block {self.name!r}: {call.name} failed at t = {t}")

        self._kernel = None if (typed or not call.native) else FmuKernel(
            version=version, instance=int(step_args[0].value),
            functions=(set_fn, get_fn, step_fn),
            inputs=[_run_spec(a) for a in ins], outputs=[_run_spec(a) for a in outs],
            feedthrough=feed, fail=loop_failed,
            post=None if slave.host is None else slave.host.step_post)

    def kernels(self, slots: Slots, *, step: float) -> list[Kernel] | None:
        """The FMU's own functions, called by the compiled loop (None: not drivable)."""
        return None if self._kernel is None else [self._kernel]

    def fmu_form(self, *, step: float) -> FmuForm | None:
        """The FMU itself: its ports its variables, its start values (None: arrays)."""
        groups = [*self._in_groups, *self._out_groups]
        if any(len(variables) != int(np.prod(shape, dtype=int)) for _, variables, shape, _
               in groups) or any(isinstance(v, list) for _, v in self._start):
            return None  # an array variable is no scalar connection of a package
        name = self.name
        return FmuForm(
            components=(FmuComponent(name, self.path,
                                     {v.name: value for v, value in self._start}),),
            inputs={port: tuple(((name, v.name),) for v in variables)
                    for port, variables, _, _ in self._in_groups},
            outputs={port: tuple((name, v.name) for v in variables)
                     for port, variables, _, _ in self._out_groups})

    def details(self) -> dict[str, Any]:
        """Where the FMU ran: ``isolation`` (``process`` or ``none``) and why, the limit.

        ``isolation_reason`` says why (asked for, the policy's rule and the FMU's
        ``generationTool``); ``call_timeout`` (s) only for an isolated FMU. Read after
        :meth:`initialize`.
        """
        if not self._isolation_reason:
            return {}
        entry: dict[str, Any] = {"isolation": "process" if self._isolated else "none",
                                 "isolation_reason": self._isolation_reason}
        if self._isolated is not None:
            entry["call_timeout"] = self._isolated.call_timeout
        return entry

    def host_pid(self) -> int:
        """The process id of the isolated FMU's host (0: in this process, or not started)."""
        return 0 if self._slave is None else self._slave.host_pid()

    def _fail(self, function: str, status: int, t: float) -> NoReturn:
        slave = self._slave
        if slave is None:  # the fast path that calls this is removed with the instance
            raise FMUError(f"block {self.name!r}: {function} returned status "
                           f"{status_label(status)} at t = {t:.10g} s after the instance "
                           "was freed")
        raise slave.error(function, status, t)


def _run_spec(args: tuple) -> tuple:
    """(value references, count of references, address, count of values) of a float run."""
    vrs, n, ptr = args[1:4]
    return (vrs, n.value, ptr.value, args[4].value if len(args) > 4 else n.value)


def _store(view: np.ndarray, values: list) -> None:
    """Write ``values`` (C order) into a typed port's array."""
    if view.ndim == 0:
        view[...] = values[0]
    elif view.dtype == object:
        flat = view.reshape(-1)
        for i, value in enumerate(values):
            flat[i] = value
    else:
        view[...] = np.asarray(values, dtype=view.dtype).reshape(view.shape)


def _convert(block: str, var: ModelVariable, value: Any) -> Any:
    if isinstance(value, list | tuple | np.ndarray):
        return [_convert_one(block, var, v) for v in np.asarray(value, dtype=object).ravel()]
    return _convert_one(block, var, value)


def _convert_one(block: str, var: ModelVariable, value: Any) -> Any:
    try:
        if var.type in ("Real", "Float64", "Float32"):
            return float(value)
        if var.type == "Boolean":
            if isinstance(value, str):
                return {"true": True, "false": False, "1": True, "0": False}[value.lower()]
            return bool(value)
        if var.type == "String":
            return str(value)
        if var.type == "Binary":
            return bytes.fromhex(value) if isinstance(value, str) else bytes(value)
        return int(value)
    except (KeyError, TypeError, ValueError) as exc:
        raise FMUError(f"block {block!r}: {value!r} is not a valid {var.type} for "
                       f"{var.name!r}") from exc
