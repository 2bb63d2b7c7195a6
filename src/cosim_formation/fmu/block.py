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
``terminateSimulation``) ends the run at that communication point, as a complete run
(:class:`~cosim_formation.master.block.EndRun`).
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
from cosim_formation.fmu.log import FMULog
from cosim_formation.fmu.slave import DISCARD, Slave, make_slave, status_label
from cosim_formation.master.block import Block, Port

PortSpec = Sequence[str] | Mapping[str, str | Sequence[str]] | None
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
    ) -> None:
        self.path = Path(path)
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
        self._in_vars = [v for _, vs, _, _ in in_groups for v in vs]
        self._out_vars = [v for _, vs, _, _ in out_groups for v in vs]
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
        self.stepper_spec: dict[str, Any] | None = None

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
        slave = self._reset_parked(t0)
        if slave is None:
            slave = make_slave(block=self.name, description=self.description,
                               unzip_dir=self._unzip, log=self.log,
                               interface=self.interface, solver=self.solver)
            self._slave = slave
            slave.instantiate()
        self._slave = slave
        slave.initialize(t0=t0, tolerance=self.tolerance, values=self._start)
        self._install_fast_path(slave)

    def _reset_parked(self, t0: float) -> Slave | None:
        """A parked instance of this FMU, reset (see :mod:`cosim_formation.fmu.reuse`)."""
        if self._reuse_key is None or not reuse.active():
            return None
        slave = reuse.take(self._reuse_key)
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
        self.stepper_spec = None
        if slave is None:
            return
        parked = False
        try:
            slave.terminate(self.t0)
            parked = slave.worst < DISCARD and self._reuse_key is not None \
                and reuse.park(self._reuse_key, slave)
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
        # --- hook of cosim_formation.fmu.stepper (one C call per phase for all FMUs) ---
        # what a C loop needs to do output() and update() as above; None: not drivable
        self.stepper_spec = None if (feed or typed or not call.native) else {
            "version": 3 if len(step_args) == 8 else 2, "call": call, "slave": slave,
            "functions": (set_fn, get_fn, step_fn), "names": (set_name, get_name),
            "inputs": [_run_spec(a) for a in ins], "outputs": [_run_spec(a) for a in outs]}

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
