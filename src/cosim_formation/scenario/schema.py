"""The scenario schema: what a formation flight is made of, validated whole (pydantic v2).

Every table forbids unknown keys and every value has a strict type (a number is a TOML
integer or float, never a string or a boolean; NaN and infinity are refused). Units are SI
throughout: m, s, kg, N, rad/s^2, m/s, Hz. The tables (see ``scenarios/*.toml``):

- ``[[vehicles]]``: ``name``, ``role`` (``"leader"`` / ``"follower"``), ``plant`` (an FMU
  file), ``mass`` (kg), ``position`` (initial x, y, z, m), optional ``parameters`` (start
  values of other FMU variables), ``tolerance`` (the FMU's integrator tolerance),
  ``plant_map`` (the plant's own names, gains and offsets:
  :mod:`cosim_formation.fmu.plant_map`), ``isolation`` (``"process"``: the plant FMU in a
  host process of its own, ``"none"``: in this process; the ``[simulation] isolation``
  rule when omitted) and ``call_timeout`` (s: the time limit of one FMI call of an
  isolated plant; refused for a plant in this process);
- ``[command]``: ``x``, ``y``, ``z``: lists of terms added together, each a table with
  ``kind`` = ``"step"`` (value, start, duration), ``"ramp"`` (slope, start, stop),
  ``"sine"`` (amplitude, omega, phase, bias, start) or ``"waypoints"`` (times, points);
- ``[formation]``: ``separation`` (follower -> [x, y, z] from the leader, m) and
  ``[[formation.switches]]`` (``time``, ``separation`` of the followers that change);
- ``[[disturbances.input]]`` (``vehicle``, ``value`` per channel u1..u4, ``start``,
  optional ``duration``) and ``[[disturbances.output]]`` (``vehicle``, ``value`` on x, y, z
  in m, ``start``, optional ``duration``); a start or duration is one number or one per
  channel / axis;
- ``[[noise]]``: ``vehicle``, ``sigma`` (standard deviation of the measured x, y, z, m),
  ``bias`` (m; zero when omitted), ``seed`` (the ``[simulation] seed`` when omitted):
  seeded Gaussian white noise and a bias on what the vehicle's controller and the channel
  see of its position (:mod:`cosim_formation.blocks.noise`); none when omitted;
- ``[[links]]``: ``sender``, ``receiver``, ``delay_states``, ``delay_outputs`` (s),
  ``down`` (windows ``{start, end}``; no end: down to the end), ``loss`` (probability),
  ``rate`` (Hz; every step when omitted); ``[channel]``: ``relay``
  (``"newest"``/``"shortest"``/``"none"``);
- ``[design]``: ``method`` (``"paper"``: eq. (2); ``"from-plant"``: each plant FMU
  linearised about hover), ``leader_method`` (``"per-axis"``, ``"appendix"``,
  ``"tits-yang"``), ``leader_poles``, ``Q``, ``R``, ``g``, ``leader_mass``,
  ``follower_mass`` (the keys of ``cosim-formation analyze``; the paper's design when
  omitted; the design masses default to each vehicle's mass), ``compensation``
  (``"none"``/``"velocity"``/``"model"``: how the followers use the leader's delayed data;
  a follower vehicle's own ``compensation`` key overrides it);
- ``[simulation]``: ``step``, ``stop_time`` (a whole number of steps), ``seed``, ``record``
  (``vehicle.signal`` names for timeseries.csv, those of the registered block kinds of
  :mod:`cosim_formation.scenario.kinds`, checked by the loader; all when omitted), ``record_every``
  (record the steps k with k % N == 0; 1 when omitted: every step; the summary's metrics
  are computed from every step flown, whatever is recorded);
  ``envelope`` (``[simulation.envelope]``: ``position`` m, ``speed`` m/s, ``attitude`` rad,
  ``inputs``; see :class:`Envelope`), ``wall_time`` (s; a budget, none when omitted),
  ``algorithm`` (``"jacobi"``, the default: every block advances with its inputs at t_k;
  ``"gauss-seidel"``: the blocks advance one after another in the diagram's order, see
  docs/accuracy.md), ``isolation`` (which plant FMUs without their own ``isolation`` run
  in a host process: ``"foreign"``, those this package did not build, ``"all"``,
  ``"none"``; the environment's ``COSIM_FORMATION_ISOLATION``, else ``"foreign"``, when
  omitted) and ``call_timeout`` (s, the default time limit of one FMI call of an
  isolated plant; 60 when omitted);
- ``[report]``: ``settle_time`` (s; the formation error statistics start there).
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from cosim_formation.limits import MAX_STEPS, MAX_TIME, MAX_VALUE, MIN_STEP

#: relative tolerance of "a whole number of steps"
WHOLE_STEPS = 1e-9
#: vehicle names taken by the diagram's own blocks (``followers__ctrl``, ``channel``, ...)
RESERVED_NAMES = ("channel", "command", "formation", "followers", "progress", "inputs")
#: the flight envelope's bounds when [simulation.envelope] leaves them out
DEFAULT_ENVELOPE = {"position": 1e4, "speed": 1e3, "attitude": 2 * math.pi, "inputs": 1e4}
#: the formation-error statistics start here when [report] settle_time is left out, s
DEFAULT_SETTLE_TIME = 20.0

Name = Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*$", max_length=40)]
#: any value (a level, a gain, a slope): finite, |x| <= MAX_VALUE
Number = Annotated[float, Field(ge=-MAX_VALUE, le=MAX_VALUE)]
#: a time or a rate of change: 0 to MAX_TIME
NonNegative = Annotated[float, Field(ge=0.0, le=MAX_TIME)]
#: a duration or a time after the start: above 0, at most MAX_TIME
Positive = Annotated[float, Field(gt=0.0, le=MAX_TIME)]
#: a mass, kg
Mass = Annotated[float, Field(ge=1e-6, le=1e6)]
Vec3 = Annotated[list[Number], Field(min_length=3, max_length=3)]
Vec4 = Annotated[list[Number], Field(min_length=4, max_length=4)]

class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False,
                              frozen=True, defer_build=True)

    def __setattr__(self, name: str, value: Any) -> None:
        """A scenario is never changed in place: say how to make a changed one."""
        from cosim_formation.errors import ScenarioError

        raise ScenarioError(
            f"{type(self).__name__}.{name}: a scenario cannot be changed in place; "
            "loaded.with_changes({'table.key': value}) returns a changed one, validated "
            "(docs/python.md)")


def ordered(later: str, earlier: str, *, word: str = "after") -> Any:
    """A model validator: the key ``later`` must be above ``earlier`` when both are given."""

    def check(table: Any) -> Any:
        low, high = getattr(table, earlier), getattr(table, later)
        if low is not None and high is not None and not high > low:
            raise ValueError(f"{later} ({high}) must be {word} {earlier} ({low})")
        return table

    return model_validator(mode="after")(check)


#: delay compensation modes (see cosim_formation.control.compensation)
Compensation = Literal["none", "velocity", "model"]
#: where one plant FMU runs (cosim_formation.fmu.isolation)
Isolation = Literal["process", "none"]
#: which plant FMUs run in a host process (cosim_formation.policy.ISOLATIONS)
IsolationRule = Literal["foreign", "all", "none"]
#: signals of a follower that compensates the delay: the leader's position it predicts
PREDICTION_SIGNALS = ("leader_pred_x", "leader_pred_y", "leader_pred_z")


# --- vehicles -------------------------------------------------------------------------
class Vehicle(_Table):
    """One quadcopter: its plant FMU, mass and initial position."""

    name: Name
    role: Literal["leader", "follower"]
    plant: Annotated[str, Field(min_length=1)]
    mass: Mass
    position: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    parameters: dict[Name, Number] = Field(default_factory=dict)
    tolerance: Annotated[float, Field(gt=0.0, le=1.0)] | None = None
    compensation: Compensation | None = None
    plant_map: dict[str, Any] | None = None
    isolation: Isolation | None = None
    call_timeout: Positive | None = None

    @model_validator(mode="after")
    def _plant_checks(self) -> Vehicle:
        self.mapping()  # a plant_map that is not a valid mapping raises here
        if self.isolation == "none" and self.call_timeout is not None:
            raise ValueError("call_timeout cannot be enforced for a plant that runs in this "
                             'process (isolation = "none"); leave one of them out')
        return self

    def mapping(self) -> Any:
        """The vehicle's :class:`~cosim_formation.fmu.plant_map.PlantMap`, or None."""
        if self.plant_map is None:
            return None
        from cosim_formation.fmu.plant_map import PlantMap  # no fmpy import

        return PlantMap.from_table(self.plant_map, where="plant_map")


