"""The FMI 3.0 modelDescription.xml and sources/buildDescription.xml of an exported model.

The same model, value references and units as the FMI 2.0 description
(:mod:`cosim_formation.export.model_description`), in FMI 3.0 form: ``Float64`` variables,
the independent variable ``time`` (value reference ``Layout.nv``, one past the model's own),
``derivative`` attributes and ``ModelStructure`` dependencies that name value references
(``Output``, ``ContinuousStateDerivative``, ``InitialUnknown``), and the C files listed in
``sources/buildDescription.xml`` instead of the model description. Deterministic like the
FMI 2.0 one: the same model gives the same bytes.
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET

from cosim_formation.export.codegen import DEFAULT_TOLERANCE, Layout, start_values
from cosim_formation.export.frontend import FlatModel
from cosim_formation.export.model_description import (
    ToolVersions,
    derivative_unit,
    log_categories_and_experiment,
    model_guid,
    structure_unknowns,
    unit_definitions,
    units_used,
)
from cosim_formation.export.package import build_description_element

_XML_DECLARATION = b'<?xml version="1.0" encoding="UTF-8"?>\n'


def time_value_reference(model: FlatModel) -> int:
    """Value reference of the independent variable ``time``: one past the model's own."""
    return Layout.of(model).nv


def instantiation_token(model: FlatModel, tools: ToolVersions) -> str:
    """The FMI 3.0 instantiation token: a name-based UUID of the FMI 2.0 GUID.

    It changes whenever the model's variables or equations change, and differs from the
    FMI 2.0 GUID of the same model, so that the binaries of the two are never mixed up.
    """
    digest = hashlib.sha256(("FMI 3.0 " + model_guid(model, tools)).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


def _serialize(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return _XML_DECLARATION + ET.tostring(root, encoding="utf-8") + b"\n"


def build_description_xml(model: FlatModel, *, sources: list[str]) -> bytes:
    """The ``sources/buildDescription.xml``: the C files to compile, in C99.

    Parameters
    ----------
    model : FlatModel
        The model (its identifier names the build configuration).
    sources : list of str
        The C files in ``sources/`` to compile (headers are found in ``sources/`` too).

    Returns
    -------
    bytes
        UTF-8 XML.

    """
    return _serialize(build_description_element(model.identifier, sources=sources))


def model_description3_xml(model: FlatModel, *, token: str, tools: ToolVersions) -> bytes:
    """The FMI 3.0 modelDescription.xml of ``model``.

    Parameters
    ----------
    model : FlatModel
        The model.
    token : str
        From :func:`instantiation_token`.
    tools : ToolVersions
        Written into ``generationTool``.

    Returns
    -------
    bytes
        UTF-8 XML.

    """
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0",
        "modelName": model.name,
        "instantiationToken": token,
        "description": model.description,
        "generationTool": tools.text(),
        "variableNamingConvention": "structured",
    })
    common = {
        "modelIdentifier": model.identifier,
        "canGetAndSetFMUState": "true",
        "canSerializeFMUState": "true",
        "providesDirectionalDerivatives": "true",
        "providesAdjointDerivatives": "true",
    }
    ET.SubElement(root, "ModelExchange", common)
    ET.SubElement(root, "CoSimulation", {**common,
                                         "canHandleVariableCommunicationStepSize": "true"})
    unit_definitions(root, sorted({*units_used(model), "s"}))  # and s for time
    log_categories_and_experiment(root)
    _model_variables(root, model)
    _model_structure(root, model)
    return _serialize(root)


def _float64(parent: ET.Element, attrs: dict[str, str]) -> None:
    ET.SubElement(parent, "Float64", attrs)


def _model_variables(root: ET.Element, model: FlatModel) -> None:
    layout = Layout.of(model)
    starts = start_values(model)
    calculated = model.start_is_calculated()
    variables = ET.SubElement(root, "ModelVariables")
    _float64(variables, {"name": "time", "valueReference": str(time_value_reference(model)),
                         "description": "Simulation time", "causality": "independent",
                         "variability": "continuous", "unit": "s"})
    for i, state in enumerate(model.states):
        vr = layout.vr_x + i
        causality = "output" if state.name in model.outputs else "local"
        attrs = {"name": state.name, "valueReference": str(vr), "description": state.description,
                 "causality": causality, "variability": "continuous"}
        if calculated[i]:
            attrs["initial"] = "calculated"
        else:
            attrs["initial"] = "exact"
            attrs["start"] = repr(starts[vr])
        if state.unit:
            attrs["unit"] = state.unit
        _float64(variables, attrs)
    for i, state in enumerate(model.states):
        _float64(variables, {"name": f"der({state.name})",
                             "valueReference": str(layout.vr_dx + i),
                             "description": f"Time derivative of {state.name}",
                             "causality": "local", "variability": "continuous",
                             "initial": "calculated", "unit": derivative_unit(state.unit),
                             "derivative": str(layout.vr_x + i)})
    for i, var in enumerate(model.inputs):
        _float64(variables, {"name": var.name, "valueReference": str(layout.vr_u + i),
                             "description": var.description, "causality": "input",
                             "variability": "continuous", "start": repr(var.start),
                             **({"unit": var.unit} if var.unit else {})})
    for i, par in enumerate(model.parameters):
        attrs = {"name": par.name, "valueReference": str(layout.vr_p + i),
                 "description": par.description, "causality": "parameter",
                 "variability": "fixed", "initial": "exact", "start": repr(par.value)}
        if par.unit:
            attrs["unit"] = par.unit
        if par.min is not None:
            attrs["min"] = repr(par.min)
        if par.max is not None:
            attrs["max"] = repr(par.max)
        _float64(variables, attrs)
    _float64(variables, {"name": "tolerance", "valueReference": str(layout.vr_tol),
                         "description": "Relative and absolute tolerance of the embedded "
                         "Dormand-Prince 5(4) integrator (Co-Simulation); a tolerance given "
                         "to fmi3EnterInitializationMode takes its place",
                         "causality": "parameter", "variability": "fixed", "initial": "exact",
                         "start": repr(DEFAULT_TOLERANCE), "unit": "1", "min": "0.0"})
    for i, output in enumerate(model.algebraic_outputs):
        _float64(variables, {"name": output.name, "valueReference": str(layout.vr_ya + i),
                             "description": output.description, "causality": "output",
                             "variability": "continuous", "initial": "calculated",
                             **({"unit": output.unit} if output.unit else {})})


def _unknown(parent: ET.Element, tag: str, vr: int, deps: list[int]) -> None:
    ET.SubElement(parent, tag, {"valueReference": str(vr),
                                "dependencies": " ".join(map(str, deps))})


def _model_structure(root: ET.Element, model: FlatModel) -> None:
    outputs, derivatives, initial = structure_unknowns(model, base=0)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, unknowns in (("Output", outputs), ("ContinuousStateDerivative", derivatives),
                          ("InitialUnknown", initial)):
        for vr, deps in unknowns:
            _unknown(structure, tag, vr, deps)
