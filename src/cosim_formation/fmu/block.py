"""An FMI 2.0 / 3.0 Co-Simulation FMU as a block of the master.

:class:`FMUBlock` exposes chosen real (Float64) variables of an FMU as ports: by default
every input and every output as a scalar port named after the variable (non-identifier
characters become ``_``); or named groups, e.g. ``outputs={"X": ["x", "vx", ...]}``, as
vector ports whose unit is the tuple of the variables' units. Inputs that are not exposed
keep their start values (set them with ``start``).

Semantics in the master's phases (see :mod:`cosim_formation.master.block`):

- ``initialize(t0)``: extract once, load and instantiate, set the start values, set up the
  experiment, enter and exit initialisation mode;
- ``output(t_k)``: (for an FMU with direct feedthrough, set the inputs first) get the
  outputs straight into the master's signal buffer;
- ``update(t_k, h)``: set the inputs, ``doStep(t_k, h)``;
- ``terminate()``: terminate (when allowed) and always free the instance.

Value references are resolved once; inputs and outputs are moved with one raw
``SetReal``/``GetReal`` call per run of adjacent memory (usually one), with prebuilt
ctypes arguments and no allocation per step. A status worse than ``warning`` raises
:class:`~cosim_formation.errors.FMUError` with the block, the function, the status and the
time. A ``discard`` from ``doStep`` (the FMU could not complete the step) is an error too:
the master has a fixed step and does not retry; the message gives the FMU's last
successful time when it reports one. An FMI 3.0 FMU that asks to terminate the simulation
in ``doStep`` stops the run the same way.
"""

from __future__ import annotations

import ctypes
import os
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from fmpy.model_description import ModelVariable

from cosim_formation.errors import FMUError
from cosim_formation.fmu import extracted
from cosim_formation.fmu.description import (
    REAL_TYPES,
    load_description,
    port_name,
    settable,
    unknown_name_error,
    variable_unit,
    variables_by_name,
)
from cosim_formation.fmu.slave import DISCARD, Slave
from cosim_formation.master.block import Block, Port

PortSpec = Sequence[str] | Mapping[str, str | Sequence[str]] | None


