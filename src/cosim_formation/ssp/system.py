"""The scenario's diagram (the paper's Fig. 3) as a system of FMUs: components, wires, values.

Components (names), each an FMU of its kind with the scenario's values as parameters:

- ``command``: the command generator (unless the command is a constant, which the
  leader's controller then carries as its start values ``r_x, r_y, r_z``);
- ``formation``: the formation geometry with its switches (unless there are none: the
  followers' controllers and integrators then carry the separation ``d``);
- ``channel``: the communication channel FMU, every link of the scenario (delays in whole
  steps, down windows, seeded loss, rates, relay), the followers' taps of the leader;
- ``command_stream``: the leader's ``[r, dr/dt]`` for model-based delay compensation;
- ``prediction_velocity``, ``prediction_model``: the followers' prediction of the leader
  over the age of its data (delay compensation);
- per vehicle ``v``: ``v_plant``; ``v_out`` and ``v_in`` (output and input disturbance,
  when the scenario disturbs ``v``); ``v_ctrl`` (``LeaderStateFeedback`` or
  ``FollowerFeedback``); ``v_integrator`` (``TrackingErrorIntegrator``, followers);
  ``v_mixer`` (the PWM mixer of eq. 22)::

    v_plant --X--> v_out --x_out--> v_ctrl, channel (states), v_integrator (y_out)
    channel --leader's data as v holds it--> [prediction] --> v_ctrl, v_integrator
    v_ctrl --U--> v_in --u_out--> v_plant, v_mixer

The channel FMU carries every link, also when every delay is one step and nothing is
lost: it is the Python channel bit for bit, where the ``LinkHold`` FMU of earlier
packages was a fast first-order lag exact only to its integrator's tolerance.

Timing: :mod:`cosim_formation.ssp.timing` (every hint h, the base step h / n).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from cosim_formation.blocks.units import STATE_NAMES
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.export.controller_parameters import follower_parameters, leader_parameters
from cosim_formation.scenario import schema
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.ssp.expressible import check_expressible, constant_command

if TYPE_CHECKING:
    from cosim_formation.export.source_fmus import ScenarioSources
    from cosim_formation.scenario.builder import Flight

LEADER_CONTROLLER = "LeaderStateFeedback"
FOLLOWER_FEEDBACK = "FollowerFeedback"
INTEGRATOR = "TrackingErrorIntegrator"
#: the controller FMUs a formation package needs
CONTROLLER_MODELS = (LEADER_CONTROLLER, FOLLOWER_FEEDBACK, INTEGRATOR)
INPUTS = ("u1", "u2", "u3", "u4")
AXES = ("x", "y", "z")
#: the positions in the state vector (x, y, z)
POSITIONS = (0, 2, 4)

Value = float | int


@dataclass(frozen=True)
class Component:
    """One FMU instance of the system.

    Attributes
    ----------
    name : str
        Instance name.
    fmu : Path
        The FMU file it instantiates.
    step : float
        Its step size hint, s.
    parameters : dict of str to float or int
        Start values (parameters and unconnected inputs); ints are Integer variables.

    """

    name: str
    fmu: Path
    step: float
    parameters: dict[str, Value] = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """A connection from an output (``start``) to an input (``end``), each (component, variable)."""

    start: tuple[str, str]
    end: tuple[str, str]


@dataclass(frozen=True)
class SystemSpec:
    """A system of FMUs with its experiment.

    Attributes
    ----------
    name : str
        System name.
    step : float
        The scenario's step h, every component's step size hint, s.
    base_step : float
        The master's base step h / n, s (:mod:`cosim_formation.ssp.timing`).
    stop_time : float
        End of the experiment, s.
    components : tuple of Component
    connections : tuple of Connection
    description : str
        One line about the system.
    signals : dict of str to (str, str)
        Each named signal of the scenario's flight (``"vehicle.signal"``) that the package
        has -> (component, variable).
    depths : dict of str to int
        Each component's feedthrough depth.

    """

    name: str
    step: float
    base_step: float
    stop_time: float
    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    description: str = ""
    signals: dict[str, tuple[str, str]] = field(default_factory=dict)
    depths: dict[str, int] = field(default_factory=dict)

    @property
    def sub_steps(self) -> int:
        """Base steps per step h."""
        return round(self.step / self.base_step)


#: a block FMU builder: (kind, build arguments) -> the FMU file
BlockFmus = Callable[..., Path]


class _Parts:
    """The components and connections as they are added, and where each signal is."""

    def __init__(self, h: float) -> None:
        self.h = h
        self.components: list[Component] = []
        self.connections: list[Connection] = []
        #: (python block.port, element or None) -> (component, variable)
        self.ports: dict[tuple[str, int | None], tuple[str, str]] = {}

    def add(self, name: str, fmu: Path, parameters: Mapping[str, Value] | None = None) -> str:
        self.components.append(Component(name, Path(fmu), self.h, dict(parameters or {})))
        return name

    def wire(self, start: tuple[str, str], end: tuple[str, str]) -> None:
        self.connections.append(Connection(start, end))

    def wires(self, source: list[tuple[str, str]], sink: str, names: list[str]) -> None:
        for s, n in zip(source, names, strict=True):
            self.wire(s, (sink, n))

    def port(self, python_port: str, variables: list[tuple[str, str]]) -> None:
        for j, v in enumerate(variables):
            self.ports[(python_port, j)] = v


def formation_system(loaded: LoadedScenario, *, controllers: Mapping[str, Path],
                     blocks: BlockFmus) -> SystemSpec:
    """The system of FMUs of a scenario.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario (checked with :func:`~cosim_formation.ssp.expressible.check_expressible`).
    controllers : mapping of str to Path
        FMU of each of :data:`CONTROLLER_MODELS`.
    blocks : callable
        ``blocks(kind, **arguments)`` -> the block FMU of that kind
        (a :class:`cosim_formation.ssp.blocks.BlockFmus`).

    Raises
    ------
    ScenarioError
        When the scenario has a feature the package cannot carry, a plant FMU lacks the
        plant interface, or the design fails.
    SspError
        When the FMUs' feedthrough forms an algebraic loop.

    """
    from cosim_formation.export.source_fmus import scenario_sources
    from cosim_formation.scenario.builder import build

    check_expressible(loaded)
    sc = loaded.scenario
    flight = build(loaded)
    parts = _Parts(sc.simulation.step)
    values = scenario_sources(sc)
    sources = _sources(loaded, parts, blocks, values)
    states = {v.name: _vehicle_io(loaded, i, v, parts, blocks, values) for i, v in
              enumerate(sc.vehicles)}
    leader_data = _channel(loaded, flight, parts, blocks, states, values)
    _controllers(loaded, flight, parts, controllers, blocks, states, sources, leader_data)
    signals = {}
    for name, (port, index) in flight.signals.items():
        where = parts.ports.get((port, index))
        if where is not None:
            signals[name] = where
    return timed_system(loaded.path.stem, step=parts.h, stop_time=sc.simulation.stop_time,
                        components=parts.components, connections=parts.connections,
                        description=sc.title or f"formation of {loaded.path.name}",
                        signals=signals)


def timed_system(name: str, *, step: float, stop_time: float,
                 components: Sequence[Component], connections: Sequence[Connection],
                 description: str = "",
                 signals: Mapping[str, tuple[str, str]] | None = None) -> SystemSpec:
    """A system whose components all hint ``step``, at the base step of the timing rule.

    Raises
    ------
    SspError
        When the FMUs' feedthrough forms an algebraic loop.

    """
    from cosim_formation.ssp import timing

    feed = {c.name: timing.has_feedthrough(c.fmu) for c in components}
    edges = [(c.start[0], c.end[0]) for c in connections]
    depths = timing.feedthrough_depths(feed, edges)
    n = timing.sub_steps(depths, edges)
    return SystemSpec(name=name, step=step, base_step=step / n, stop_time=stop_time,
                      components=tuple(replace(c, step=step) for c in components),
                      connections=tuple(connections), description=description,
                      signals=dict(signals or {}), depths=depths)


@dataclass(frozen=True)
class _Sources:
    """Where the command and each follower's separation come from (None: start values)."""

    command: list[tuple[str, str]] | None
    separation: dict[str, list[tuple[str, str]]] | None