# --- command terms --------------------------------------------------------------------
class StepTerm(_Table):
    """``value`` from ``start`` on (a pulse of ``duration`` s when given)."""

    kind: Literal["step"]
    value: Number
    start: NonNegative = 0.0
    duration: Positive | None = None


class RampTerm(_Table):
    """``slope * (t - start)`` from ``start`` on, held from ``stop`` on."""

    kind: Literal["ramp"]
    slope: Number
    start: NonNegative = 0.0
    stop: NonNegative | None = None

    _stop_after_start = ordered("stop", "start")


class SineTerm(_Table):
    """``bias + amplitude * sin(omega (t - start) + phase)`` from ``start`` on."""

    kind: Literal["sine"]
    amplitude: Number
    omega: NonNegative
    phase: Number = 0.0
    bias: Number = 0.0
    start: NonNegative = 0.0


class WaypointsTerm(_Table):
    """Piecewise-linear through (times[i], points[i]), held before and after."""

    kind: Literal["waypoints"]
    times: Annotated[list[NonNegative], Field(min_length=1)]
    points: Annotated[list[Number], Field(min_length=1)]

    @model_validator(mode="after")
    def _same_length_increasing(self) -> WaypointsTerm:
        if len(self.times) != len(self.points):
            raise ValueError(f"times ({len(self.times)}) and points ({len(self.points)}) "
                             "must have the same length")
        if any(b <= a for a, b in itertools.pairwise(self.times)):
            raise ValueError("times must increase strictly")
        return self


