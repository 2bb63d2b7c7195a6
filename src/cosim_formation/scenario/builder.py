"""Turn a scenario into the diagram of the paper's Fig. 3.

For each vehicle ``v`` (block names ``v__plant``, ``v__out``, ``v__ctrl``, ``v__in``,
``v__mixer``)::

    controller -> v__in (input disturbance) -> v__plant (FMU) -> v__out (output disturbance)
         ^                    |                                      |
         |                    +-> v__mixer (PWM, eq. 22)             | states X, outputs Y
         +-----------------------------------------------------------+
                                                                     v
    command -> leader's controller              channel (links between the vehicles)
    formation + channel (leader's X_L, Y_L as received) -> follower's controller

The controllers see the disturbed outputs (a wind gust on the outputs, as in the paper),
and the channel carries the disturbed states and positions. The gains are designed from
the scenario's ``[design]`` (the paper's by default) with :mod:`cosim_formation.control`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from cosim_formation.blocks import (
    Channel,
    CommandGenerator,
    FollowerControllers,
    FormationGeometry,
    InputDisturbance,
    LeaderController,
    Link,
    MotorMixer,
    OutputDisturbance,
    Ramp,
    Sine,
    Step,
    Stream,
    TimeFunction,
    Waypoints,
)
from cosim_formation.blocks.units import INPUT_NAMES, OUTPUT_UNITS, STATE_NAMES, STATE_UNITS
from cosim_formation.control import (
    FollowerDesign,
    LeaderDesign,
    design_follower,
    design_leader,
)
from cosim_formation.control.paper import PAPER_Q, PAPER_R
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.master import Block, Diagram
from cosim_formation.scenario import schema
from cosim_formation.scenario.design_cache import cached_design
from cosim_formation.scenario.design_models import DesignModels
from cosim_formation.scenario.loader import LoadedScenario

CHANNEL = "channel"
#: the block of every follower's controller (one bank, evaluated as arrays)
FOLLOWERS = "followers__ctrl"
#: the order of the blocks of each kind in the diagram (block name suffixes)
_KINDS = ("plant", "out", "ctrl", "in", "mixer")
COMMAND = "command"
FORMATION = "formation"
STREAMS = (Stream("states", 12, STATE_UNITS), Stream("outputs", 3, OUTPUT_UNITS))


@dataclass
class Flight:
    """A built scenario: the diagram, its named signals and the controller designs.

    Attributes
    ----------
    diagram : Diagram
        Every block, wired.
    signals : dict of str to (str, int or None)
        ``"vehicle.signal"`` -> (recorded ``"block.port"``, element index or None).
    channel : Channel or None
        The communication channel (None for a leader alone).
    leader_design : LeaderDesign
    follower_designs : dict of str to FollowerDesign
    blocks : dict of str to Block
        The blocks by name.
    ended : str or None
        After a run: who ended it early (complete) and why, when a block did (an FMU
        that asked to end the simulation).

    """

    diagram: Diagram
    signals: dict[str, tuple[str, int | None]]
    channel: Channel | None
    leader_design: LeaderDesign
    follower_designs: dict[str, FollowerDesign]
    blocks: dict[str, Block] = field(default_factory=dict)
    ended: str | None = None

    @property
    def recorded_ports(self) -> list[str]:
        """The ``block.port`` names to record, each once, in signal order."""
        ports: list[str] = []
        for port, _ in self.signals.values():
            if port not in ports:
                ports.append(port)
        return ports


def time_function(terms: Sequence[object]) -> TimeFunction:
    """Turn schema command terms into a :class:`TimeFunction`."""
    built = []
    for term in terms:
        if isinstance(term, schema.StepTerm):
            built.append(Step(term.value, term.start, term.duration))
        elif isinstance(term, schema.RampTerm):
            built.append(Ramp(term.slope, term.start, term.stop))
        elif isinstance(term, schema.SineTerm):
            built.append(Sine(term.amplitude, term.omega, term.phase, term.bias, term.start))
        elif isinstance(term, schema.WaypointsTerm):
            built.append(Waypoints(tuple(term.times), tuple(term.points)))
        else:  # pragma: no cover - the schema admits no other kind
            raise TypeError(f"unknown command term {term!r}")
    return TimeFunction(tuple(built))


def _per_channel(value: float | list[float] | None, n: int) -> list[float | None]:
    if isinstance(value, list):
        return list(value)
    return [value] * n


def disturbance_functions(items: Sequence[schema.InputDisturbance | schema.OutputDisturbance],
                          vehicle: str, n: int) -> list[TimeFunction]:
    """The disturbance on each of ``n`` channels of ``vehicle`` (sum of its entries)."""
    terms: list[list[Step]] = [[] for _ in range(n)]
    for item in items:
        if item.vehicle != vehicle:
            continue
        starts = _per_channel(item.start, n)
        durations = _per_channel(item.duration, n)
        for i in range(n):
            if item.value[i] != 0.0:
                terms[i].append(Step(item.value[i], starts[i], durations[i]))
    return [TimeFunction(tuple(t)) for t in terms]


def design(loaded: LoadedScenario) -> tuple[LeaderDesign, dict[str, FollowerDesign]]:
    """Design the leader's and each follower's controller.

    Raises
    ------
    ScenarioError
        When the design of ``[design]`` is ill-posed; names the file and the key.

    Notes
    -----
    Designs are cached on disk by their inputs (:mod:`cosim_formation.scenario.design_cache`).

    """
    return cached_design(loaded, lambda: _compute_design(loaded),
                         leader_cls=LeaderDesign, follower_cls=FollowerDesign)


def _compute_design(loaded: LoadedScenario) -> tuple[LeaderDesign, dict[str, FollowerDesign]]:
    sc = loaded.scenario
    d = sc.design
    poles = None if d.leader_poles is None else np.array(
        [complex(*p) if isinstance(p, list) else complex(p) for p in d.leader_poles])
    models = DesignModels(design=d, plants=loaded.plants)  # eq. (2) or from the plant FMUs
    try:
        leader = design_leader(models.model(sc.leader, mass=d.leader_mass or sc.leader.mass),
                               poles=poles, method=d.leader_method)
        followers: dict[str, FollowerDesign] = {}
        by_model: dict[tuple[object, ...], FollowerDesign] = {}
        for f in sc.followers:
            mass = d.follower_mass or f.mass
            key = models.key(f, mass=mass)
            if key not in by_model:
                by_model[key] = design_follower(
                    models.model(f, mass=mass), leader,
                    Q=PAPER_Q if d.Q is None else np.array(d.Q, dtype=float),
                    R=PAPER_R if d.R is None else np.array(d.R, dtype=float))
            followers[f.name] = by_model[key]
    except (CosimError, ValueError) as exc:
        raise ScenarioError(f"{loaded.path}: design: {exc}") from exc
    return leader, followers


def build(loaded: LoadedScenario) -> Flight:
    """Build the diagram of a loaded scenario.

    Returns
    -------
    Flight

    Raises
    ------
    ScenarioError
        When a plant FMU cannot be used (naming the vehicle's key) or the design fails.

    """
    sc = loaded.scenario
    leader_design, follower_designs = design(loaded)
    diagram = Diagram()
    blocks: dict[str, Block] = {}

    def add(block: Block) -> Block:
        # added to the diagram at the end, by kind (all plants, then all output
        # disturbances, ...), so that the ports of one kind lie at equal distances in the
        # master's buffer and a bank block reads them as one array
        blocks[block.name] = block
        return block

    signals: dict[str, tuple[str, int | None]] = {}
    add(CommandGenerator(COMMAND, axes=[time_function(getattr(sc.command, a)) for a in "xyz"]))
    followers = [f.name for f in sc.followers]
    if followers:
        schedule = [(0.0, dict(sc.formation.separation))]
        schedule += [(s.time, dict(s.separation)) for s in sc.formation.switches]
        add(FormationGeometry(FORMATION, schedule=schedule))
    channel = _channel(loaded) if followers else None
    if channel is not None:
        add(channel)
    if followers:
        add(FollowerControllers(FOLLOWERS, designs=follower_designs))
    for i, vehicle in enumerate(sc.vehicles):
        _vehicle(loaded, i, vehicle, add, diagram, signals, leader_design, follower_designs)
    diagram.add(*sorted(blocks.values(), key=_kind_rank))
    return Flight(diagram=diagram, signals=signals, channel=channel,
                  leader_design=leader_design, follower_designs=follower_designs,
                  blocks=blocks)


def _kind_rank(block: Block) -> int:
    kind = block.name.rpartition("__")[2]
    return _KINDS.index(kind) if kind in _KINDS else -1


def _ctrl(v: str, role: str, port: str) -> str:
    """The controller port of vehicle ``v``: its own block, or its slot in the bank."""
    return f"{v}__ctrl.{port}" if role == "leader" else f"{FOLLOWERS}.{v}__{port}"


def _channel(loaded: LoadedScenario) -> Channel:
    sc = loaded.scenario
    h = sc.simulation.step
    links = [Link(sender=k.sender, receiver=k.receiver,
                  delays={"states": k.delay_states, "outputs": k.delay_outputs},
                  down=tuple((w.start, np.inf if w.end is None else w.end) for w in k.down),
                  loss=k.loss,
                  period=1 if k.rate is None else round(1.0 / (k.rate * h)))
             for k in sc.links]
    initial = {v.name: {"states": _initial_state(v), "outputs": np.array(v.position)}
               for v in sc.vehicles}
    return Channel(CHANNEL, vehicles=[v.name for v in sc.vehicles], streams=STREAMS,
                   links=links, taps=[(f.name, sc.leader.name) for f in sc.followers],
                   initial=initial, step=h, seed=sc.simulation.seed,
                   relay=sc.channel.relay)


def _initial_state(vehicle: schema.Vehicle) -> np.ndarray:
    state = np.zeros(12)
    state[[0, 2, 4]] = vehicle.position
    return state


def _plant(loaded: LoadedScenario, i: int, vehicle: schema.Vehicle) -> Block:
    from cosim_formation.fmu.plant import plant_block  # fmpy is imported only when built

    x0, y0, z0 = vehicle.position
    start = {"m": vehicle.mass, "g": loaded.scenario.design.g, "x0": x0, "y0": y0, "z0": z0,
             **vehicle.parameters}
    try:
        # ports U (u1..u4) and X (the paper's state order); the plant interface is checked
        return plant_block(f"{vehicle.name}__plant", loaded.plants[vehicle.name], vector=True,
                           start=start, tolerance=vehicle.tolerance,
                           mapping=vehicle.mapping())
    except CosimError as exc:
        raise ScenarioError(f"{loaded.path}: vehicles[{i}].plant: {exc}") from exc


def _vehicle(loaded, i, vehicle, add, diagram, signals, leader_design, follower_designs
             ) -> None:
    sc = loaded.scenario
    v = vehicle.name
    plant = _plant(loaded, i, vehicle)
    add(plant)
    add(OutputDisturbance(f"{v}__out", axes=disturbance_functions(
        sc.disturbances.output, v, 3)))
    add(InputDisturbance(f"{v}__in", channels=disturbance_functions(
        sc.disturbances.input, v, 4)))
    add(MotorMixer(f"{v}__mixer", mass=vehicle.mass, g=sc.design.g))
    leader = sc.leader.name
    if vehicle.role == "leader":
        add(LeaderController(f"{v}__ctrl", design=leader_design))
        diagram.connect(f"{COMMAND}.r", f"{v}__ctrl.r")
    else:
        diagram.connect(f"{CHANNEL}.{v}__{leader}__states", _ctrl(v, "follower", "xl"))
        diagram.connect(f"{CHANNEL}.{v}__{leader}__outputs", _ctrl(v, "follower", "yl"))
        diagram.connect(f"{FORMATION}.{v}", _ctrl(v, "follower", "d"))
    diagram.connect(f"{v}__plant.X", f"{v}__out.x_in")
    diagram.connect(f"{v}__out.x_out", _ctrl(v, vehicle.role, "x"))
    diagram.connect(_ctrl(v, vehicle.role, "U"), f"{v}__in.u_in")
    diagram.connect(f"{v}__in.u_out", f"{v}__plant.U")
    diagram.connect(f"{v}__in.u_out", f"{v}__mixer.U")
    if any(k.sender == v for k in sc.links):
        diagram.connect(f"{v}__out.x_out", f"{CHANNEL}.{v}__states")
        diagram.connect(f"{v}__out.y_out", f"{CHANNEL}.{v}__outputs")
    _signals(signals, v, vehicle.role, leader)


def _signals(signals: dict[str, tuple[str, int | None]], v: str, role: str, leader: str
             ) -> None:
    for j, name in enumerate(STATE_NAMES):
        signals[f"{v}.{name}"] = (f"{v}__out.x_out", j)
    for j, name in enumerate(("plant_x", "plant_y", "plant_z")):
        signals[f"{v}.{name}"] = (f"{v}__plant.X", 2 * j)
    for j, name in enumerate(INPUT_NAMES):
        signals[f"{v}.{name}"] = (f"{v}__in.u_out", j)
    for j in range(4):
        signals[f"{v}.pwm{j + 1}"] = (f"{v}__mixer.pwm", j)
    if role == "leader":
        for j, axis in enumerate("xyz"):
            signals[f"{v}.r_{axis}"] = (f"{COMMAND}.r", j)
        return
    for j, axis in enumerate("xyz"):
        signals[f"{v}.d_{axis}"] = (f"{FORMATION}.{v}", j)
    for j, axis in enumerate("xyz"):
        signals[f"{v}.e_{axis}"] = (_ctrl(v, role, "e_y"), j)
    for j, axis in enumerate("xyz"):
        signals[f"{v}.leader_{axis}"] = (f"{CHANNEL}.{v}__{leader}__outputs", j)
    signals[f"{v}.age_states"] = (f"{CHANNEL}.{v}__{leader}__states_age", None)
    signals[f"{v}.age_outputs"] = (f"{CHANNEL}.{v}__{leader}__outputs_age", None)
