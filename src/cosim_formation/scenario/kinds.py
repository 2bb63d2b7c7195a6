"""The kinds of per-vehicle blocks of a scenario's diagram, in one registry.

A :class:`BlockKind` says everything the scenario package needs about one kind of block
that a vehicle ``v`` has (named ``{v}__{kind}``): whether the vehicle has one, how to build
it, where its inputs come from, which named signals it offers to ``timeseries.csv`` and
``[simulation] record``, whether it measures the vehicle (its outputs are then what the
controller and the channel see), its memory-layout group, and what an SSP package of the
formation cannot carry of it. The builder (:mod:`cosim_formation.scenario.builder`), the
record check of the loader, the columns of the run (:mod:`cosim_formation.scenario.run`)
and the SSP check (:mod:`cosim_formation.ssp.expressible`) all read :data:`KINDS`; adding
a kind is one :func:`register` call (see CONTRIBUTING.md). What the block is besides its
Python (its C core for the compiled loop, its FMU for a package) the block class declares
itself (:meth:`~cosim_formation.master.block.Block.core_form`).

Measurement
-----------
What the vehicle's controller and the channel read of a vehicle is its *measured* state
(12,) and position (3,): ports of the last kind, in registry order, that measures the
vehicle (:attr:`BlockKind.measures`) and that the vehicle has. The output disturbance
measures every vehicle (the disturbed state); a kind registered after it that measures
(the measurement noise) reads the measurement before it
(:meth:`BuildContext.measured` with ``before``) and becomes the vehicle's measurement.

Memory layout
-------------
The master lays the output ports out in its signal buffer in the order the blocks are
added to the diagram, each block's outputs side by side in declaration order. The
builder adds the formation-level blocks (command, formation geometry, channel) first,
then the vehicles' blocks sorted by :attr:`BlockKind.layout` (a stable sort: within one
group in vehicle order). So the ports of one kind lie at equal distances in the buffer
and a bank block (the followers' controllers) reads, say, every follower's ``x_out`` as
one ``(n, 12)`` view (:func:`cosim_formation.master.block.stack_views`). The follower
bank itself belongs to the group of the ``ctrl`` kind. The leader's blocks share the
groups: with the leader listed first the followers' rows are equally spaced, otherwise
the bank copies runs of rows (same numbers, a little slower). A kind whose blocks are not
all of the same layout (a block for some vehicles only, ports of other sizes from one
vehicle to the next) must not share a group with one a bank reads.

The built-in kinds, in the order of the columns: ``out`` (output disturbance: the
disturbed states and positions), ``plant`` (the FMU), ``in`` (input disturbance),
``mixer`` (motor PWM, eq. 22), ``ctrl`` (the leader's controller; the followers' are one
bank block), ``noise`` (measurement noise, for the vehicles of ``[[noise]]``: the measured
positions). Their layout groups are plant, out, ctrl, in, mixer, noise.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from cosim_formation.blocks import (
    InputDisturbance,
    LeaderController,
    MotorMixer,
    OutputDisturbance,
)
from cosim_formation.blocks.noise import MeasurementNoise
from cosim_formation.blocks.sources.disturbance import disturbance_functions
from cosim_formation.blocks.units import INPUT_NAMES, STATE_NAMES
from cosim_formation.control import FollowerDesign, LeaderDesign
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.master import Block
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.scenario import schema

#: names of the formation-level blocks
COMMAND = "command"
FORMATION = "formation"
CHANNEL = "channel"
#: the block of every follower's controller (one bank, evaluated as arrays)
FOLLOWERS = "followers__ctrl"

Role = Literal["leader", "follower"]
ROLES: tuple[Role, ...] = ("leader", "follower")


@dataclass(frozen=True)
class Signal:
    """A named signal ``{vehicle}.{name}`` of a kind, for timeseries.csv.

    Attributes
    ----------
    name : str
        The signal's name (after ``vehicle.``).
    port : str
        The recorded ``block.port``, a template: ``{v}`` is the vehicle, ``{leader}`` the
        leader, ``{ctrl}`` the vehicle's controller port prefix (``v__ctrl.`` for the
        leader, ``followers__ctrl.v__`` for a follower).
    index : int or None
        The element of the port (None: a scalar port).
    roles : tuple of str
        The roles whose vehicles have the signal.

    """

    name: str
    port: str
    index: int | None = None
    roles: tuple[Role, ...] = ROLES


@dataclass(frozen=True)
class BuildContext:
    """What a kind's functions may read while a scenario is built.

    Attributes
    ----------
    scenario : schema.Scenario
        The validated scenario.
    path : Path
        The scenario file (for messages).
    plants : dict of str to Path
        Each vehicle's plant FMU.
    leader_design : LeaderDesign
    follower_designs : dict of str to FollowerDesign
    policy : ExecutionPolicy
        The run's execution policy (which plant FMUs run in a host process).

    """

    scenario: schema.Scenario
    path: Path
    plants: dict[str, Path]
    leader_design: LeaderDesign
    follower_designs: dict[str, FollowerDesign]
    policy: ExecutionPolicy = field(default_factory=ExecutionPolicy)

    def measured(self, vehicle: schema.Vehicle, *, before: str | None = None
                 ) -> tuple[str, str]:
        """The ``block.port`` of the vehicle's measured state (12,) and position (3,).

        Those of the last kind that measures the vehicle and that it has; with
        ``before``, the last one registered before the kind of that name.
        """
        found: tuple[str, str] | None = None
        for k in KINDS:
            if k.name == before:
                break
            if k.measures is not None and k.present(self.scenario, vehicle):
                found = (f"{vehicle.name}__{k.name}.{k.measures[0]}",
                         f"{vehicle.name}__{k.name}.{k.measures[1]}")
        if found is None:
            raise ScenarioError(f"vehicle {vehicle.name!r}: no registered kind measures it")
        return found

    def ports(self, vehicle: schema.Vehicle) -> dict[str, str]:
        """The values of the port templates of :class:`Signal` for ``vehicle``."""
        v = vehicle.name
        ctrl = f"{v}__ctrl." if vehicle.role == "leader" else f"{FOLLOWERS}.{v}__"
        return {"v": v, "leader": self.scenario.leader.name, "ctrl": ctrl}


def _no_inputs(ctx: BuildContext, vehicle: schema.Vehicle) -> list[tuple[str, str]]:
    return []


def _every_vehicle(scenario: schema.Scenario, vehicle: schema.Vehicle) -> bool:
    return True


@dataclass(frozen=True)
class BlockKind:
    """One kind of per-vehicle block.

    Attributes
    ----------
    name : str
        The block name suffix: vehicle ``v``'s block is ``{v}__{name}``.
    layout : int
        The memory-layout group (see the module docstring); lower groups first.
    build : callable
        ``build(ctx, i, vehicle)`` -> the block of ``vehicle`` (``scenario.vehicles[i]``),
        or None when the vehicle has none of its own (a bank serves it).
    inputs : callable
        ``inputs(ctx, vehicle)`` -> ``(source, destination)`` connections that feed the
        kind's inputs (``"block.port"`` each).
    signals : tuple of Signal
        Its named signals, in column order.
    ssp_problems : callable or None
        ``ssp_problems(scenario)`` -> what of the kind an SSP package cannot reproduce,
        one ``"key: why"`` line each; None: the package has no such blocks, so any
        scenario is refused while the kind is registered.
    present : callable
        ``present(scenario, vehicle)`` -> whether the vehicle has a block of this kind
        (default: every vehicle); its signals are the columns of those that have one.
    measures : (str, str) or None
        The output ports of the vehicle's measured state (12,) and position (3,) when the
        block measures the vehicle (see "Measurement" in the module docstring).

    """

    name: str
    layout: int
    build: Callable[[BuildContext, int, schema.Vehicle], Block | None]
    inputs: Callable[[BuildContext, schema.Vehicle], list[tuple[str, str]]] = _no_inputs
    signals: tuple[Signal, ...] = ()
    ssp_problems: Callable[[schema.Scenario], list[str]] | None = field(default=None)
    present: Callable[[schema.Scenario, schema.Vehicle], bool] = _every_vehicle
    measures: tuple[str, str] | None = None


#: the registered kinds, in column order
KINDS: list[BlockKind] = []


def register(kind: BlockKind) -> BlockKind:
    """Add a kind to the registry (after those registered before); return it.

    Raises
    ------
    ScenarioError
        When a kind of that name or with one of its signal names is registered already.

    """
    names = {s.name for k in KINDS for s in k.signals}
    clash = names & {s.name for s in kind.signals}
    if any(k.name == kind.name for k in KINDS) or clash:
        raise ScenarioError(f"block kind {kind.name!r} is registered already, or its signals "
                            f"{sorted(clash)} are another kind's")
    KINDS.append(kind)
    return kind


def unregister(name: str) -> None:
    """Remove the kind ``name`` from the registry (nothing when it is not there)."""
    KINDS[:] = [k for k in KINDS if k.name != name]


@contextmanager
def registered(kind: BlockKind) -> Iterator[BlockKind]:
    """Register ``kind`` for the duration of a ``with`` block."""
    register(kind)
    try:
        yield kind
    finally:
        unregister(kind.name)


def kind(name: str) -> BlockKind:
    """The registered kind ``name`` (KeyError when there is none)."""
    return {k.name: k for k in KINDS}[name]


def signal_names(scenario: schema.Scenario, vehicle: schema.Vehicle) -> tuple[str, ...]:
    """The signal names of ``vehicle``, in column order.

    The signals of its role of every kind the vehicle has; a follower with delay
    compensation has its leader prediction (``leader_pred_x/y/z``,
    :data:`~cosim_formation.scenario.schema.PREDICTION_SIGNALS`) after them.
    """
    names = tuple(s.name for k in KINDS if k.present(scenario, vehicle)
                  for s in k.signals if vehicle.role in s.roles)
    if vehicle.role == "follower" and scenario.compensation(vehicle.name) != "none":
        return (*names, *schema.PREDICTION_SIGNALS)
    return names


def record_problems(scenario: schema.Scenario) -> list[str]:
    """The ``[simulation] record`` entries that name no vehicle or no signal, one line each."""
    if scenario.simulation.record is None:
        return []
    vehicles = {v.name: v for v in scenario.vehicles}
    problems = []
    for i, name in enumerate(scenario.simulation.record):
        vehicle, _, signal = name.partition(".")
        if vehicle not in vehicles:
            problems.append(f"simulation.record[{i}]: {name!r} names no vehicle "
                            f"(allowed: vehicle.signal with vehicles {list(vehicles)})")
            continue
        allowed = signal_names(scenario, vehicles[vehicle])
        if signal not in allowed:
            problems.append(f"simulation.record[{i}]: {vehicle!r} has no signal "
                            f"{signal!r} (allowed: {', '.join(allowed)})")
    return problems


# --- the built-in kinds ---------------------------------------------------------------
def _plant(ctx: BuildContext, i: int, vehicle: schema.Vehicle) -> Block:
    from cosim_formation.fmu.description import load_description
    from cosim_formation.fmu.isolation import decide
    from cosim_formation.fmu.plant import plant_block  # fmpy is imported only when built

    x0, y0, z0 = vehicle.position
    start = {"m": vehicle.mass, "g": ctx.scenario.design.g, "x0": x0, "y0": y0, "z0": z0,
             **vehicle.parameters}
    path = ctx.plants[vehicle.name]
    if vehicle.call_timeout is not None:
        try:
            isolated, why = decide(load_description(path), asked=vehicle.isolation,
                                   rule=ctx.policy.isolation)
        except CosimError as exc:
            raise ScenarioError(f"{ctx.path}: vehicles[{i}].plant: {exc}") from exc
        if not isolated:
            raise ScenarioError(
                f"{ctx.path}: vehicles[{i}].call_timeout: the plant runs in this process "
                f"({why}), where a time limit cannot be enforced; add isolation = "
                '"process" or leave call_timeout out')
    try:
        # ports U (u1..u4) and X (the paper's state order); the plant interface is checked;
        # the run's policy (from [simulation] isolation) isolates it unless the vehicle says
        return plant_block(f"{vehicle.name}__plant", path, vector=True, start=start,
                           tolerance=vehicle.tolerance, mapping=vehicle.mapping(),
                           isolation=vehicle.isolation, call_timeout=vehicle.call_timeout)
    except CosimError as exc:
        raise ScenarioError(f"{ctx.path}: vehicles[{i}].plant: {exc}") from exc


def _tolerance_problems(sc: schema.Scenario) -> list[str]:
    return [f"vehicles[{i}].tolerance: {v.tolerance}; SSP cannot pass an integrator "
            "tolerance to the FMU's setup (leave it out)"
            for i, v in enumerate(sc.vehicles) if v.tolerance is not None]


def _leader_ctrl(ctx: BuildContext, i: int, vehicle: schema.Vehicle) -> Block | None:
    if vehicle.role != "leader":
        return None  # the followers' controllers are one bank block
    return LeaderController(f"{vehicle.name}__ctrl", design=ctx.leader_design)


def _ctrl_inputs(ctx: BuildContext, vehicle: schema.Vehicle) -> list[tuple[str, str]]:
    p = ctx.ports(vehicle)
    v, ctrl = p["v"], p["ctrl"]
    if vehicle.role == "leader":
        wires = [(f"{COMMAND}.r", f"{ctrl}r")]
    else:
        leader = p["leader"]
        wires = [(f"{FORMATION}.{v}", f"{ctrl}d")]
        if ctx.scenario.compensation(v) == "none":
            # otherwise the builder routes the leader's data through the prediction block
            wires += [(f"{CHANNEL}.{v}__{leader}__states", f"{ctrl}xl"),
                      (f"{CHANNEL}.{v}__{leader}__outputs", f"{ctrl}yl")]
    return [*wires, (ctx.measured(vehicle)[0], f"{ctrl}x")]


def _no_ssp_problems(sc: schema.Scenario) -> list[str]:
    return []


_XYZ = "xyz"
register(BlockKind(
    name="out", layout=1,
    build=lambda ctx, i, vehicle: OutputDisturbance(
        f"{vehicle.name}__out",
        axes=disturbance_functions(ctx.scenario.disturbances.output, vehicle.name, 3)),
    inputs=lambda ctx, vehicle: [(f"{vehicle.name}__plant.X", f"{vehicle.name}__out.x_in")],
    signals=tuple(Signal(name, "{v}__out.x_out", j) for j, name in enumerate(STATE_NAMES)),
    ssp_problems=_no_ssp_problems,  # the package carries disturbance FMUs
    measures=("x_out", "y_out")))
register(BlockKind(
    name="plant", layout=0, build=_plant,
    inputs=lambda ctx, vehicle: [(f"{vehicle.name}__in.u_out", f"{vehicle.name}__plant.U")],
    signals=tuple(Signal(f"plant_{a}", "{v}__plant.X", 2 * j) for j, a in enumerate(_XYZ)),
    ssp_problems=_tolerance_problems))
register(BlockKind(
    name="in", layout=3,
    build=lambda ctx, i, vehicle: InputDisturbance(
        f"{vehicle.name}__in",
        channels=disturbance_functions(ctx.scenario.disturbances.input, vehicle.name, 4)),
    inputs=lambda ctx, vehicle: [(f"{ctx.ports(vehicle)['ctrl']}U", f"{vehicle.name}__in.u_in")],
    signals=tuple(Signal(name, "{v}__in.u_out", j) for j, name in enumerate(INPUT_NAMES)),
    ssp_problems=_no_ssp_problems))
register(BlockKind(
    name="mixer", layout=4,
    build=lambda ctx, i, vehicle: MotorMixer(f"{vehicle.name}__mixer", mass=vehicle.mass,
                                             g=ctx.scenario.design.g),
    inputs=lambda ctx, vehicle: [(f"{vehicle.name}__in.u_out", f"{vehicle.name}__mixer.U")],
    signals=tuple(Signal(f"pwm{j + 1}", "{v}__mixer.pwm", j) for j in range(4)),
    ssp_problems=_no_ssp_problems))  # an output only: the flight does not depend on it
register(BlockKind(
    name="ctrl", layout=2, build=_leader_ctrl, inputs=_ctrl_inputs,
    signals=(
        *(Signal(f"r_{a}", f"{COMMAND}.r", j, ("leader",)) for j, a in enumerate(_XYZ)),
        *(Signal(f"d_{a}", f"{FORMATION}.{{v}}", j, ("follower",)) for j, a in enumerate(_XYZ)),
        *(Signal(f"e_{a}", "{ctrl}e_y", j, ("follower",)) for j, a in enumerate(_XYZ)),
        *(Signal(f"leader_{a}", f"{CHANNEL}.{{v}}__{{leader}}__outputs", j, ("follower",))
          for j, a in enumerate(_XYZ)),
        Signal("age_states", f"{CHANNEL}.{{v}}__{{leader}}__states_age", None, ("follower",)),
        Signal("age_outputs", f"{CHANNEL}.{{v}}__{{leader}}__outputs_age", None,
               ("follower",)),
    ),
    ssp_problems=_no_ssp_problems))  # the SSP package carries the controllers


def _noise(ctx: BuildContext, i: int, vehicle: schema.Vehicle) -> Block:
    noise = ctx.scenario.noise_of(vehicle.name)
    assert noise is not None  # present() said so
    seed = ctx.scenario.simulation.seed if noise.seed is None else noise.seed
    return MeasurementNoise(f"{vehicle.name}__noise", sigma=noise.sigma, bias=noise.bias,
                            seed=seed, stream=i)


register(BlockKind(
    name="noise", layout=5, build=_noise,
    inputs=lambda ctx, vehicle: [(ctx.measured(vehicle, before="noise")[0],
                                  f"{vehicle.name}__noise.x_in")],
    signals=tuple(Signal(f"measured_{a}", "{v}__noise.y_out", j) for j, a in enumerate(_XYZ)),
    ssp_problems=_no_ssp_problems,  # the package carries the noise FMU
    present=lambda sc, vehicle: sc.noise_of(vehicle.name) is not None,
    measures=("x_out", "y_out")))