Term = Annotated[StepTerm | RampTerm | SineTerm | WaypointsTerm, Field(discriminator="kind")]


class Command(_Table):
    """The leader's command along each axis: a sum of terms (zero when empty)."""

    x: list[Term] = Field(default_factory=list)
    y: list[Term] = Field(default_factory=list)
    z: list[Term] = Field(default_factory=list)


# --- formation ------------------------------------------------------------------------
class Switch(_Table):
    """From ``time`` on, the followers named in ``separation`` take new separations."""

    time: Positive
    separation: dict[Name, Vec3]


class Formation(_Table):
    """Separation of each follower from the leader (m), and switches of the geometry."""

    separation: dict[Name, Vec3] = Field(default_factory=dict)
    switches: list[Switch] = Field(default_factory=list)

    @model_validator(mode="after")
    def _increasing(self) -> Formation:
        times = [s.time for s in self.switches]
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"switch times must increase strictly, got {times}")
        return self


# --- disturbances ---------------------------------------------------------------------
class InputDisturbance(_Table):
    """Added to the plant inputs u1 (N), u2, u3, u4 (rad/s^2) from ``start`` on."""

    vehicle: Name
    value: Vec4
    start: NonNegative | Annotated[list[NonNegative], Field(min_length=4, max_length=4)] = 0.0
    duration: Positive | Annotated[list[Positive], Field(min_length=4, max_length=4)] | None \
        = None


class OutputDisturbance(_Table):
    """Added to the position outputs x, y, z (m) from ``start`` on: a step, or a pulse."""

    vehicle: Name
    value: Vec3
    start: NonNegative | Annotated[list[NonNegative], Field(min_length=3, max_length=3)] = 0.0
    duration: Positive | Annotated[list[Positive], Field(min_length=3, max_length=3)] | None \
        = None


class Disturbances(_Table):
    """Input and output disturbances (any number of each; they add up)."""

    input: list[InputDisturbance] = Field(default_factory=list)
    output: list[OutputDisturbance] = Field(default_factory=list)


class Noise(_Table):
    """Measurement noise of one vehicle: Gaussian white noise and a bias on x, y, z (m)."""

    vehicle: Name
    sigma: Annotated[list[Annotated[float, Field(ge=0.0, le=MAX_VALUE)]],
                     Field(min_length=3, max_length=3)]
    bias: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    seed: Annotated[int, Field(ge=0, lt=2**63)] | None = None


# --- communication --------------------------------------------------------------------
class Window(_Table):
    """A time window [start, end) in s; no end: until the end of the run."""

    start: NonNegative
    end: Positive | None = None

    _ordered = ordered("end", "start")


class LinkSpec(_Table):
    """A directed link: the sender's states and outputs reach the receiver."""

    sender: Name
    receiver: Name
    delay_states: NonNegative = 0.0
    delay_outputs: NonNegative = 0.0
    down: list[Window] = Field(default_factory=list)
    loss: Annotated[float, Field(ge=0.0, le=1.0)] = 0.0
    rate: Annotated[float, Field(ge=1e-6, le=1e9)] | None = None