def _sources(loaded: LoadedScenario, parts: _Parts, blocks: BlockFmus,
             values: ScenarioSources) -> _Sources:
    sc = loaded.scenario
    command = None
    if not _constant(sc):
        parts.add("command", blocks("command", layout=values.command_layout), values.command)
        command = [("command", f"r[{j + 1}]") for j in range(3)]
        parts.port("command.r", command)
    separation = None
    followers = [f.name for f in sc.followers]
    if followers and sc.formation.switches:
        parts.add("formation", blocks("formation", followers=values.followers,
                                      rows=values.rows), values.formation)
        separation = {f: [("formation", f"{f}[{j + 1}]") for j in range(3)]
                      for f in followers}
        for f in followers:
            parts.port(f"formation.{f}", separation[f])
    return _Sources(command=command, separation=separation)


def _constant(sc: schema.Scenario) -> bool:
    return all(isinstance(t, schema.StepTerm) and t.start == 0.0 and t.duration is None
               for axis in AXES for t in getattr(sc.command, axis))


@dataclass
class _VehicleIO:
    """A vehicle's disturbed state (12), its input's destination (4), its mixer."""

    state: list[tuple[str, str]]
    inputs: list[tuple[str, str]]
    mixer: str


def _vehicle_io(loaded: LoadedScenario, i: int, vehicle: schema.Vehicle, parts: _Parts,
                blocks: BlockFmus, values: ScenarioSources) -> _VehicleIO:
    """The plant, its disturbances and its mixer; where its state is and its input goes.

    The disturbance FMUs of all vehicles share one layout (one FMU file per kind).
    """
    sc = loaded.scenario
    v = vehicle.name
    plant = parts.add(f"{v}_plant", *_plant(loaded, i, vehicle))
    state = [(plant, s) for s in STATE_NAMES]
    parts.port(f"{v}__plant.X", state)
    inputs = [(plant, u) for u in INPUTS]
    if any(d.vehicle == v for d in sc.disturbances.output):
        out = parts.add(f"{v}_out", blocks("output_disturbance", layout=values.output_layout),
                        values.output[v])
        parts.wires(state, out, [f"x_in[{j + 1}]" for j in range(12)])
        state = [(out, f"x_out[{j + 1}]") for j in range(12)]
    parts.port(f"{v}__out.x_out", state)
    if any(d.vehicle == v for d in sc.disturbances.input):
        d_in = parts.add(f"{v}_in", blocks("input_disturbance", layout=values.input_layout),
                         values.input[v])
        parts.wires([(d_in, f"u_out[{j + 1}]") for j in range(4)], plant, list(INPUTS))
        inputs = [(d_in, f"u_in[{j + 1}]") for j in range(4)]
    return _VehicleIO(state=state, inputs=inputs, mixer=_mixer(vehicle, sc, parts, blocks))


