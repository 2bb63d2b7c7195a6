"""The formation of the paper's Fig. 3 as a system of FMUs: components, connections, values.

For the leader ``L`` and each follower ``F`` of a scenario (component names)::

    L_plant --X--> L_ctrl (LeaderStateFeedback) --U--> L_plant        r: start values
    L_plant --X--> F_link (LinkHold) --X_L--> F_ctrl, --Y_L--> F_integrator
    F_plant --X--> F_ctrl (FollowerFeedback) --U--> F_plant           d: start values
    F_plant --Y--> F_integrator (TrackingErrorIntegrator) --e_y--> F_ctrl

Timing. The plants, the links and the integrators step at the scenario's step h; the
controllers, whose outputs follow their inputs directly, carry a step size hint of h/2,
and the system's base step is h/2. A Jacobi master that passes values only between steps
(ECOS) then hands a controller the plant's state X(t_k) half a step before the plant's
next step, and the plant steps over [t_k, t_k+1] with U(t_k), as in our master, which
evaluates the controllers at t_k in feedthrough order (ECOS also re-reads every FMU's
outputs after setting its inputs, so there it is the base step h/2 that matters; at the
base step h it answers one step late). The link's outputs are its states (no
feedthrough): at t_k they hold the leader's state of t_k-1, the channel's smallest delay,
in both masters. The integrator steps with the plants, so e_y advances by forward Euler,
e_y(t_k+1) = e_y(t_k) + h (Y_F(t_k) - Y_L(t_k-1) - d), like the Python controller's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from cosim_formation.blocks.units import STATE_NAMES
from cosim_formation.errors import CosimError, ScenarioError
from cosim_formation.export.controller_parameters import follower_parameters, leader_parameters
from cosim_formation.scenario import schema
from cosim_formation.scenario.builder import design
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.ssp.expressible import check_expressible, constant_command

LEADER_CONTROLLER = "LeaderStateFeedback"
FOLLOWER_FEEDBACK = "FollowerFeedback"
INTEGRATOR = "TrackingErrorIntegrator"
LINK = "LinkHold"
#: the controller FMUs a formation package needs
CONTROLLER_MODELS = (LEADER_CONTROLLER, FOLLOWER_FEEDBACK, INTEGRATOR, LINK)
#: the link's time constant as a fraction of the step: exp(-100) is below rounding
LINK_TIME_CONSTANT = 0.01
#: integrator tolerance of the link FMU (its state converges to the input within it)
LINK_TOLERANCE = 1e-12
INPUTS = ("u1", "u2", "u3", "u4")
AXES = ("x", "y", "z")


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
    parameters : dict of str to float
        Start values (parameters and unconnected inputs).

    """

    name: str
    fmu: Path
    step: float
    parameters: dict[str, float] = field(default_factory=dict)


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
        Communication step of the plants, s.
    base_step : float
        The master's base step, s (the smallest step size hint).
    stop_time : float
        End of the experiment, s.
    components : tuple of Component
    connections : tuple of Connection
    description : str
        One line about the system.

    """

    name: str
    step: float
    base_step: float
    stop_time: float
    components: tuple[Component, ...]
    connections: tuple[Connection, ...]
    description: str = ""


def formation_system(loaded: LoadedScenario, *, controllers: Mapping[str, Path]) -> SystemSpec:
    """The system of FMUs of a scenario that SSP can express.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario (checked with :func:`~cosim_formation.ssp.expressible.check_expressible`).
    controllers : mapping of str to Path
        FMU of each of :data:`CONTROLLER_MODELS`.

    Raises
    ------
    ScenarioError
        When the scenario has a feature SSP cannot express, a plant FMU lacks the plant
        interface, or the design fails.

    """
    check_expressible(loaded)
    sc = loaded.scenario
    h = sc.simulation.step
    leader_design, follower_designs = design(loaded)
    leader = sc.leader
    components = [_plant(loaded, leader), Component(
        f"{leader.name}_ctrl", controllers[LEADER_CONTROLLER], h / 2,
        {**leader_parameters(leader_design),
         **{f"r_{a}": r for a, r in zip(AXES, constant_command(sc), strict=True)}})]
    connections = _states(f"{leader.name}_plant", f"{leader.name}_ctrl")
    connections += _inputs(f"{leader.name}_ctrl", f"{leader.name}_plant")
    for f in sc.followers:
        d = {f"d_{a}": v for a, v in zip(AXES, sc.formation.separation[f.name], strict=True)}
        components += [
            _plant(loaded, f),
            Component(f"{f.name}_link", controllers[LINK], h,
                      {"T": LINK_TIME_CONSTANT * h, "tolerance": LINK_TOLERANCE,
                       **{f"{a}0": p for a, p in zip(AXES, leader.position, strict=True)}}),
            Component(f"{f.name}_integrator", controllers[INTEGRATOR], h, dict(d)),
            Component(f"{f.name}_ctrl", controllers[FOLLOWER_FEEDBACK], h / 2,
                      {**follower_parameters(follower_designs[f.name]), **d}),
        ]
        plant, link, integ, ctrl = (f"{f.name}_{s}" for s in
                                    ("plant", "link", "integrator", "ctrl"))
        connections += _states(f"{leader.name}_plant", link)
        connections += _states(plant, ctrl)
        connections += [Connection((link, f"{s}_L"), (ctrl, f"{s}_L")) for s in STATE_NAMES]
        connections += [Connection((plant, a), (integ, a)) for a in AXES]
        connections += [Connection((link, f"{a}_L"), (integ, f"yl_{a}")) for a in AXES]
        connections += [Connection((integ, f"ey_{a}"), (ctrl, f"ey_{a}")) for a in AXES]
        connections += _inputs(ctrl, plant)
    return SystemSpec(name=loaded.path.stem, step=h, base_step=h / 2,
                      stop_time=sc.simulation.stop_time, components=tuple(components),
                      connections=tuple(connections),
                      description=sc.title or f"formation of {loaded.path.name}")


def _plant(loaded: LoadedScenario, vehicle: schema.Vehicle) -> Component:
    from cosim_formation.fmu.description import load_description
    from cosim_formation.fmu.plant import check_plant_interface

    i = loaded.scenario.vehicles.index(vehicle)
    try:
        check_plant_interface(load_description(loaded.plants[vehicle.name]),
                              where=f"vehicle {vehicle.name!r}")
    except CosimError as exc:
        raise ScenarioError(f"{loaded.path}: vehicles[{i}].plant: {exc}") from exc
    x0, y0, z0 = vehicle.position
    start = {"m": vehicle.mass, "g": loaded.scenario.design.g, "x0": x0, "y0": y0, "z0": z0,
             **vehicle.parameters}
    return Component(f"{vehicle.name}_plant", loaded.plants[vehicle.name],
                     loaded.scenario.simulation.step, start)


def _states(source: str, sink: str) -> list[Connection]:
    return [Connection((source, s), (sink, s)) for s in STATE_NAMES]


def _inputs(source: str, sink: str) -> list[Connection]:
    return [Connection((source, u), (sink, u)) for u in INPUTS]