class ChannelOptions(_Table):
    """How the channel relays a vehicle's data."""

    relay: Literal["newest", "shortest", "none"] = "newest"


# --- design, simulation, report -------------------------------------------------------
Pole = Number | Annotated[list[Number], Field(min_length=2, max_length=2)]


class Design(_Table):
    """Controller design; the paper's (Appendix) for every key left out.

    ``method``: ``"paper"`` designs on the model of eq. (2); ``"from-plant"`` on each
    vehicle's plant FMU linearised about hover (its Model Exchange interface).
    ``leader_method``: how the leader's gain is made (``design_leader``): ``"per-axis"``
    the unique per-chain placement, ``"appendix"`` the paper's printed gain (no
    ``leader_poles`` then), ``"tits-yang"`` python-control's ``place``.
    ``compensation``: how the followers use the leader's delayed data (``"none"``: as
    received; ``"velocity"``: extrapolated at constant velocity over its age; ``"model"``:
    predicted with the leader's closed loop and command); a follower's own
    ``compensation`` key overrides it.
    """

    method: Literal["paper", "from-plant"] = "paper"
    leader_method: Literal["per-axis", "appendix", "tits-yang"] = "per-axis"
    compensation: Compensation = "none"
    leader_poles: Annotated[list[Pole], Field(min_length=12, max_length=12)] | None = None
    Q: list[Number] | list[list[Number]] | None = None
    R: list[Number] | list[list[Number]] | None = None
    g: Annotated[float, Field(gt=0.0, le=1e3)] = 9.81
    leader_mass: Mass | None = None
    follower_mass: Mass | None = None

    @model_validator(mode="after")
    def _weights(self) -> Design:
        problems = [p for key, strict in (("Q", False), ("R", True))
                    if (p := _weight_problem(key, getattr(self, key), strict=strict))]
        if problems:
            raise ValueError("; ".join(problems))
        return self


def _weight_problem(key: str, value: list | None, *, strict: bool) -> str | None:
    """Why a Q or R weight is not a diagonal or a square symmetric (semi-)definite matrix."""
    if value is None or not value or not isinstance(value[0], list):
        if value is not None and any(v < 0 or (strict and v == 0) for v in value):
            return (f"{key}: a diagonal needs entries {'> 0' if strict else '>= 0'} (found "
                    f"{min(value)})")
        return None
    n = len(value)
    lengths = sorted({len(row) for row in value})
    if lengths != [n]:
        return (f"{key}: rows of lengths {lengths} in a {n}-row matrix (allowed: a list of "
                f"numbers, its diagonal, or {n} rows of {n} numbers)")
    import numpy as np

    matrix = np.array(value, dtype=float)
    if not np.allclose(matrix, matrix.T, rtol=1e-9, atol=1e-12):
        return f"{key}: the matrix is not symmetric"
    low = float(np.linalg.eigvalsh(matrix).min())
    tol = 1e-12 * max(1.0, float(np.abs(matrix).max()))
    if low < -tol or (strict and low <= tol):
        return (f"{key}: the matrix must be positive {'definite' if strict else 'semi-definite'}"
                f" (smallest eigenvalue {low:.3g})")
    return None


class Envelope(_Table):
    """Bounds on every vehicle (see :mod:`cosim_formation.scenario.envelope`).

    ``position``: |x|, |y|, |z| in m; ``speed``: |vx|, |vy|, |vz| in m/s; ``attitude``:
    |psi|, |theta|, |phi| in rad; ``inputs``: |u1| in N and |u2|, |u3|, |u4| in rad/s^2.
    """

    position: Annotated[float, Field(gt=0.0, le=1e12)] = DEFAULT_ENVELOPE["position"]
    speed: Annotated[float, Field(gt=0.0, le=1e12)] = DEFAULT_ENVELOPE["speed"]
    attitude: Annotated[float, Field(gt=0.0, le=1e12)] = DEFAULT_ENVELOPE["attitude"]
    inputs: Annotated[float, Field(gt=0.0, le=1e12)] = DEFAULT_ENVELOPE["inputs"]


class Simulation(_Table):
    """Fixed step, stop time, seed, signals to write, limits, master algorithm."""

    step: Annotated[float, Field(ge=MIN_STEP, le=MAX_TIME)] = 0.01
    stop_time: Annotated[float, Field(gt=0.0, le=MAX_TIME)]
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    record: list[str] | None = None
    record_every: Annotated[int, Field(ge=1, le=MAX_STEPS)] = 1
    envelope: Envelope = Field(default_factory=Envelope)
    wall_time: Annotated[float, Field(gt=0.0, le=MAX_TIME)] | None = None
    algorithm: Literal["jacobi", "gauss-seidel"] = "jacobi"
    isolation: IsolationRule | None = None
    call_timeout: Positive | None = None


