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

A follower that compensates the delay (``[design] compensation`` or its own key) gets the
leader's data through a :class:`~cosim_formation.blocks.prediction.LeaderPrediction`
block (``prediction_velocity``, ``prediction_model``) between the channel and its
controller; for ``"model"`` the leader also sends a third stream, ``command``
(``[r, dr/dt]`` from the ``command_stream`` block), with the delays of its states, so the
command's sample is always the one of the state's sample. A follower that sends on a link
has a ``command`` input too; nobody tracks it, so it is wired to zeros (``no_command``).

The controllers see the disturbed outputs (a wind gust on the outputs, as in the paper),
and the channel carries the disturbed states and positions. The gains are designed from
the scenario's ``[design]`` (the paper's by default) with :mod:`cosim_formation.control`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from cosim_formation.blocks import (
    Channel,
    CommandGenerator,
    CommandStream,
    Constant,
    FollowerControllers,
    FormationGeometry,
    Link,
    Stream,
)
from cosim_formation.blocks.prediction import PREDICTING_MODES, LeaderPrediction
from cosim_formation.blocks.sources import formation_schedule
from cosim_formation.blocks.sources.timefunctions import function_from_terms
from cosim_formation.blocks.units import COMMAND_STREAM_UNITS, OUTPUT_UNITS, STATE_UNITS
from cosim_formation.control import (
    FollowerDesign,
    LeaderDesign,
    design_follower,
    design_leader,
)
from cosim_formation.control.compensation import LeaderPredictor
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.master import Block, Diagram
from cosim_formation.policy import ExecutionPolicy, default_policy
from cosim_formation.scenario import schema
from cosim_formation.scenario.design_cache import cached_design
from cosim_formation.scenario.design_models import DesignModels, leader_poles, weights
from cosim_formation.scenario.kinds import (
    CHANNEL,
    COMMAND,
    FOLLOWERS,
    FORMATION,
    KINDS,
    BuildContext,
    kind,
)
from cosim_formation.scenario.loader import LoadedScenario

STREAMS = (Stream("states", 12, STATE_UNITS), Stream("outputs", 3, OUTPUT_UNITS))
#: the leader's command and its rate, sent for model-based delay compensation
COMMAND_STREAM = Stream("command", 6, COMMAND_STREAM_UNITS)
COMMAND_SOURCE = "command_stream"
NO_COMMAND = "no_command"
#: the prediction block of each compensating mode
PREDICTION = "prediction_{mode}"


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
        return list(dict.fromkeys(port for port, _ in self.signals.values()))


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
    poles = leader_poles(d)
    Q, R = weights(d)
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
                by_model[key] = design_follower(models.model(f, mass=mass), leader, Q=Q, R=R)
            followers[f.name] = by_model[key]
    except (CosimError, ValueError) as exc:
        raise ScenarioError(f"{loaded.path}: design: {exc}") from exc
    return leader, followers


