"""The FMI 3.0 modelDescription.xml of an exported model.

The same model, value references and units as the FMI 2.0 description
(:mod:`cosim_formation.export.model_description`), in FMI 3.0 form: ``Float64`` variables,
the independent variable ``time`` (value reference ``Layout.nv``, one past the model's own),
``derivative`` attributes and ``ModelStructure`` dependencies that name value references
(``Output``, ``ContinuousStateDerivative``, ``InitialUnknown``), and the C files listed in
``sources/buildDescription.xml`` (:func:`~cosim_formation.export.package.
build_description_element`) instead of the model description. Deterministic like the FMI
2.0 one: the same model gives the same bytes.
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET

from cosim_formation.export.codegen import Layout
from cosim_formation.export.frontend import FlatModel
from cosim_formation.export.model_description import (
    ToolVersions,
    log_categories_and_experiment,
    model_guid,
    model_variables,
    serialize,
    structure_unknowns,
    unit_definitions,
    units_used,
)


def instantiation_token(model: FlatModel, tools: ToolVersions) -> str:
    """The FMI 3.0 instantiation token: a name-based UUID of the FMI 2.0 GUID.

    It changes whenever the model's variables or equations change, and differs from the
    FMI 2.0 GUID of the same model, so that the binaries of the two are never mixed up.
    """
    digest = hashlib.sha256(("FMI 3.0 " + model_guid(model, tools)).encode()).digest()
    return "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"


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
    return serialize(root)


#: the order of the attributes of a ``Float64`` variable after its own
FLOAT64_ORDER = ("start", "unit", "min", "max", "derivative")


def _model_variables(root: ET.Element, model: FlatModel) -> None:
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", {
        "name": "time", "valueReference": str(Layout.of(model).nv),
        "description": "Simulation time", "causality": "independent",
        "variability": "continuous", "unit": "s"})
    for attrs, typed in model_variables(model, base=0, setup="fmi3EnterInitializationMode"):
        ET.SubElement(variables, "Float64",
                      {**attrs, **{k: typed[k] for k in FLOAT64_ORDER if k in typed}})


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