class Report(_Table):
    """Options of the summary.

    ``settle_time`` (s): the formation-error statistics start there; when left out, at
    20 s or at the last recorded step of a shorter run; given, it must not be later than
    the last recorded step (so that a complete run has every statistic).
    """

    settle_time: Annotated[float, Field(ge=0.0, le=MAX_TIME)] | None = None


class Scenario(_Table):
    """A whole formation flight."""

    title: str = ""
    description: str = ""
    vehicles: Annotated[list[Vehicle], Field(min_length=1)]
    command: Command = Field(default_factory=Command)
    formation: Formation = Field(default_factory=Formation)
    disturbances: Disturbances = Field(default_factory=Disturbances)
    noise: list[Noise] = Field(default_factory=list)
    links: list[LinkSpec] = Field(default_factory=list)
    channel: ChannelOptions = Field(default_factory=ChannelOptions)
    design: Design = Field(default_factory=Design)
    simulation: Simulation
    report: Report = Field(default_factory=Report)

    @property
    def leader(self) -> Vehicle:
        """The one vehicle with role leader."""
        return next(v for v in self.vehicles if v.role == "leader")

    @property
    def followers(self) -> list[Vehicle]:
        """The vehicles with role follower, in file order."""
        return [v for v in self.vehicles if v.role == "follower"]

    @property
    def steps(self) -> int:
        """Number of steps of the run."""
        return round(self.simulation.stop_time / self.simulation.step)

    @property
    def last_recorded_time(self) -> float:
        """Time of the last recorded step, s."""
        every = self.simulation.record_every
        return (self.steps // every) * every * self.simulation.step

    @property
    def settle_time(self) -> float:
        """Start of the formation-error statistics, s (see :class:`Report`)."""
        if self.report.settle_time is not None:
            return self.report.settle_time
        return min(DEFAULT_SETTLE_TIME, self.last_recorded_time)

    def vehicle(self, name: str) -> Vehicle:
        """The vehicle called ``name``."""
        return next(v for v in self.vehicles if v.name == name)

    def compensation(self, name: str) -> str:
        """The delay compensation of follower ``name`` (its own key, else ``[design]``)."""
        own = self.vehicle(name).compensation
        return self.design.compensation if own is None else own

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        problems = [*self._vehicle_problems(), *self._formation_problems(),
                    *self._disturbance_problems(), *self._link_problems(),
                    *self._simulation_problems()]
        if problems:
            raise ValueError("\n".join(problems))
        return self

    def _vehicle_problems(self) -> list[str]:
        names = [v.name for v in self.vehicles]
        problems = [f"vehicles: name {n!r} is used twice" for n in sorted(set(names))
                    if names.count(n) > 1]
        problems += [f"vehicles[{i}].name: {v.name!r} is the name of an internal block "
                     f"(not allowed: {', '.join(RESERVED_NAMES)})"
                     for i, v in enumerate(self.vehicles) if v.name.lower() in RESERVED_NAMES]
        leaders = [v.name for v in self.vehicles if v.role == "leader"]
        if len(leaders) != 1:
            problems.append(f"vehicles: exactly one must have role 'leader', found {leaders}")
        problems += [f"vehicles[{i}].compensation: {v.name!r} is the leader; only a follower "
                     "compensates the delay of the leader's data"
                     for i, v in enumerate(self.vehicles)
                     if v.role == "leader" and v.compensation is not None]
        return problems

    def _unknown(self, key: str, name: str) -> list[str]:
        """The problem of ``key`` when no vehicle is called ``name`` (none when one is)."""
        names = [v.name for v in self.vehicles]
        return [] if name in names else [f"{key}: unknown vehicle {name!r} (vehicles: {names})"]

    def _formation_problems(self) -> list[str]:
        followers = {v.name for v in self.vehicles if v.role == "follower"}
        given = set(self.formation.separation)
        problems = []
        if followers - given:
            problems.append(f"formation.separation: missing followers "
                            f"{sorted(followers - given)} (followers: {sorted(followers)})")
        tables = {"formation.separation": given, **{
            f"formation.switches[{i}].separation": set(switch.separation)
            for i, switch in enumerate(self.formation.switches)}}
        return problems + [f"{key}: {sorted(names - followers)} are not followers (allowed: "
                           f"{sorted(followers)})" for key, names in tables.items()
                           if names - followers]

    def _disturbance_problems(self) -> list[str]:
        problems = [p for kind in ("input", "output")
                    for i, item in enumerate(getattr(self.disturbances, kind))
                    for p in self._unknown(f"disturbances.{kind}[{i}].vehicle", item.vehicle)]
        seen: set[str] = set()
        for i, item in enumerate(self.noise):
            unknown = self._unknown(f"noise[{i}].vehicle", item.vehicle)
            problems += unknown
            if not unknown and item.vehicle in seen:
                problems.append(f"noise[{i}].vehicle: {item.vehicle!r} has noise twice (one "
                                "[[noise]] table per vehicle)")
            seen.add(item.vehicle)
        return problems

    def noise_of(self, name: str) -> Noise | None:
        """The measurement noise of vehicle ``name`` (None: none)."""
        return next((n for n in self.noise if n.vehicle == name), None)

    def _link_problems(self) -> list[str]:
        problems = []
        seen = set()
        for i, link in enumerate(self.links):
            problems += [p for end in ("sender", "receiver")
                         for p in self._unknown(f"links[{i}].{end}", getattr(link, end))]
            if link.sender == link.receiver:
                problems.append(f"links[{i}]: sender and receiver are both {link.sender!r}")
            pair = (link.sender, link.receiver)
            if pair in seen:
                problems.append(f"links[{i}]: a second link {link.sender} -> {link.receiver}")
            seen.add(pair)
        if problems or not any(v.role == "leader" for v in self.vehicles):
            return problems
        reach = self._reachable_from_leader()
        for f in self.followers:
            if f.name not in reach:
                problems.append(f"links: no link brings the leader's data to {f.name!r} "
                                f"(add a link with sender = {self.leader.name!r} and "
                                f"receiver = {f.name!r})")
        return problems

    def _reachable_from_leader(self) -> set[str]:
        leader = self.leader.name
        direct = {k.receiver for k in self.links if k.sender == leader}
        if self.channel.relay == "none":
            return direct
        reach, frontier = set(direct), list(direct)
        while frontier:
            node = frontier.pop()
            for k in self.links:
                if k.sender == node and k.receiver not in reach and k.receiver != leader:
                    reach.add(k.receiver)
                    frontier.append(k.receiver)
        return reach

    def _simulation_problems(self) -> list[str]:
        sim = self.simulation
        problems = []
        span = sim.stop_time / sim.step
        if abs(span - round(span)) > WHOLE_STEPS * max(1.0, span):
            problems.append(
                f"simulation.stop_time: {sim.stop_time} s is not a whole number of steps "
                f"of {sim.step} s (allowed: a multiple of simulation.step, e.g. "
                f"{max(1, round(span)) * sim.step:.10g} s)")
        elif round(span) < 1:
            problems.append(f"simulation.stop_time: {sim.stop_time} s is shorter than one "
                            f"step of {sim.step} s (allowed: at least {sim.step} s)")
        elif span > MAX_STEPS:
            problems.append(f"simulation.stop_time: {round(span)} steps; at most {MAX_STEPS}")
        elif sim.record_every > round(span):
            problems.append(f"simulation.record_every: {sim.record_every} is more than the "
                            f"{round(span)} steps of the run (allowed: 1 to {round(span)})")
        elif self.report.settle_time is not None and \
                self.report.settle_time > self.last_recorded_time + WHOLE_STEPS:
            problems.append(f"report.settle_time: {self.report.settle_time} s is after the "
                            f"last recorded step (allowed: 0 to {self.last_recorded_time:.10g}"
                            " s)")
        for i, link in enumerate(self.links):
            for key in ("delay_states", "delay_outputs"):
                if getattr(link, key) > sim.stop_time:
                    problems.append(f"links[{i}].{key}: {getattr(link, key)} s is longer "
                                    f"than the run (allowed: 0 to {sim.stop_time} s)")
            if link.rate is not None:
                period = 1.0 / (link.rate * sim.step)
                if period < 1.0 - WHOLE_STEPS or abs(period - round(period)) > \
                        WHOLE_STEPS * max(1.0, period) or not math.isfinite(period):
                    problems.append(
                        f"links[{i}].rate: {link.rate} Hz is not 1 / (a whole number of steps "
                        f"of {sim.step} s) (allowed: {1.0 / sim.step:.10g} Hz divided by a "
                        "whole number)")
        return problems
