"""Read an SSP's ``SystemStructure.ssd`` with fmpy, into plain data.

Part of ``fmu/`` because it is the package that may import fmpy; :mod:`cosim_formation.ssp`
reads SSP packages through :func:`read_system_structure` and never sees fmpy's types.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SsdElement:
    """One element of the system: an FMU component (``kind == "Component"``) or another."""

    name: str
    kind: str
    source: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    parameters: dict[str, str]


@dataclass(frozen=True)
class SsdSystem:
    """The top-level system: its elements and its connections.

    ``connections`` holds ``(start element, start connector, end element, end connector)``;
    an element is ``None`` where the connection uses the system's own connectors.
    """

    name: str
    elements: tuple[SsdElement, ...]
    connections: tuple[tuple[str | None, str, str | None, str], ...]


def read_system_structure(path: str) -> SsdSystem:
    """Read and validate the ``SystemStructure.ssd`` of the SSP package ``path``.

    Raises
    ------
    Exception
        Whatever fmpy raises for a file that is not a valid SSD (it raises a bare
        ``Exception`` for a schema violation); the caller names the file.

    """
    from fmpy.ssp.ssd import Component, read_ssd

    ssd = read_ssd(path, validate=True)
    elements = []
    for element in ssd.system.elements:
        kinds: dict[str, list[str]] = {"input": [], "output": []}
        parameters: dict[str, str] = {}
        if isinstance(element, Component):
            for connector in element.connectors:
                kinds.setdefault(connector.kind, []).append(connector.name)
            for binding in element.parameterBindings:
                for parameter_set in binding.parameterValues:
                    for p in parameter_set.parameters:
                        name = p.name.removeprefix(binding.prefix) if binding.prefix else p.name
                        parameters[name] = p.value
        elements.append(SsdElement(
            name=element.name,
            kind="Component" if isinstance(element, Component) else type(element).__name__,
            source=getattr(element, "source", ""),
            inputs=tuple(kinds["input"]), outputs=tuple(kinds["output"]),
            parameters=parameters))
    connections = tuple((c.startElement, c.startConnector, c.endElement, c.endConnector)
                        for c in ssd.system.connections)
    return SsdSystem(name=ssd.system.name, elements=tuple(elements), connections=connections)
