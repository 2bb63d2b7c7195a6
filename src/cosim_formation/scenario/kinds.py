"""The kinds of per-vehicle blocks of a scenario's diagram, in one registry.

A :class:`BlockKind` says everything the scenario package needs about one kind of block
that every vehicle ``v`` has (named ``{v}__{kind}``): how to build it, where its inputs
come from, which named signals it offers to ``timeseries.csv`` and ``[simulation]
record``, its memory-layout group, and what an SSP package of the formation cannot carry
of it. The builder (:mod:`cosim_formation.scenario.builder`), the record check of the
loader, the columns of the run (:mod:`cosim_formation.scenario.run`) and the SSP check
(:mod:`cosim_formation.ssp.expressible`) all read :data:`KINDS`; adding a kind is one
:func:`register` call (see CONTRIBUTING.md).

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
bank block). Their layout groups are plant, out, ctrl, in, mixer.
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
from cosim_formation.blocks.disturbance import disturbance_functions
from cosim_formation.blocks.units import INPUT_NAMES, STATE_NAMES
from cosim_formation.control import FollowerDesign, LeaderDesign
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.master import Block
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

    """

    scenario: schema.Scenario
    path: Path
    plants: dict[str, Path]
    leader_design: LeaderDesign
    follower_designs: dict[str, FollowerDesign]

    def ports(self, vehicle: schema.Vehicle) -> dict[str, str]:
        """The values of the port templates of :class:`Signal` for ``vehicle``."""
        v = vehicle.name
        ctrl = f"{v}__ctrl." if vehicle.role == "leader" else f"{FOLLOWERS}.{v}__"
        return {"v": v, "leader": self.scenario.leader.name, "ctrl": ctrl}


def _no_inputs(ctx: BuildContext, vehicle: schema.Vehicle) -> list[tuple[str, str]]:
    return []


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

    """

    name: str
    layout: int
    build: Callable[[BuildContext, int, schema.Vehicle], Block | None]
    inputs: Callable[[BuildContext, schema.Vehicle], list[tuple[str, str]]] = _no_inputs
    signals: tuple[Signal, ...] = ()
    ssp_problems: Callable[[schema.Scenario], list[str]] | None = field(default=None)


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
    for k in KINDS:
        if k.name == name:
            return k
    raise KeyError(name)


def signal_names(role: str, *, predicted: bool = False) -> tuple[str, ...]:
    """The signal names of a vehicle of ``role``, in column order.

    ``predicted``: the vehicle is a follower with delay compensation, whose leader
    prediction (``leader_pred_x/y/z``, :data:`~cosim_formation.scenario.schema.
    PREDICTION_SIGNALS`) follows its kinds' signals.
    """
    names = tuple(s.name for k in KINDS for s in k.signals if role in s.roles)
    return (*names, *schema.PREDICTION_SIGNALS) if predicted else names


def record_problems(scenario: schema.Scenario) -> list[str]:
    """The ``[simulation] record`` entries that name no vehicle or no signal, one line each."""
    if scenario.simulation.record is None:
        return []
    roles = {v.name: v.role for v in scenario.vehicles}
    problems = []
    for i, name in enumerate(scenario.simulation.record):
        vehicle, _, signal = name.partition(".")
        if vehicle not in roles:
            problems.append(f"simulation.record[{i}]: {name!r} names no vehicle "
                            f"(allowed: vehicle.signal with vehicles {list(roles)})")
            continue
        allowed = signal_names(roles[vehicle], predicted=roles[vehicle] == "follower"
                               and scenario.compensation(vehicle) != "none")
        if signal not in allowed:
            problems.append(f"simulation.record[{i}]: {vehicle!r} has no signal "
                            f"{signal!r} (allowed: {', '.join(allowed)})")
    return problems


# --- the built-in kinds ---------------------------------------------------------------
def _plant(ctx: BuildContext, i: int, vehicle: schema.Vehicle) -> Block:
    from cosim_formation.fmu.plant import plant_block  # fmpy is imported only when built

    x0, y0, z0 = vehicle.position
    start = {"m": vehicle.mass, "g": ctx.scenario.design.g, "x0": x0, "y0": y0, "z0": z0,
             **vehicle.parameters}
    try:
        # ports U (u1..u4) and X (the paper's state order); the plant interface is checked
        return plant_block(f"{vehicle.name}__plant", ctx.plants[vehicle.name], vector=True,
                           start=start, tolerance=vehicle.tolerance,
                           mapping=vehicle.mapping())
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
    return [*wires, (f"{v}__out.x_out", f"{ctrl}x")]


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
    ssp_problems=_no_ssp_problems))  # the package carries disturbance FMUs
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
