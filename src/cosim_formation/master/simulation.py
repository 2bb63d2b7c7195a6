"""The fixed-step master algorithm.

:class:`Master` takes a :class:`~cosim_formation.master.diagram.Diagram`, checks it, lays
every output port into one flat ``float64`` buffer and binds each block to views of it (an
input is a read-only view of its source's slot: the wiring is resolved once, nothing is
looked up or copied per step). A run then follows the block protocol of
:mod:`cosim_formation.master.block`:

- time is t_k = t0 + k*h with a whole step count k, never a running sum;
- at each t_k the blocks due at k write their outputs in feedthrough order, the observers
  due at k look at them (:mod:`cosim_formation.master.observers`; the recorder last), then
  every stateful block due at k advances to t_k + p*h with its inputs held at t_k (Jacobi:
  no update writes a signal, so FMUs and Python blocks all see t_k values);
- a block of period p is due at the steps k with k % p == 0 and holds its outputs between;
- a block that raises :class:`~cosim_formation.master.block.EndRun` in its update at t_k
  ends the run as complete (``Result.ended`` says who, when, why): when it completed its
  step (``EndRun.completed``, an FMU that reached t_k + h and then asked to end the
  simulation) the other updates at t_k are made and the row at t_{k+1} is recorded, the
  last; otherwise the rows end at t_k;
- every block that was started is terminated, also after an error; a failure raises
  :class:`~cosim_formation.errors.SimulationError` naming the block, the phase and the time,
  with the rows recorded until then in its ``result``.

The schedule (which calls are due at k) is precomputed for one hyper-period
L = lcm(periods), so the hot loop only walks prebuilt lists of bound methods. When the
execution policy's engine is ``"compiled"`` (the default, :mod:`cosim_formation.policy`)
and the blocks offer C forms, a Jacobi run takes the compiled step loop instead
(:mod:`cosim_formation.loop`, chosen by :mod:`cosim_formation.master.engine`: the same
step in C; the engine ``"plain"`` keeps this one, its reference); :attr:`Master.provenance`
says which ran, block by block, and why.

That is the default algorithm, ``"jacobi"``. With ``algorithm="gauss-seidel"`` the blocks
advance one after another in the diagram's order instead, each seeing the outputs already
advanced by those before it (:mod:`cosim_formation.master.gauss_seidel`); the observers
look at every step once the whole sweep is done.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from cosim_formation.errors import BlockFailedError, DiagramError, SimulationError
from cosim_formation.loop import CompiledLoop
from cosim_formation.master import engine
from cosim_formation.master.block import Block, EndRun, empty_signal
from cosim_formation.master.diagram import Diagram, Endpoint
from cosim_formation.master.gauss_seidel import SweepPosition, run_sweeps, sweeps
from cosim_formation.master.observers import FiniteCheck, Observer
from cosim_formation.master.recorder import Recorder, Result
from cosim_formation.policy import ExecutionPolicy, default_policy

#: largest hyper-period (lcm of the block periods, in base steps) the schedule accepts
MAX_HYPERPERIOD = 100_000
#: relative tolerance for the stop time to be a whole number of steps
STEP_TOLERANCE = 1e-9
#: the master algorithms: inputs held at t_k for all blocks, or one block after another
ALGORITHMS = ("jacobi", "gauss-seidel")


class Master:
    """Steps a checked diagram with a fixed base step.

    Parameters
    ----------
    diagram : Diagram
        The blocks and their connections; checked here (raises DiagramError).
    step : float
        Base (macro) step h, s; a block of period p runs every p*h.
    recorder : Recorder, optional
        What to record; by default every output at every step. It is an observer, called
        after the others (a row an observer refuses is not recorded); the run's result is
        its rows.
    observers : sequence of Observer
        Watch the run (:mod:`cosim_formation.master.observers`), called in this order.
    check_finite : bool
        Shorthand for one :class:`~cosim_formation.master.observers.FiniteCheck` before
        the given observers: stop the run when a signal is NaN or infinite.
    algorithm : {"jacobi", "gauss-seidel"}
        ``"jacobi"``: every stateful block advances with its inputs at t_k.
        ``"gauss-seidel"``: the blocks advance in the diagram's order (the order they were
        added), each with the outputs of those before it already at t_{k+1}; the diagram
        check refuses an order in which a block comes before one of its feedthrough sources.
    policy : ExecutionPolicy, optional
        Which loop steps the run (default: the environment's,
        :func:`cosim_formation.policy.default_policy`).

    """

    def __init__(
        self,
        diagram: Diagram,
        *,
        step: float,
        recorder: Recorder | None = None,
        observers: Sequence[Observer] = (),
        check_finite: bool = False,
        algorithm: str = "jacobi",
        policy: ExecutionPolicy | None = None,
    ) -> None:
        if algorithm not in ALGORITHMS:
            raise DiagramError(f"master: algorithm {algorithm!r} is not one of {ALGORITHMS}")
        self.algorithm = algorithm
        self.policy = default_policy() if policy is None else policy
        h = float(step)
        if not (math.isfinite(h) and h > 0.0):
            raise DiagramError(
                f"master: the step must be a positive number of seconds, got {step!r}"
            )
        self.step = h
        self.wiring = diagram.check(sequential=algorithm == "gauss-seidel")
        self.blocks: tuple[Block, ...] = self.wiring.blocks
        for block in self.blocks:
            block.held_inputs = algorithm == "jacobi"
            block.policy = self.policy  # e.g. which FMUs run in a host process
        self.recorder = Recorder() if recorder is None else recorder
        self.observers: tuple[Observer, ...] = (
            *((FiniteCheck(),) if check_finite else ()), *observers, self.recorder)
        self.buffer, self.slots = self._bind()
        self.output_names = [f"{b.name}.{p}" for b in self.blocks for p in b.outputs]
        #: what computed the last run, block by block (:mod:`cosim_formation.master.engine`)
        self.provenance = engine.Provenance(asked=self.policy.engine)
        #: wall time of the last run's phases, s: ``start`` (blocks initialised, observers
        #: started, the loop prepared), ``steps`` (the steps), ``stop`` (terminated)
        self.timings: dict[str, float] = {}
        self._hyperperiod()

    @property
    def compiled(self) -> bool:
        """True when the last run stepped in the compiled loop (:mod:`cosim_formation.loop`)."""
        return self.provenance.engine == "compiled"

    # --- set-up -----------------------------------------------------------------------
    def _bind(self) -> tuple[np.ndarray, dict[str, tuple[int, tuple[int, ...]]]]:
        """Lay the float64 outputs into one buffer, give every other output its own array."""
        size = sum(p.size for b in self.blocks for p in b.outputs.values() if p.float64)
        buffer = np.full(size, np.nan)
        slots: dict[str, tuple[int, tuple[int, ...]]] = {}
        self.typed: dict[str, np.ndarray] = {}
        views: dict[Endpoint, np.ndarray] = {}
        offset = 0
        for block in self.blocks:
            for port in block.outputs.values():
                end = Endpoint(block.name, port.name)
                if not port.float64:
                    views[end] = self.typed[str(end)] = empty_signal(port.shape, port.dtype)
                    continue
                views[end] = buffer[offset:offset + port.size].reshape(port.shape)
                slots[str(end)] = (offset, port.shape)
                offset += port.size
        sources = self.wiring.sources
        for block in self.blocks:
            inputs = {}
            for name in block.inputs:
                src = sources[Endpoint(block.name, name)]
                view = views[src].view()
                view.flags.writeable = False
                inputs[name] = view
                if str(src) in self.typed:
                    self.typed[f"{block.name}.{name}"] = self.typed[str(src)]
                else:
                    slots[f"{block.name}.{name}"] = slots[str(src)]
            outputs = {name: views[Endpoint(block.name, name)] for name in block.outputs}
            block.bind(inputs, outputs)
        return buffer, slots

    def _hyperperiod(self) -> int:
        period = math.lcm(*(block.period for block in self.blocks))
        if period > MAX_HYPERPERIOD:
            raise DiagramError(
                f"master: the block periods {sorted({b.period for b in self.blocks})} have a "
                f"hyper-period of {period} steps, more than {MAX_HYPERPERIOD}"
            )
        return period

    def _schedule(self) -> tuple[list, list]:
        """Due calls for each residue k % L, taken after the blocks started.

        The bound ``output`` / ``update`` attributes are read here, once per run, so a
        block may install faster callables for them in :meth:`Block.initialize`.
        """
        residues = range(self._hyperperiod())
        emitting = [b for b in self.blocks if b.emits]
        stateful = [b for b in self.blocks if b.stateful]
        outs = [[b.output for b in emitting if r % b.period == 0] for r in residues]
        upds = [[(b.update, b.period * self.step) for b in stateful if r % b.period == 0]
                for r in residues]
        return outs, upds

    def _steps_to(self, start_time: float, stop_time: float) -> int:
        span = (float(stop_time) - float(start_time)) / self.step
        n = round(span)
        if n < 0 or abs(n - span) > STEP_TOLERANCE * max(1.0, abs(span)):
            raise SimulationError(
                f"master: stop time {stop_time!r} s is not start time {start_time!r} s plus a "
                f"whole number of steps of {self.step!r} s"
            )
        return n

    # --- run --------------------------------------------------------------------------
    def run(self, stop_time: float, *, start_time: float = 0.0) -> Result:
        """Run from ``start_time`` to ``stop_time`` (s).

        Returns
        -------
        Result
            The recorded signals (``complete`` True).

        Raises
        ------
        SimulationError
            When a block fails; ``.result`` holds the rows recorded before the failure,
            ``.block``, ``.phase`` and ``.time`` say where it happened.

        """
        n = self._steps_to(start_time, stop_time)
        t0 = float(start_time)
        recorder = self.recorder
        every = recorder.every
        recorder.attach(self.buffer, self.slots, t0=t0, h=self.step,
                        expected_rows=n // every + 1, default=self.output_names,
                        typed=self.typed)
        self.buffer.fill(np.nan)
        self.ended: EndRun | None = None
        started: list[Block] = []
        watching: list[Observer] = []
        self._reached = (0, t0)
        self.timings = {}
        clock = time.perf_counter()
        try:
            for block in self.blocks:
                started.append(block)
                try:
                    block.start(t0)
                except Exception as exc:
                    raise _failure(block, "initialize", t0, 0, exc, recorder) from exc
            self._outs, self._upds = self._schedule()
            for observer in self.observers:
                watching.append(observer)
                try:
                    observer.start(self, t0, n)
                except Exception as exc:
                    raise _failure(None, "observe", t0, 0, exc, recorder) from exc
            loop, self.provenance = engine.choose(self)
            self.timings["start"] = time.perf_counter() - clock
            if loop is not None:
                self._compiled_loop(loop, n, t0, recorder)
            elif self.algorithm == "jacobi":
                self._loop(t0, n, recorder)
            else:
                self._sweep_loop(t0, n, recorder)
            self.timings["steps"] = time.perf_counter() - clock - self.timings["start"]
        except BaseException as exc:
            _finish(watching, "stop", (*self._reached, exc), exc)
            _finish(reversed(started), "terminate", (), exc)  # the last started first
            raise
        problems = _finish(watching, "stop", (*self._reached, None), None)
        failed = _finish(reversed(started), "terminate", (), None)
        if failed:
            raise SimulationError("; ".join(failed))
        self.timings["stop"] = (time.perf_counter() - clock - self.timings["start"]
                                - self.timings["steps"])
        if problems:
            raise SimulationError("; ".join(problems))
        if self.ended is not None:  # the last row is the time the run ended at
            return recorder.result(ended=self.ended.reason, end_time=self._reached[1])
        return recorder.result()

    def _loop(self, t0: float, n: int, recorder: Recorder) -> None:
        h = self.step
        each = [o.step for o in self.observers if o.period == 1]
        some = [(o.step, o.period) for o in self.observers if o.period > 1]
        outs, upds = self._outs, self._upds
        period = len(outs)
        k = 0
        t = t0
        phase = "output"
        f = None
        ending: EndRun | None = None  # a block ended the run after completing its step
        try:
            for k in range(n + 1):
                t = t0 + k * h
                r = k % period
                phase = "output"
                for f in outs[r]:
                    f(t)
                phase = "observe"
                for f in each:
                    f(k, t)
                for f, every in some:
                    if k % every == 0:
                        f(k, t)
                if k == n or ending is not None:
                    break
                phase = "update"
                for f, hh in upds[r]:
                    try:
                        f(t, hh)
                    except EndRun as end:
                        if not end.completed:
                            raise
                        ending = ending or end  # the step goes on, its row is recorded
            self.ended = ending
        except EndRun as end:
            self.ended = end
        except Exception as exc:
            self._reached = (k, t)
            block = self._culprit(phase, f)
            raise _failure(block, phase, t, k, exc, recorder) from exc
        self._reached = (k, t)

    def _compiled_loop(self, loop: CompiledLoop, n: int, t0: float, recorder: Recorder
                       ) -> None:
        """Run the steps in the compiled loop; fail, or end, as :meth:`_loop` does."""
        try:
            loop.run(t0, n)
        except EndRun as end:
            self.ended = end
        except Exception as exc:
            k, t = self._reached = loop.reached
            raise _failure(loop.culprit, loop.phase, t, k, exc, recorder) from exc
        self._reached = loop.reached

    def _sweep_loop(self, t0: float, n: int, recorder: Recorder) -> None:
        """Gauss-Seidel: outputs at t_0 as in Jacobi, then one sweep per step."""
        each = [o.step for o in self.observers if o.period == 1]
        some = [(o.step, o.period) for o in self.observers if o.period > 1]
        plan = sweeps(self.blocks, step=self.step, period=len(self._outs))
        where = SweepPosition()
        h = self.step

        def after_sweep(k: int) -> None:
            t = t0 + k * h
            self._reached = (k, t)
            for g in each:
                g(k, t)
            for g, every in some:
                if k % every == 0:
                    g(k, t)

        f = None
        try:
            for f in self._outs[0]:
                f(t0)
            f = None
            after_sweep(0)
            run_sweeps(plan, t0=t0, h=h, n=n, after_sweep=after_sweep, where=where)
        except EndRun as end:  # rows up to t_k, or t_{k+1} after a completed step, as Jacobi
            self.ended = end
            self._reached = (where.k, where.time)
        except Exception as exc:
            if f is not None:
                block, phase, t, k = self._culprit("output", f), "output", t0, 0
            else:
                block, phase, t, k = where.block, where.phase, where.time, where.k
            self._reached = (k, t)
            raise _failure(block, phase, t, k, exc, recorder) from exc

    def _culprit(self, phase: str, fn: object) -> Block | None:
        """Find the block whose ``output`` or ``update`` is the call ``fn`` that raised.

        A bound method equals the others of its function and block, and only those.
        """
        if phase not in ("output", "update"):
            return None
        return next((b for b in self.blocks if getattr(b, phase) == fn), None)


def _failure(
    block: Block | None, phase: str, t: float, k: int, exc: Exception, recorder: Recorder
) -> BlockFailedError:
    result = recorder.result(complete=False)
    last = f"up to t = {result.time[-1]:.10g} s" if len(result) else "no rows"
    where = "the run stopped" if block is None else f"block {block.name!r} failed in {phase}()"
    return BlockFailedError(
        f"{where} at t = {t:.10g} s (step {k}): {exc}; "
        f"the result recorded so far ({len(result)} rows, {last}) is in this error's .result",
        result=result, block=None if block is None else block.name, phase=phase, time=t, step=k,
    )


def _finish(items: Iterable[Any], phase: str, args: tuple,
            running: BaseException | None) -> list[str]:
    """Call the method ``phase`` of every item with ``args``, also after a failure.

    The items are the observers (``stop``) or the blocks (``terminate``). Returns the
    failures, each also noted on ``running`` when a run is failing.
    """
    problems = []
    for item in items:
        try:
            getattr(item, phase)(*args)
        except Exception as exc:  # keep stopping and freeing the others
            who = f"block {item.name!r}" if isinstance(item, Block) else \
                f"observer {type(item).__name__}"
            problems.append(f"{who} failed in {phase}(): {exc}")
            if running is not None:
                running.add_note(problems[-1])
    return problems


def simulate(
    diagram: Diagram,
    *,
    step: float,
    stop_time: float,
    start_time: float = 0.0,
    recorder: Recorder | None = None,
    algorithm: str = "jacobi",
    policy: ExecutionPolicy | None = None,
) -> Result:
    """Check ``diagram``, run it from ``start_time`` to ``stop_time`` (s) and return the result."""
    return Master(diagram, step=step, recorder=recorder, algorithm=algorithm,
                  policy=policy).run(stop_time, start_time=start_time)

