"""A Model Exchange FMU behind the slave interface: integrated inside the block.

:class:`MESlave2` (FMI 2.0) and :class:`MESlave3` (FMI 3.0) keep the Co-Simulation
slaves' typed values and state, with a do-step that is an
integration from t_k to t_k + h with the inputs held (as the master holds every input
over a step): the states are advanced by scipy's ``LSODA`` (it switches between a stiff and
a non-stiff method by itself; ``RK45``, ``DOP853``, ``BDF``, ``Radau`` may be chosen) at a
relative tolerance of the block's ``tolerance`` (default :data:`RTOL`) and an absolute
tolerance of :data:`ATOL_FACTOR` times it.

Events, as the FMI 2.0 standard describes them for an importer:

- *time events*: the integration stops at the FMU's next event time;
- *state events*: after each accepted integrator step the event indicators are compared
  with their values at the step's start; a sign change (from > 0 to <= 0 or from < 0 to
  >= 0) is located on the integrator's dense output by bisection to :data:`EVENT_TOL`
  (relative to max(1, |t|)), and the event is handled at the end of the bracket where the
  indicator has changed sign;
- *step events*: ``fmi2CompletedIntegratorStep`` asking for event mode;

at each event: enter event mode, ``fmi2NewDiscreteStates`` (``fmi3UpdateDiscreteStates``)
until no new discrete states are needed (at most :data:`MAX_EVENT_ITERATIONS`; event
iteration), then enter continuous-time mode, and the states are read again. An FMU that asks to
terminate in an event ends the run (:class:`~cosim_formation.master.block.EndRun`): after
the step when the event is at its end (t + h), else at t_k.

The block sees the same fast-path interface as for Co-Simulation: ``step_call``
gives a callable with the do-step's calling convention (its ``time`` and ``step`` hold the
communication point and the step; it returns an FMI status).
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Sequence

import numpy as np
from fmpy.fmi2 import FMU2Model, fmi2Real
from fmpy.fmi3 import FMU3Model
from fmpy.model_description import ModelDescription, ModelVariable
from scipy import integrate

from cosim_formation.errors import FMUError
from cosim_formation.fmu.isolation import Isolation
from cosim_formation.fmu.log import FMULog
from cosim_formation.fmu.slave import Slave, Slave2, Slave3, StepCall

#: default relative tolerance of the integration
RTOL = 1e-8
#: absolute tolerance = this times the relative one
ATOL_FACTOR = 1e-2
#: width of the bracket of a located state event, relative to max(1, |t|)
EVENT_TOL = 1e-12
#: most fmi2NewDiscreteStates calls in one event
MAX_EVENT_ITERATIONS = 100
#: the scipy integrators that may be chosen
SOLVERS = ("LSODA", "RK45", "DOP853", "BDF", "Radau")

_P = ctypes.POINTER(fmi2Real)


class _Integrated(Slave):
    """The integration and event handling shared by the FMI 2.0 and 3.0 slaves.

    Parameters
    ----------
    solver : str
        One of :data:`SOLVERS`.
    block, description, unzip_dir, log
        As :class:`~cosim_formation.fmu.slave.Slave`.

    """

    interface = "me"
    #: the fmpy method that returns the state derivatives
    _derivatives = "getDerivatives"
    #: fmi2NewDiscreteStates / fmi3UpdateDiscreteStates: (needed, terminate, ...)
    _discrete_states = "newDiscreteStates"

    def __init__(self, *, block: str, description: ModelDescription, unzip_dir: str,
                 log: FMULog | None = None, solver: str = "LSODA",
                 isolation: Isolation | None = None) -> None:
        super().__init__(block=block, description=description, unzip_dir=unzip_dir, log=log,
                         isolation=isolation)
        if solver not in SOLVERS:
            raise FMUError(f"block {self.block!r}: solver {solver!r}; expected one of "
                           f"{list(SOLVERS)}")
        self.solver = solver
        self.nx = int(self.md.numberOfContinuousStates or len(self.md.derivatives))
        self.nz = int(self.md.numberOfEventIndicators or 0)
        self.rtol = RTOL
        self.time = 0.0
        self.next_event: float | None = None

    # --- life cycle -------------------------------------------------------------------
    def initialize(self, *, t0: float, tolerance: float | None,
                   values: Sequence[tuple[ModelVariable, object]]) -> None:
        """Initialise at ``t0`` (s), settle the initial events, enter continuous time."""
        self.rtol = RTOL if tolerance is None else float(tolerance)
        super().initialize(t0=t0, tolerance=tolerance, values=values)
        self.time = t0
        self._event_iteration(t0)
        self._call(t0, "enterContinuousTimeMode")

    def _event_iteration(self, t: float) -> None:
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, _, _, defined, when = self._call(t, self._discrete_states)
            if terminate:
                self._terminate_requested = True
            if not needed:
                self.next_event = float(when) if defined else None
                return
        raise FMUError(f"block {self.block!r}: {self.prefix} discrete states still need an "
                       f"update after {MAX_EVENT_ITERATIONS} iterations at "
                       f"t = {t:.10g} s")

    # --- evaluation -------------------------------------------------------------------
    def set_continuous_states(self, t: float, x: np.ndarray) -> None:
        """Set the time ``t`` (s) and the continuous states ``x``, shape (nx,)."""
        self._call(t, "setTime", t)
        if self.nx:
            x = np.ascontiguousarray(x, dtype=float)
            self._call(t, "setContinuousStates", x.ctypes.data_as(_P), self.nx)

    def states(self, t: float) -> np.ndarray:
        """The continuous states, shape (nx,)."""
        x = np.zeros(self.nx)
        if self.nx:
            self._call(t, "getContinuousStates", x.ctypes.data_as(_P), self.nx)
        return x

    def _rhs(self, t: float, x: np.ndarray) -> np.ndarray:
        self.set_continuous_states(t, x)
        return self.derivatives(t)

    def derivatives(self, t: float) -> np.ndarray:
        """The state derivatives at the time and states last set, shape (nx,)."""
        dx = np.zeros(self.nx)
        if self.nx:
            self._call(t, self._derivatives, dx.ctypes.data_as(_P), self.nx)
        return dx

    def directional_derivative(self, unknowns: Sequence[int], knowns: Sequence[int],
                               seed: Sequence[float]) -> list[float]:
        """d(unknowns)/d(knowns) along ``seed`` (value references; one value per unknown)."""
        return list(self._call(0.0, "getDirectionalDerivative", unknowns, knowns, seed))

    def _indicators(self, t: float, x: np.ndarray) -> np.ndarray:
        self.set_continuous_states(t, x)
        return self._indicators_here(t)

    def _indicators_here(self, t: float) -> np.ndarray:
        """The event indicators at the time and states last set, shape (nz,)."""
        z = np.zeros(self.nz)
        if self.nz:
            self._call(t, "getEventIndicators", z.ctypes.data_as(_P), self.nz)
        return z

    # --- integration ------------------------------------------------------------------
    def step_call(self) -> StepCall:
        """A do-step that integrates; the same calling convention as the raw one."""
        tc, hc, flag = ctypes.c_double(), ctypes.c_double(), ctypes.c_bool()
        self._terminate_requested = False

        def do_step() -> int:
            self.advance(tc.value, tc.value + hc.value)
            flag.value = self._terminate_requested
            return 0

        return StepCall(do_step, "integration", (), tc, hc, flag, native=False)

    def advance(self, t0: float, t1: float) -> None:
        """Integrate from ``t0`` to ``t1`` (s), handling every event on the way."""
        t, x = t0, self.states(t0)
        while t < t1 - 1e-13 * max(1.0, abs(t1)) and not self._terminate_requested:
            stop = t1
            if self.next_event is not None and t < self.next_event < t1:
                stop = self.next_event
            t, x, event = self._integrate(t, x, stop)
            timed = self.next_event is not None and abs(t - self.next_event) <= 1e-12 * max(
                1.0, abs(t))
            if event or timed:
                x = self._handle_event(t, x)
        self.set_continuous_states(t1 if not self._terminate_requested else t, x)
        self.time = t if self._terminate_requested else t1

    def _integrate(self, t: float, x: np.ndarray,
                   stop: float) -> tuple[float, np.ndarray, bool]:
        """Integrate towards ``stop``; return where it ended and whether at an event."""
        if not self.nx:
            self.set_continuous_states(stop, x)
            return stop, x, self._completed(stop)
        solver_cls = getattr(integrate, self.solver)
        solver = solver_cls(self._rhs, t, x, stop, rtol=self.rtol,
                            atol=self.rtol * ATOL_FACTOR)
        z0 = self._indicators(t, x)
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise FMUError(f"block {self.block!r}: the {self.solver} integration failed "
                               f"at t = {solver.t:.10g} s: {message}")
            tn, xn = solver.t, solver.y.copy()
            self.set_continuous_states(tn, xn)  # once per accepted step: indicators, completed step
            z = self._indicators_here(tn)
            crossed = ((z0 > 0) & (z <= 0)) | ((z0 < 0) & (z >= 0))
            if crossed.any():
                te = self._locate(solver.dense_output(), solver.t_old, tn, z0, crossed)
                xe = solver.dense_output()(te)
                self.set_continuous_states(te, xe)
                return te, xe, True
            if self._completed(tn):
                return tn, xn, True
            z0 = z
        return solver.t, solver.y.copy(), False

    def _completed(self, t: float) -> bool:
        """fmi2CompletedIntegratorStep at the time and states last set."""
        enter, terminate = self._call(t, "completedIntegratorStep")
        if terminate:
            self._terminate_requested = True
        return bool(enter or terminate)

    def _locate(self, dense: Callable[[float], np.ndarray], a: float, b: float,
                z0: np.ndarray, crossed: np.ndarray) -> float:
        """The earliest crossing: the right end of a bisection bracket of width EVENT_TOL."""
        def changed(t: float) -> bool:
            z = self._indicators(t, dense(t))
            return bool((((z0 > 0) & (z <= 0)) | ((z0 < 0) & (z >= 0)))[crossed].any())

        tol = EVENT_TOL * max(1.0, abs(b))
        while b - a > tol:
            mid = 0.5 * (a + b)
            if changed(mid):
                b = mid
            else:
                a = mid
        return b

    def _handle_event(self, t: float, x: np.ndarray) -> np.ndarray:
        self.set_continuous_states(t, x)
        self._call(t, "enterEventMode")
        self._event_iteration(t)
        self._call(t, "enterContinuousTimeMode")
        return self.states(t)

    def _terminated(self, call: StepCall, status: int, t: float) -> bool:
        return bool(call.terminate.value)

    def _last_successful_time(self, call: StepCall) -> float | None:
        return self.time

    def _step_completed(self, call: StepCall, last: float | None, end: float) -> bool:
        """Ended in an event at the end of the step (a time event at t + h)."""
        return Slave._step_completed(self, call, last, end)


class MESlave2(_Integrated, Slave2):
    """An FMI 2.0 Model Exchange instance integrated between communication points."""

    _fmu_type = FMU2Model


class MESlave3(_Integrated, Slave3):
    """An FMI 3.0 Model Exchange instance integrated between communication points."""

    _derivatives = "getContinuousStateDerivatives"
    _discrete_states = "updateDiscreteStates"
    _fmu_type = FMU3Model
