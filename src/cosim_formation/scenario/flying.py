"""Fly a loaded scenario: build its diagram and run the master inside its flight envelope.

:func:`fly_run` returns the record of the flight (what was recorded up to the failure for a
run that fails part way, marked incomplete); :mod:`cosim_formation.scenario.run` writes it
out, :mod:`cosim_formation.scenario.estimate` flies the same scenario at half the step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.master import Master, Recorder, Result
from cosim_formation.master.observers import Observer, ProgressBar, WallTimeBudget
from cosim_formation.metrics import FlightMetrics, Window
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.report.record import FlightRecord
from cosim_formation.scenario.builder import Flight, build, run_policy
from cosim_formation.scenario.envelope import FlightEnvelope
from cosim_formation.scenario.loader import LoadedScenario


def _record(result: Result, flight: Flight, roles: dict[str, str]) -> FlightRecord:
    signals = {}
    for name, (port, index) in flight.signals.items():
        values = result[port]
        signals[name] = np.ascontiguousarray(values if index is None else values[:, index])
    return FlightRecord(time=result.time, roles=roles, signals=signals)


@dataclass(frozen=True)
class Flown:
    """One flight of a scenario (see :func:`fly_run`).

    Attributes
    ----------
    record : FlightRecord
        The recorded signals (up to the failure for an incomplete run).
    flight : Flight
        The built diagram (its channel holds the link counters).
    wall_time : float
        Seconds the stepping took.
    error : str or None
        None for a complete run, else why it stopped.
    steps : int
        Steps flown (the step of the failure for an incomplete run).
    provenance : dict
        Which path computed each block, and why (the master's provenance, versioned).
    metrics : dict
        The flight metrics from every step flown
        (:meth:`~cosim_formation.metrics.FlightMetrics.result`), whatever was recorded.

    """

    record: FlightRecord
    flight: Flight
    wall_time: float
    error: str | None
    steps: int
    provenance: dict
    metrics: dict


def metrics_for(loaded: LoadedScenario, flight: Flight) -> FlightMetrics:
    """The flight metrics of a scenario: its settle time and its leader's down links."""
    sc = loaded.scenario
    leader = sc.leader.name
    followers = [v.name for v in sc.vehicles if v.role == "follower"]
    stop = sc.simulation.stop_time
    windows = [Window(link.receiver, w.start, stop if w.end is None else min(w.end, stop))
               for link in sc.links if link.sender == leader and link.receiver in followers
               for w in link.down]
    return FlightMetrics(leader=leader, followers=followers,
                         vehicles=[v.name for v in sc.vehicles], ports=flight.signals,
                         settle_time=sc.settle_time, step=sc.simulation.step,
                         windows=windows)


def observers_for(loaded: LoadedScenario, flight: Flight) -> list[Observer]:
    """The observers of a scenario's flight, in order.

    The flight envelope, the flight metrics (after it: a step outside the envelope is not
    counted) and the wall-time budget when ``[simulation] wall_time`` is set.
    """
    sim = loaded.scenario.simulation
    observers: list[Observer] = [FlightEnvelope(
        sim.envelope, flight.signals, [v.name for v in loaded.scenario.vehicles]),
        metrics_for(loaded, flight)]
    if sim.wall_time is not None:
        observers.append(WallTimeBudget(sim.wall_time))
    return observers


def fly_run(loaded: LoadedScenario, *, progress: bool = False,
            policy: ExecutionPolicy | None = None) -> Flown:
    """Build and run a scenario inside its flight envelope.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    progress : bool
        Show a progress bar (tqdm, on stderr).
    policy : ExecutionPolicy, optional
        Which loop steps it and which plant FMUs run in a host process (default: the
        environment's; the scenario's ``[simulation] isolation`` and ``call_timeout``
        take precedence, the vehicles' own keys over those).

    Returns
    -------
    Flown

    """
    sc = loaded.scenario
    policy = run_policy(loaded, policy)
    flight = build(loaded, policy=policy)
    h, stop = sc.simulation.step, sc.simulation.stop_time
    observers = observers_for(loaded, flight)
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=sc.steps, unit="step", desc=loaded.path.stem, leave=False)
        observers.append(ProgressBar(bar, period=max(1, sc.steps // 200)))
    recorder = Recorder(flight.recorded_ports, every=sc.simulation.record_every)
    master = Master(flight.diagram, step=h, recorder=recorder, observers=observers,
                    algorithm=sc.simulation.algorithm, policy=policy)
    error = None
    steps = sc.steps
    start = time.perf_counter()
    try:
        result = master.run(stop)
        flight.ended = result.ended
        if result.end_time is not None:
            steps = round((result.end_time - 0.0) / h)
    except SimulationError as exc:
        result = getattr(exc, "result", None) or master.recorder.result(complete=False)
        error = str(exc)
        steps = int(getattr(exc, "step", 0))
    finally:
        wall = time.perf_counter() - start
    roles: dict[str, str] = {v.name: v.role for v in sc.vehicles}
    provenance = master.provenance.as_dict()
    metrics = next(o for o in observers if isinstance(o, FlightMetrics))
    return Flown(record=_record(result, flight, roles), flight=flight, wall_time=wall,
                 error=error, steps=steps, provenance=provenance,
                 metrics=metrics.result(settle_at_end=flight.ended is not None))


def fly(loaded: LoadedScenario, *, progress: bool = False) -> tuple[FlightRecord, Flight,
                                                                     float, str | None]:
    """:func:`fly_run` as a tuple ``(record, flight, wall_time, error)``.

    For the package's own studies; from Python, :func:`cosim_formation.scenario.fly`
    returns the record with its summary.
    """
    flown = fly_run(loaded, progress=progress)
    return flown.record, flown.flight, flown.wall_time, flown.error
