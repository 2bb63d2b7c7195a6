"""The scenario's diagram as a system of FMUs: derived from the built diagram, block by block.

Each block of the diagram the scenario builder makes says what it is as FMU instances
(:meth:`~cosim_formation.master.block.Block.fmu_form`): a block with a C core is one
instance of its core's FMU; a plant is its FMU file; the controllers are models of the
Modelica library's ``Controllers`` package; a disturbance that adds nothing is no
instance (its outputs are its inputs). :func:`diagram_system` wires the instances with the
diagram's own connections, element by element, following those aliases, adds the wires
inside each block's form, and places every named signal of the flight. Nothing of the
formation is wired here by hand, so the package is the diagram our master flies. The FMU
file of each instance, with the instance's values as its own defaults, comes from the
caller (:class:`cosim_formation.ssp.fmus.PackageFmus`).

Timing: :mod:`cosim_formation.ssp.timing` (every hint h, the base step h / n).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from cosim_formation.errors import ScenarioError, SspError
from cosim_formation.master import Endpoint
from cosim_formation.master.forms import Alias, Element, FmuComponent, FmuForm
from cosim_formation.scenario.loader import LoadedScenario
from cosim_formation.ssp.expressible import check_expressible

if TYPE_CHECKING:
    from cosim_formation.scenario.builder import Flight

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


#: the FMU file of an instance (a :class:`cosim_formation.ssp.fmus.PackageFmus`)
ComponentFmus = Callable[[FmuComponent], Path]


def formation_system(loaded: LoadedScenario, *, fmus: ComponentFmus) -> SystemSpec:
    """The system of FMUs of a scenario: its built diagram, derived block by block.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario (checked with :func:`~cosim_formation.ssp.expressible.check_expressible`).
    fmus : callable
        ``fmus(component)`` -> the FMU file of an instance.

    Raises
    ------
    ScenarioError
        When the scenario has a feature the package cannot carry, a block has no FMU
        form, a plant FMU lacks the plant interface, or the design fails.
    SspError
        When the FMUs' feedthrough forms an algebraic loop.

    """
    from cosim_formation.scenario.builder import build

    check_expressible(loaded)
    sc = loaded.scenario
    flight = build(loaded)
    return diagram_system(flight, name=loaded.path.stem, step=sc.simulation.step,
                          stop_time=sc.simulation.stop_time, fmus=fmus,
                          description=sc.title or f"formation of {loaded.path.name}",
                          where=str(loaded.path))


def diagram_system(flight: Flight, *, name: str, step: float, stop_time: float,
                   fmus: ComponentFmus, description: str = "",
                   where: str = "diagram") -> SystemSpec:
    """The system of FMUs of a built flight's diagram (see the module docstring).

    Raises
    ------
    ScenarioError
        A block without an FMU form.

    """
    wiring = flight.diagram.check()
    forms: dict[str, FmuForm] = {}
    for b in wiring.blocks:
        form = b.fmu_form(step=step)
        if form is None:
            raise ScenarioError(f"{where}: block {b.name!r} ({type(b).__name__}) has no "
                                "FMU form, so an SSP package cannot carry it")
        forms[b.name] = form
    components = [Component(c.name, fmus(c), step, dict(c.parameters))
                  for form in forms.values() for c in form.components]

    def source(end: Endpoint, index: int) -> Element:
        item = forms[end.block].outputs[end.port][index]
        while isinstance(item, Alias):  # an output that is one of the block's inputs
            end = wiring.sources[Endpoint(end.block, item.port)]
            index, item = item.index, forms[end.block].outputs[end.port][item.index]
        return item

    connections = [Connection(*wire) for form in forms.values() for wire in form.connections]
    for dst, src in wiring.sources.items():
        for index, sinks in enumerate(forms[dst.block].inputs[dst.port]):
            connections += [Connection(source(src, index), sink) for sink in sinks]
    signals = {}
    for signal, (port, element) in flight.signals.items():
        block, _, port_name = port.partition(".")
        signals[signal] = source(Endpoint(block, port_name), element or 0)
    return timed_system(name, step=step, stop_time=stop_time, components=components,
                        connections=connections, description=description, signals=signals)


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

    names = [c.name for c in components]
    if len(set(names)) != len(names):
        raise SspError(f"system {name}: two components of one name in {names}")
    feed = {c.name: timing.has_feedthrough(c.fmu) for c in components}
    edges = [(c.start[0], c.end[0]) for c in connections]
    depths = timing.feedthrough_depths(feed, edges)
    n = timing.sub_steps(depths, edges)
    return SystemSpec(name=name, step=step, base_step=step / n, stop_time=stop_time,
                      components=tuple(replace(c, step=step) for c in components),
                      connections=tuple(connections), description=description,
                      signals=dict(signals or {}), depths=depths)