def _mixer(vehicle: schema.Vehicle, sc: schema.Scenario, parts: _Parts,
           blocks: BlockFmus) -> str:
    from cosim_formation.export.mixer_fmu import mixer_parameters

    mixer = parts.add(f"{vehicle.name}_mixer", blocks("mixer"),
                      mixer_parameters(vehicle, g=sc.design.g))
    parts.port(f"{vehicle.name}__mixer.pwm", [(mixer, f"pwm[{j + 1}]") for j in range(4)])
    return mixer


def _channel(loaded: LoadedScenario, flight: Flight, parts: _Parts, blocks: BlockFmus,
             io: Mapping[str, _VehicleIO], values: ScenarioSources
             ) -> dict[str, dict[str, list[tuple[str, str]]]]:
    """The channel FMU; each follower's leader data: stream -> variables (and ages)."""
    from cosim_formation.export.channel_fmu import from_channel

    sc = loaded.scenario
    if flight.channel is None:
        return {}
    topology, start = from_channel(flight.channel)
    channel = parts.add("channel", blocks("channel", topology=topology), start)
    for v in topology.senders:
        state = io[v].state
        parts.wires(state, channel, [f"{v}__states[{j + 1}]" for j in range(12)])
        parts.wires([state[j] for j in POSITIONS], channel,
                    [f"{v}__outputs[{j + 1}]" for j in range(3)])
    leader = sc.leader.name
    data: dict[str, dict[str, list[tuple[str, str]]]] = {}
    for r, o in topology.taps:
        tap = f"{r}__{o}"
        data[r] = {st.name: [(channel, f"{tap}__{st.name}[{e + 1}]") for e in range(st.size)]
                   for st in topology.streams}
        for st in topology.streams:
            parts.port(f"channel.{tap}__{st.name}", data[r][st.name])
            age = [(channel, f"{tap}__{st.name}_age")]
            data[r][f"{st.name}_age"] = age
            parts.ports[(f"channel.{tap}__{st.name}_age", None)] = age[0]
    if any(st.name == "command" for st in topology.streams):
        _command_stream(parts, blocks, leader, values)
    return data


