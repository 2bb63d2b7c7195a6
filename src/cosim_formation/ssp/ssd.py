"""Write a system of FMUs as an SSP 1.0 ``SystemStructure.ssd``, and its parameter sets.

The namespaces keep the prefixes of the SSP standard (``ssd``, ``ssc``, ``ssv``) and of
the Open Simulation Platform's annotations (``osp``), which some tools (ECOS) match
literally. Each component carries its step size hint as ``osp:StepSizeHint`` and binds one
parameter set file ``ssv/<component>.ssv``; all these sets have one name
(:data:`PARAMETER_SET`), so a tool that selects parameter sets by name applies them
together. The default experiment has the start and stop time and, as
``osp:FixedStepAlgorithm``, the base step.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping

from cosim_formation.ssp.system import SystemSpec

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_TYPE = "com.opensimulationplatform"
NAMESPACES = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS}
#: name of the parameter set every component binds
PARAMETER_SET = "initialValues"

for _prefix, _uri in NAMESPACES.items():
    ET.register_namespace(_prefix, _uri)


def qname(prefix: str, tag: str) -> str:
    """``tag`` in the namespace of ``prefix`` (a key of :data:`NAMESPACES`), ``{uri}tag``."""
    return f"{{{NAMESPACES[prefix]}}}{tag}"


def ssd_xml(system: SystemSpec, *, resources: Mapping[str, str]) -> bytes:
    """The ``SystemStructure.ssd`` of ``system``: UTF-8, with the XML declaration.

    Parameters
    ----------
    system : SystemSpec
        The components, connections and experiment.
    resources : mapping of str to str
        Component name -> its FMU's path inside the package (``resources/...``).

    """
    root = ET.Element(qname("ssd", "SystemStructureDescription"),
                      {"name": system.name, "version": "1.0"})
    sys_el = ET.SubElement(root, qname("ssd", "System"),
                           {"name": system.name, "description": system.description})
    elements = ET.SubElement(sys_el, qname("ssd", "Elements"))
    kinds = _connector_kinds(system)
    for comp in system.components:
        el = ET.SubElement(elements, qname("ssd", "Component"),
                           {"name": comp.name, "source": resources[comp.name]})
        connectors = ET.SubElement(el, qname("ssd", "Connectors"))
        for variable, kind in kinds.get(comp.name, {}).items():
            c = ET.SubElement(connectors, qname("ssd", "Connector"),
                              {"name": variable, "kind": kind})
            ET.SubElement(c, qname("ssc", "Real"))
        if comp.parameters:
            bindings = ET.SubElement(el, qname("ssd", "ParameterBindings"))
            ET.SubElement(bindings, qname("ssd", "ParameterBinding"),
                          {"source": f"ssv/{comp.name}.ssv"})
        annotations = ET.SubElement(el, qname("ssd", "Annotations"))
        annotation = ET.SubElement(annotations, qname("ssc", "Annotation"), {"type": OSP_TYPE})
        ET.SubElement(annotation, qname("osp", "StepSizeHint"), {"value": repr(comp.step)})
    connections = ET.SubElement(sys_el, qname("ssd", "Connections"))
    for conn in system.connections:
        ET.SubElement(connections, qname("ssd", "Connection"), {
            "startElement": conn.start[0], "startConnector": conn.start[1],
            "endElement": conn.end[0], "endConnector": conn.end[1]})
    experiment = ET.SubElement(root, qname("ssd", "DefaultExperiment"),
                               {"startTime": "0", "stopTime": repr(system.stop_time)})
    annotations = ET.SubElement(experiment, qname("ssd", "Annotations"))
    annotation = ET.SubElement(annotations, qname("ssc", "Annotation"), {"type": OSP_TYPE})
    algorithm = ET.SubElement(annotation, qname("osp", "Algorithm"))
    ET.SubElement(algorithm, qname("osp", "FixedStepAlgorithm"),
                  {"baseStepSize": repr(system.base_step)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def ssv_xml(parameters: Mapping[str, float | int], *, name: str = PARAMETER_SET) -> bytes:
    """An SSP 1.0 parameter set (``.ssv``, as :func:`ssd_xml`): ints as Integer, the rest as Real.

    Reals are written with 17 digits, infinities as ``INF`` / ``-INF`` (xs:double).
    """
    root = ET.Element(qname("ssv", "ParameterSet"), {"version": "1.0", "name": name})
    params = ET.SubElement(root, qname("ssv", "Parameters"))
    for variable, value in parameters.items():
        p = ET.SubElement(params, qname("ssv", "Parameter"), {"name": variable})
        if isinstance(value, int) and not isinstance(value, bool):
            ET.SubElement(p, qname("ssv", "Integer"), {"value": str(value)})
        else:
            ET.SubElement(p, qname("ssv", "Real"), {"value": _double(float(value))})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _double(value: float) -> str:
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(value)


def _connector_kinds(system: SystemSpec) -> dict[str, dict[str, str]]:
    """Every connected variable, and every output that is a signal of the flight.

    A tool records a system's connectors: the signals (the mixer's PWM values, say) are
    connectors even where nothing reads them.
    """
    kinds: dict[str, dict[str, str]] = {}
    for conn in system.connections:
        kinds.setdefault(conn.start[0], {})[conn.start[1]] = "output"
        kinds.setdefault(conn.end[0], {})[conn.end[1]] = "input"
    for component, variable in system.signals.values():
        kinds.setdefault(component, {}).setdefault(variable, "output")
    return kinds