def build(loaded: LoadedScenario, *, policy: ExecutionPolicy | None = None) -> Flight:
    """Build the diagram of a loaded scenario.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario.
    policy : ExecutionPolicy, optional
        The run's policy (:func:`run_policy` of the scenario; default: the environment's
        with the scenario's ``[simulation] isolation`` and ``call_timeout``).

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
    layout: dict[str, int] = {}

    def add(block: Block, group: int = -1) -> Block:
        # added to the diagram at the end, by layout group (the formation-level blocks,
        # then all plants, all output disturbances, ...), so that the ports of one kind lie
        # at equal distances in the master's buffer and a bank block reads them as one
        # array (see cosim_formation.scenario.kinds)
        blocks[block.name] = block
        layout[block.name] = group
        return block

    add(CommandGenerator(COMMAND, axes=[function_from_terms(getattr(sc.command, a))
                                        for a in "xyz"]))
    followers = [f.name for f in sc.followers]
    modes = {f: sc.compensation(f) for f in followers}
    sends_command = "model" in modes.values()
    channel: Channel | None = None
    if followers:
        add(FormationGeometry(FORMATION, schedule=formation_schedule(sc.formation)))
        channel = _channel(loaded, sends_command=sends_command)
        add(channel)
        add(FollowerControllers(FOLLOWERS, designs=follower_designs), kind("ctrl").layout)
    if sends_command:
        _command_stream(loaded, add, diagram)
    for mode in PREDICTING_MODES:
        users = [f for f in followers if modes[f] == mode]
        if users:
            predictor = LeaderPredictor(leader_design, step=sc.simulation.step) \
                if mode == "model" else None
            add(LeaderPrediction(PREDICTION.format(mode=mode), mode=mode, followers=users,
                                 predictor=predictor))
    ctx = BuildContext(scenario=sc, path=loaded.path, plants=loaded.plants,
                       leader_design=leader_design, follower_designs=follower_designs,
                       policy=run_policy(loaded, policy))
    signals: dict[str, tuple[str, int | None]] = {}
    for i, vehicle in enumerate(sc.vehicles):
        _vehicle(ctx, i, vehicle, add, diagram, signals)
        if vehicle.role == "follower" and modes[vehicle.name] != "none":
            _prediction(vehicle.name, modes[vehicle.name], sc.leader.name, diagram, signals)
    diagram.add(*sorted(blocks.values(), key=lambda b: layout[b.name]))
    return Flight(diagram=diagram, signals=signals, channel=channel,
                  leader_design=leader_design, follower_designs=follower_designs,
                  blocks=blocks)


def run_policy(loaded: LoadedScenario, policy: ExecutionPolicy | None = None
               ) -> ExecutionPolicy:
    """The policy a scenario flies with.

    ``policy`` (default: the environment's) with the scenario's ``[simulation] isolation``
    and ``call_timeout`` where it gives them.
    """
    sim = loaded.scenario.simulation
    base = default_policy() if policy is None else policy
    return base.with_isolation(sim.isolation, call_timeout=sim.call_timeout)


def _vehicle(ctx: BuildContext, i: int, vehicle: schema.Vehicle,
             add: Callable[[Block, int], Block], diagram: Diagram,
             signals: dict[str, tuple[str, int | None]]) -> None:
    """Add the blocks of every registered kind for one vehicle, wire them, name signals."""
    ports = ctx.ports(vehicle)
    for k in KINDS:
        if not k.present(ctx.scenario, vehicle):
            continue
        block = k.build(ctx, i, vehicle)
        if block is not None:
            add(block, k.layout)
        for source, destination in k.inputs(ctx, vehicle):
            diagram.connect(source, destination)
        for s in k.signals:
            if vehicle.role in s.roles:
                signals[f"{vehicle.name}.{s.name}"] = (s.port.format(**ports), s.index)
    v = vehicle.name
    if any(link.sender == v for link in ctx.scenario.links):
        state, position = ctx.measured(vehicle)
        diagram.connect(state, f"{CHANNEL}.{v}__states")
        diagram.connect(position, f"{CHANNEL}.{v}__outputs")


def _channel(loaded: LoadedScenario, *, sends_command: bool = False) -> Channel:
    sc = loaded.scenario
    h = sc.simulation.step
    links = [Link(sender=k.sender, receiver=k.receiver,
                  delays={"states": k.delay_states, "outputs": k.delay_outputs,
                          **({"command": k.delay_states} if sends_command else {})},
                  down=tuple((w.start, np.inf if w.end is None else w.end) for w in k.down),
                  loss=k.loss,
                  period=1 if k.rate is None else round(1.0 / (k.rate * h)))
             for k in sc.links]
    initial = {v.name: {"states": _initial_state(v), "outputs": np.array(v.position)}
               for v in sc.vehicles}
    streams: tuple[Stream, ...] = STREAMS
    if sends_command:
        streams = (*STREAMS, COMMAND_STREAM)
        axes = [function_from_terms(getattr(sc.command, a)) for a in "xyz"]
        initial[sc.leader.name]["command"] = CommandStream("initial", axes=axes).value(0.0)
    return Channel(CHANNEL, vehicles=[v.name for v in sc.vehicles], streams=streams,
                   links=links, taps=[(f.name, sc.leader.name) for f in sc.followers],
                   initial=initial, step=h, seed=sc.simulation.seed,
                   relay=sc.channel.relay)


def _command_stream(loaded: LoadedScenario, add: Callable[..., Block], diagram: Diagram
                    ) -> None:
    """The leader's command stream into the channel; zeros for every other sender."""
    sc = loaded.scenario
    add(CommandStream(COMMAND_SOURCE, axes=[function_from_terms(getattr(sc.command, a))
                                            for a in "xyz"]))
    diagram.connect(f"{COMMAND_SOURCE}.c", f"{CHANNEL}.{sc.leader.name}__command")
    others = sorted({k.sender for k in sc.links} - {sc.leader.name})
    if others:
        add(Constant(NO_COMMAND, value=np.zeros(6), unit=COMMAND_STREAM_UNITS))
        for v in others:
            diagram.connect(f"{NO_COMMAND}.y", f"{CHANNEL}.{v}__command")


def _prediction(v: str, mode: str, leader: str, diagram: Diagram,
                signals: dict[str, tuple[str, int | None]]) -> None:
    """Route follower ``v``'s leader data through its prediction block."""
    block = PREDICTION.format(mode=mode)
    tap = f"{CHANNEL}.{v}__{leader}"
    for stream, port in (("states", "xl"), ("outputs", "yl"), ("states_age", "xl_age"),
                         ("outputs_age", "yl_age")):
        diagram.connect(f"{tap}__{stream}", f"{block}.{v}__{port}")
    if mode == "model":
        diagram.connect(f"{tap}__command", f"{block}.{v}__c")
    diagram.connect(f"{block}.{v}__xl_hat", f"{FOLLOWERS}.{v}__xl")
    diagram.connect(f"{block}.{v}__yl_hat", f"{FOLLOWERS}.{v}__yl")
    for j, name in enumerate(schema.PREDICTION_SIGNALS):
        signals[f"{v}.{name}"] = (f"{block}.{v}__yl_hat", j)


def _initial_state(vehicle: schema.Vehicle) -> np.ndarray:
    state = np.zeros(12)
    state[[0, 2, 4]] = vehicle.position
    return state