class FMUBlock(Block):
    """An FMU stepped by the master.

    Parameters
    ----------
    name : str
        Block name (also the FMU instance name).
    path : path-like
        The ``.fmu`` file (FMI 2.0 or 3.0, Co-Simulation).
    inputs, outputs : sequence of str or mapping, optional
        Variables to expose: a list of variable names (one scalar port each), or a mapping
        port name -> variable name (a scalar port) or list of variable names (a vector
        port, also for a list of one). Default: all
        real inputs / all real outputs, as scalar ports.
    start : mapping of str to value, optional
        Start values (parameters, inputs, initial values) set before initialisation.
    tolerance : float, optional
        Relative tolerance passed to the FMU's setup (its own default if omitted).
    period : int
        The block steps every ``period`` base steps.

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
    ) -> None:
        self.path = Path(path)
        md = load_description(self.path)
        self.description = md
        self._vars = variables_by_name(md)
        in_groups = self._groups(name, inputs, ("input",), "input")
        out_groups = self._groups(name, outputs, ("output", "local"), "output")
        feed = self._feedthrough(in_groups, out_groups)
        super().__init__(
            name,
            inputs=[self._port(p, vs, vec) for p, vs, vec in in_groups],
            outputs=[self._port(p, vs, vec) for p, vs, vec in out_groups],
            feedthrough=feed,
            period=period,
        )
        self._in_vars = [v for _, vs, _ in in_groups for v in vs]
        self._out_vars = [v for _, vs, _ in out_groups for v in vs]
        self._start = self._start_values(start or {})
        self.tolerance = tolerance
        # extracted once per process and FMU file (see cosim_formation.fmu.extracted)
        once = getattr(md.coSimulation, "canBeInstantiatedOnlyOncePerProcess", False)
        self._unzip, release = extracted.acquire(self.path, shareable=not once)
        self._cleanup = weakref.finalize(self, release)
        self._slave: Slave | None = None
        self.stepper_spec: dict[str, Any] | None = None

    # --- construction helpers ---------------------------------------------------------
    def _groups(self, block: str, spec: PortSpec, causalities: tuple[str, ...],
                what: str) -> list[tuple[str, list[ModelVariable], bool]]:
        md = self.description
        if spec is None:
            chosen = [v for v in md.modelVariables
                      if v.causality == causalities[0] and v.type in REAL_TYPES]
            return [(port_name(v.name), [v], False) for v in chosen]
        items = spec.items() if isinstance(spec, Mapping) else [(port_name(n), n) for n in spec]
        groups = []
        for port, names in items:
            vector = not isinstance(names, str)
            names = list(names) if vector else [names]
            found = []
            for var_name in names:
                var = self._vars.get(var_name)
                if var is None or var.causality not in causalities:
                    raise unknown_name_error(block, var_name, md, what=what,
                                             causalities=causalities)
                if var.type not in REAL_TYPES:
                    raise FMUError(f"block {block!r}: {what} {var_name!r} is {var.type}; "
                                   "only real (Float64) variables can be ports")
                found.append(var)
            groups.append((port, found, vector))
        return groups

    @staticmethod
    def _port(port: str, variables: list[ModelVariable], vector: bool) -> Port:
        units = [variable_unit(v) for v in variables]
        unit: Any = None if any(u is None for u in units) else tuple(units)
        if vector:
            return Port(port, (len(variables),), unit)
        return Port(port, (), None if unit is None else unit[0])

    def _feedthrough(self, in_groups: list, out_groups: list) -> list[str]:
        """Input ports that some exposed output depends on (all, if undeclared)."""
        deps: dict[str, list[ModelVariable] | None] = {
            o.variable.name: o.dependencies for o in self.description.outputs}
        out_names = {v.name for _, vs, _ in out_groups for v in vs}
        feed = []
        for port, variables, _ in in_groups:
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
        self._slave = Slave(block=self.name, description=self.description,
                            unzip_dir=self._unzip)
        self._slave.instantiate()
        self._slave.initialize(t0=t0, tolerance=self.tolerance, values=self._start)
        self._install_fast_path()

    def terminate(self) -> None:
        """Terminate when allowed, then always free the instance."""
        slave, self._slave = self._slave, None
        self.__dict__.pop("output", None)
        self.__dict__.pop("update", None)
        self.stepper_spec = None
        if slave is None:
            return
        try:
            slave.terminate(self.t0)
        finally:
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
        """Return a serialised FMU state (needs canSerializeFMUstate)."""
        fmu = self._require_state_support()
        v3 = self._slave.version == 3
        state = fmu.getFMUState() if v3 else fmu.getFMUstate()
        try:
            return bytes(fmu.serializeFMUState(state) if v3 else fmu.serializeFMUstate(state))
        finally:
            (fmu.freeFMUState if v3 else fmu.freeFMUstate)(state)

    def set_state(self, state: bytes) -> None:
        """Restore a state from :meth:`get_state`."""
        fmu = self._require_state_support()
        v3 = self._slave.version == 3
        fmu_state = fmu.deserializeFMUState(state) if v3 else fmu.deSerializeFMUstate(state)
        try:
            (fmu.setFMUState if v3 else fmu.setFMUstate)(fmu_state)
        finally:
            (fmu.freeFMUState if v3 else fmu.freeFMUstate)(fmu_state)

    def reset(self) -> None:
        """Reset the instance and initialise it again at the run's start time."""
        if self._slave is None:
            raise FMUError(f"block {self.name!r}: reset() needs an initialised instance")
        self._slave.reset(self.t0)
        self._slave.initialize(t0=self.t0, tolerance=self.tolerance, values=self._start)

    def _require_state_support(self) -> Any:
        cs = self.description.coSimulation
        ok = (getattr(cs, "canGetAndSetFMUstate", False)
              and getattr(cs, "canSerializeFMUstate", False))
        if not ok:
            raise FMUError(f"block {self.name!r}: {self.description.modelName} cannot get, "
                           "set and serialise its state")
        if self._slave is None:
            raise FMUError(f"block {self.name!r}: state needs an initialised instance")
        return self._slave.fmu

    # --- fast path --------------------------------------------------------------------
    def _runs(self, variables: list[ModelVariable], views: list[np.ndarray],
              v3: bool, comp: ctypes.c_void_p) -> list[tuple]:
        """Prebuilt argument tuples, one per run of adjacent memory."""
        elements = []
        it = iter(variables)
        for view in views:
            base = view.__array_interface__["data"][0]
            elements += [(base + 8 * i, next(it).valueReference) for i in range(view.size)]
        runs: list[list[tuple[int, int]]] = []
        for addr, vr in elements:
            if runs and runs[-1][-1][0] + 8 == addr:
                runs[-1].append((addr, vr))
            else:
                runs.append([(addr, vr)])
        args = []
        for run in runs:
            vrs = (ctypes.c_uint * len(run))(*[vr for _, vr in run])
            n = ctypes.c_size_t(len(run))
            ptr = ctypes.c_void_p(run[0][0])
            args.append((comp, vrs, n, ptr, n) if v3 else (comp, vrs, n, ptr))
        return args

    def _install_fast_path(self) -> None:
        slave = self._slave
        v3 = slave.version == 3
        p = slave.prefix
        comp = slave.component()
        ins = self._runs(self._in_vars, [self.u[n] for n in self.inputs], v3, comp)
        outs = self._runs(self._out_vars, [self.y[n] for n in self.outputs], v3, comp)
        set_name, get_name, step_name = (f"{p}SetFloat64", f"{p}GetFloat64", f"{p}DoStep") \
            if v3 else (f"{p}SetReal", f"{p}GetReal", f"{p}DoStep")
        set_fn, get_fn, step_fn = (slave.raw(n) for n in (set_name, get_name, step_name))
        self._keep = (ins, outs, self.u, self.y)  # the pointers refer to these buffers
        fail = self._fail
        tc, hc = ctypes.c_double(), ctypes.c_double()
        feed = bool(self.feedthrough)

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

        if v3:
            flags = [ctypes.c_bool() for _ in range(3)] + [ctypes.c_double()]
            terminate_flag = flags[1]
            self._last_successful = flags[3]
            step_args = (comp, tc, hc, ctypes.c_bool(True), *map(ctypes.byref, flags))

            def update(t: float, h: float) -> None:
                for a in ins:
                    s = set_fn(*a)
                    if s > 1:
                        fail(set_name, s, t)
                tc.value = t
                hc.value = h
                s = step_fn(*step_args)
                if s > 1 or terminate_flag.value:
                    fail(step_name, s, t)
        else:
            step_args = (comp, tc, hc, ctypes.c_int(1))

            def update(t: float, h: float) -> None:
                for a in ins:
                    s = set_fn(*a)
                    if s > 1:
                        fail(set_name, s, t)
                tc.value = t
                hc.value = h
                s = step_fn(*step_args)
                if s > 1:
                    fail(step_name, s, t)

        self.output = output
        self.update = update
        # --- hook of cosim_formation.fmu.stepper (one C call per phase for all FMUs) ---
        # what a C loop needs to do output() and update() as above; None: not drivable
        self.stepper_spec = None if feed else {
            "version": slave.version, "instance": comp,
            "functions": (set_fn, get_fn, step_fn), "names": (set_name, get_name, step_name),
            "inputs": [a[1:4] for a in ins], "outputs": [a[1:4] for a in outs]}

    def _fail(self, function: str, status: int, t: float) -> None:
        slave = self._slave
        detail = ""
        if function.endswith("DoStep") and status == DISCARD:
            last = (self._last_successful.value if slave.version == 3
                    else slave.last_successful_time(t))
            when = f" (last successful time {last:.10g} s)" if last is not None else ""
            detail = (f"the FMU could not complete the step{when}; the master's step is "
                      "fixed, so the run stops")
        elif function.endswith("DoStep") and status <= 1:
            detail = "the FMU asked to terminate the simulation"
        raise slave.error(function, status, t, detail)


def _convert(block: str, var: ModelVariable, value: Any) -> Any:
    try:
        if var.type in REAL_TYPES or var.type == "Float32":
            return float(value)
        if var.type == "Boolean":
            if isinstance(value, str):
                return {"true": True, "false": False, "1": True, "0": False}[value.lower()]
            return bool(value)
        if var.type == "String":
            return str(value)
        return int(value)
    except (KeyError, TypeError, ValueError) as exc:
        raise FMUError(f"block {block!r}: {value!r} is not a valid {var.type} for "
                       f"{var.name!r}") from exc