def _command_stream(parts: _Parts, blocks: BlockFmus, leader: str,
                    values: ScenarioSources) -> None:
    """The leader's command stream into the channel (other senders keep zeros)."""
    stream = parts.add("command_stream",
                       blocks("command_stream", layout=values.command_layout), values.command)
    parts.wires([(stream, f"c[{e + 1}]") for e in range(6)], "channel",
                [f"{leader}__command[{e + 1}]" for e in range(6)])


def _controllers(loaded: LoadedScenario, flight: Flight, parts: _Parts,
                 controllers: Mapping[str, Path], blocks: BlockFmus,
                 io: Mapping[str, _VehicleIO], sources: _Sources,
                 data: Mapping[str, Mapping[str, list[tuple[str, str]]]]) -> None:
    sc = loaded.scenario
    leader = sc.leader
    r = {} if sources.command is not None else \
        {f"r_{a}": x for a, x in zip(AXES, constant_command(sc), strict=True)}
    ctrl = parts.add(f"{leader.name}_ctrl", controllers[LEADER_CONTROLLER],
                     {**leader_parameters(flight.leader_design), **r})
    if sources.command is not None:
        parts.wires(sources.command, ctrl, [f"r_{a}" for a in AXES])
    parts.wires(io[leader.name].state, ctrl, list(STATE_NAMES))
    _control_output(parts, ctrl, io[leader.name])
    predicted = _predictions(loaded, flight, parts, blocks, data)
    for f in sc.followers:
        _follower(loaded, flight, parts, controllers, f, io[f.name], sources,
                  predicted.get(f.name) or data[f.name])


def _control_output(parts: _Parts, ctrl: str, io: _VehicleIO) -> None:
    """Wire the controller's U to the plant (or its input disturbance) and the mixer."""
    parts.wires([(ctrl, u) for u in INPUTS], io.inputs[0][0], [v for _, v in io.inputs])
    sink = io.inputs[0][0]
    if sink.endswith("_plant"):  # no input disturbance: the plant's input is the control
        u_out = [(ctrl, u) for u in INPUTS]
    else:
        u_out = [(sink, f"u_out[{j + 1}]") for j in range(4)]
    parts.port(f"{ctrl.removesuffix('_ctrl')}__in.u_out", u_out)
    parts.wires(u_out, io.mixer, [f"U[{j + 1}]" for j in range(4)])


def _follower(loaded: LoadedScenario, flight: Flight, parts: _Parts,
              controllers: Mapping[str, Path], f: schema.Vehicle, io: _VehicleIO,
              sources: _Sources, leader_data: Mapping[str, list[tuple[str, str]]]) -> None:
    sc = loaded.scenario
    d = {} if sources.separation is not None else \
        {f"d_{a}": v for a, v in zip(AXES, sc.formation.separation[f.name], strict=True)}
    integ = parts.add(f"{f.name}_integrator", controllers[INTEGRATOR], dict(d))
    ctrl = parts.add(f"{f.name}_ctrl", controllers[FOLLOWER_FEEDBACK],
                     {**follower_parameters(flight.follower_designs[f.name]), **d})
    parts.wires(io.state, ctrl, list(STATE_NAMES))
    parts.wires(leader_data["states"], ctrl, [f"{s}_L" for s in STATE_NAMES])
    parts.wires([io.state[j] for j in POSITIONS], integ, list(AXES))
    parts.wires(leader_data["outputs"], integ, [f"yl_{a}" for a in AXES])
    parts.wires([(integ, f"ey_{a}") for a in AXES], ctrl, [f"ey_{a}" for a in AXES])
    if sources.separation is not None:
        parts.wires(sources.separation[f.name], ctrl, [f"d_{a}" for a in AXES])
        parts.wires(sources.separation[f.name], integ, [f"d_{a}" for a in AXES])
    parts.port(f"followers__ctrl.{f.name}__e_y", [(integ, f"ey_{a}") for a in AXES])
    _control_output(parts, ctrl, io)


def _predictions(loaded: LoadedScenario, flight: Flight, parts: _Parts, blocks: BlockFmus,
                 data: Mapping[str, Mapping[str, list[tuple[str, str]]]]
                 ) -> dict[str, dict[str, list[tuple[str, str]]]]:
    """The prediction blocks; each compensating follower's predicted leader data."""
    from cosim_formation.blocks.prediction import PREDICTING_MODES, LeaderPrediction
    from cosim_formation.export.prediction_fmu import from_prediction
    from cosim_formation.scenario.builder import PREDICTION

    sc = loaded.scenario
    out: dict[str, dict[str, list[tuple[str, str]]]] = {}
    for mode in PREDICTING_MODES:
        name = PREDICTION.format(mode=mode)
        block = flight.blocks.get(name)
        if not isinstance(block, LeaderPrediction):
            continue
        layout, values = from_prediction(block, leader=sc.leader.name)
        comp = parts.add(name, blocks("prediction", layout=layout), values)
        for f in layout.followers:
            tap = data[f]
            streams = ["states", "outputs", *(["command"] if mode == "model" else [])]
            for st in streams:
                parts.wires(tap[st], comp, [f"{f}__{sc.leader.name}__{st}[{e + 1}]"
                                            for e in range(len(tap[st]))])
            for st in ("states", "outputs"):
                parts.wire(tap[f"{st}_age"][0], (comp, f"{f}__{sc.leader.name}__{st}_age"))
            out[f] = {"states": [(comp, f"{f}__xl_hat[{e + 1}]") for e in range(12)],
                      "outputs": [(comp, f"{f}__yl_hat[{e + 1}]") for e in range(3)]}
            parts.port(f"{name}.{f}__yl_hat", out[f]["outputs"])
    return out


def _plant(loaded: LoadedScenario, i: int,
           vehicle: schema.Vehicle) -> tuple[Path, dict[str, Value]]:
    from cosim_formation.fmu.description import load_description
    from cosim_formation.fmu.plant import check_plant_interface

    try:
        check_plant_interface(load_description(loaded.plants[vehicle.name]),
                              where=f"vehicle {vehicle.name!r}")
    except CosimError as exc:
        raise ScenarioError(f"{loaded.path}: vehicles[{i}].plant: {exc}") from exc
    x0, y0, z0 = vehicle.position
    start: dict[str, Value] = {"m": vehicle.mass, "g": loaded.scenario.design.g,
                               "x0": x0, "y0": y0, "z0": z0, **vehicle.parameters}
    return loaded.plants[vehicle.name], start
