"""The FMI 2.0 and 3.0 modelDescription.xml of an exported model.

Deterministic: the same model gives the same bytes (no date, attributes in a fixed order,
the GUID a hash of the model's interface and equations).

Variables come in value-reference order (see :class:`~cosim_formation.export.codegen.Layout`):
states (outputs of the plant), their derivatives, inputs, parameters, the integrator
tolerance, algebraic outputs. ``ModelStructure`` lists the outputs, the derivatives and the
initial unknowns with their dependencies, computed from the sparsity of the CasADi
expressions.

FMI 3.0 (:func:`model_description3_xml`) has the same model, value references and units
in its own form: ``Float64`` variables, the independent variable ``time`` (value reference
``Layout.nv``, one past the model's own), ``derivative`` attributes and ``ModelStructure``
dependencies that name value references (``Output``, ``ContinuousStateDerivative``,
``InitialUnknown``), and the C files listed in ``sources/buildDescription.xml``
(:func:`~cosim_formation.export.package.build_description_element`) instead of the model
description.
"""

from __future__ import annotations

import hashlib
import uuid
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import casadi as ca

from cosim_formation import __version__
from cosim_formation.export.codegen import DEFAULT_TOLERANCE, Layout, start_values
from cosim_formation.export.frontend import FlatModel
from cosim_formation.export.units import BASE_UNITS, base_unit_exponents

DEFAULT_STOP_TIME = 10.0
XML_DECLARATION = b'<?xml version="1.0" encoding="UTF-8"?>\n'
DEFAULT_STEP_SIZE = 0.01


@dataclass(frozen=True)
class ToolVersions:
    """Versions of the tools that build an FMU, written into ``generationTool``."""

    pymoca: str
    casadi: str

    @classmethod
    def installed(cls) -> ToolVersions:
        """The versions installed in this environment."""
        import pymoca

        return cls(pymoca=pymoca.__version__, casadi=ca.__version__)

    def text(self) -> str:
        """E.g. ``cosim-formation 0.1.0 (pymoca 0.12.0, casadi 3.7.2)``."""
        return f"cosim-formation {__version__} (pymoca {self.pymoca}, casadi {self.casadi})"


def model_guid(model: FlatModel, tools: ToolVersions) -> str:
    """A GUID that changes whenever the model's variables or equations change.

    Returns
    -------
    str
        ``{8-4-4-4-12}`` hex digits, a name-based UUID of a SHA-256 digest.

    """
    digest = hashlib.sha256()
    for part in (
        model.name,
        tools.text(),
        repr([(v.name, v.unit) for v in model.states]),
        repr([(v.name, v.unit, v.start) for v in model.inputs]),
        repr([(v.name, v.unit, v.value) for v in model.parameters]),
        repr(model.outputs),
        str(model.derivatives),
        str(model.algebraic_output_values),
        str(model.start),
    ):
        digest.update(part.encode())
        digest.update(b"\0")
    return "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=5)) + "}"


def model_description_xml(
    model: FlatModel, *, guid: str, sources: list[str], tools: ToolVersions
) -> bytes:
    """The modelDescription.xml of ``model``.

    Parameters
    ----------
    model : FlatModel
        The model.
    guid : str
        From :func:`model_guid`.
    sources : list of str
        The C files in ``sources/`` to compile, listed under ``SourceFiles``.
    tools : ToolVersions
        Written into ``generationTool``.

    Returns
    -------
    bytes
        UTF-8 XML.

    """
    root = ET.Element(
        "fmiModelDescription",
        {
            "fmiVersion": "2.0",
            "modelName": model.name,
            "guid": guid,
            "description": model.description,
            "generationTool": tools.text(),
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": "0",
        },
    )
    _interfaces(root, model, sources)
    unit_definitions(root, units_used(model))
    log_categories_and_experiment(root)
    _model_variables(root, model)
    _model_structure(root, model)
    return serialize(root)


def serialize(root: ET.Element) -> bytes:
    """``root`` indented by two spaces as UTF-8 XML with a declaration (FMI 2.0 and 3.0)."""
    ET.indent(root, space="  ")
    return XML_DECLARATION + ET.tostring(root, encoding="utf-8") + b"\n"


def _interfaces(root: ET.Element, model: FlatModel, sources: list[str]) -> None:
    common = {
        "modelIdentifier": model.identifier,
        "needsExecutionTool": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false",
        "canNotUseMemoryManagementFunctions": "true",
        "canGetAndSetFMUstate": "true",
        "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "true",
    }
    me = ET.SubElement(root, "ModelExchange", {**common,
                                                "completedIntegratorStepNotNeeded": "true"})
    cs = ET.SubElement(root, "CoSimulation", {
        **common,
        "canHandleVariableCommunicationStepSize": "true",
        "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0",
        "canRunAsynchronuously": "false",
    })
    for element in (me, cs):
        files = ET.SubElement(element, "SourceFiles")
        for name in sources:
            ET.SubElement(files, "File", {"name": name})


def units_used(model: FlatModel) -> list[str]:
    """Every unit the model description uses, sorted (derivatives' and ``1`` included)."""
    units = {v.unit for v in (*model.states, *model.inputs, *model.parameters,
                              *model.algebraic_outputs)}
    units |= {derivative_unit(v.unit) for v in model.states}
    units.add("1")  # the tolerance parameter
    return sorted(u for u in units if u)


def derivative_unit(unit: str) -> str:
    """Unit of a time derivative: ``m`` -> ``m/s``, ``m/s`` -> ``m/s2``, ``1`` -> ``1/s``."""
    if not unit or unit == "1":
        return "1/s"
    numerator, _, denominator = unit.partition("/")
    if not denominator:
        return f"{numerator}/s"
    factors = denominator.split(".")
    for i, factor in enumerate(factors):
        if factor == "s" or (factor.startswith("s") and factor[1:].isdigit()):
            power = int(factor[1:] or 1) + 1
            factors[i] = f"s{power}"
            return f"{numerator}/{'.'.join(factors)}"
    return f"{numerator}/{denominator}.s"


def unit_definitions(root: ET.Element, units: Iterable[str]) -> None:
    """Add ``UnitDefinitions``: each unit (in the order given) with its SI base-unit exponents.

    The element is the same in FMI 2.0 and 3.0.
    """
    definitions = ET.SubElement(root, "UnitDefinitions")
    for unit in units:
        exponents, factor = base_unit_exponents(unit)
        element = ET.SubElement(definitions, "Unit", {"name": unit})
        attrs = {base: str(exponents[base]) for base in BASE_UNITS if base in exponents}
        if factor != 1.0:
            attrs["factor"] = repr(factor)
        ET.SubElement(element, "BaseUnit", attrs)


def log_categories_and_experiment(root: ET.Element) -> None:
    """Add ``LogCategories`` (one: ``logStatusError``) and ``DefaultExperiment``.

    The elements are the same in FMI 2.0 and 3.0.
    """
    categories = ET.SubElement(root, "LogCategories")
    ET.SubElement(categories, "Category", {"name": "logStatusError",
                                           "description": "Errors, with function and time"})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0",
        "stopTime": repr(DEFAULT_STOP_TIME),
        "tolerance": repr(DEFAULT_TOLERANCE),
        "stepSize": repr(DEFAULT_STEP_SIZE),
    })


#: the order of the attributes of a variable's ``Real`` element
REAL_ORDER = ("unit", "min", "max", "start", "derivative")


def _model_variables(root: ET.Element, model: FlatModel) -> None:
    variables = ET.SubElement(root, "ModelVariables")
    for attrs, typed in model_variables(model, base=1, setup="fmi2SetupExperiment"):
        variable = ET.SubElement(variables, "ScalarVariable", attrs)
        ET.SubElement(variable, "Real", {k: typed[k] for k in REAL_ORDER if k in typed})


def _unit(unit: str) -> dict[str, str]:
    return {"unit": unit} if unit else {}


def model_variables(model: FlatModel, *, base: int, setup: str
                    ) -> Iterator[tuple[dict[str, str], dict[str, str]]]:
    """The model's variables in value-reference order, FMI 2.0 and 3.0 alike.

    Parameters
    ----------
    model : FlatModel
        The model.
    base : int
        Added to a value reference to name a variable (a derivative's state): 1 for FMI
        2.0 (the index in ``ModelVariables``), 0 for FMI 3.0 (the value reference itself).
    setup : str
        The FMI function whose tolerance takes the place of the ``tolerance`` parameter.

    Yields
    ------
    attrs : dict of str to str
        The variable's name, value reference, description, causality, variability and
        initial, in this order.
    typed : dict of str to str
        Those of its unit, min, max, start and derivative it has (each version puts them
        in its own order).

    """
    layout = Layout.of(model)
    starts = start_values(model)
    calculated = model.start_is_calculated()
    for i, state in enumerate(model.states):
        vr = layout.vr_x + i
        causality = "output" if state.name in model.outputs else "local"
        typed = _unit(state.unit)
        if not calculated[i]:
            typed["start"] = repr(starts[vr])
        yield ({"name": state.name, "valueReference": str(vr), "description": state.description,
                "causality": causality, "variability": "continuous",
                "initial": "calculated" if calculated[i] else "exact"}, typed)
    for i, state in enumerate(model.states):
        yield ({"name": f"der({state.name})", "valueReference": str(layout.vr_dx + i),
                "description": f"Time derivative of {state.name}", "causality": "local",
                "variability": "continuous", "initial": "calculated"},
               {"unit": derivative_unit(state.unit), "derivative": str(base + layout.vr_x + i)})
    for i, var in enumerate(model.inputs):
        yield ({"name": var.name, "valueReference": str(layout.vr_u + i),
                "description": var.description, "causality": "input",
                "variability": "continuous"}, {**_unit(var.unit), "start": repr(var.start)})
    for i, par in enumerate(model.parameters):
        typed = {**_unit(par.unit), "start": repr(par.value)}
        if par.min is not None:
            typed["min"] = repr(par.min)
        if par.max is not None:
            typed["max"] = repr(par.max)
        yield ({"name": par.name, "valueReference": str(layout.vr_p + i),
                "description": par.description, "causality": "parameter",
                "variability": "fixed", "initial": "exact"}, typed)
    yield ({"name": "tolerance", "valueReference": str(layout.vr_tol),
            "description": "Relative and absolute tolerance of the embedded Dormand-Prince "
            f"5(4) integrator (Co-Simulation); a tolerance given to {setup} takes its place",
            "causality": "parameter", "variability": "fixed", "initial": "exact"},
           {"unit": "1", "min": "0.0", "start": repr(DEFAULT_TOLERANCE)})
    for i, output in enumerate(model.algebraic_outputs):
        yield ({"name": output.name, "valueReference": str(layout.vr_ya + i),
                "description": output.description, "causality": "output",
                "variability": "continuous", "initial": "calculated"}, _unit(output.unit))


def dependencies_of(expr: ca.SX, knowns: ca.SX, indices: list[int]) -> list[list[int]]:
    """For each entry of ``expr``, the sorted indices of the ``knowns`` it depends on."""
    if expr.numel() == 0:
        return []
    jac = ca.jacobian(expr, knowns).sparsity()
    rows: list[list[int]] = [[] for _ in range(expr.numel())]
    for row, col in zip(jac.get_triplet()[0], jac.get_triplet()[1], strict=True):
        rows[row].append(indices[col])
    return [sorted(set(r)) for r in rows]


def _model_structure(root: ET.Element, model: FlatModel) -> None:
    outputs, derivatives, initial = structure_unknowns(model, base=1)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, unknowns in (("Outputs", outputs), ("Derivatives", derivatives),
                          ("InitialUnknowns", initial)):
        if unknowns or tag != "Derivatives":  # the schema wants no empty Derivatives element
            element = ET.SubElement(structure, tag)
            for index, deps in unknowns:
                ET.SubElement(element, "Unknown", {"index": str(index),
                                                   "dependencies": " ".join(map(str, deps))})


Unknowns = list[tuple[int, list[int]]]


def structure_unknowns(model: FlatModel, *, base: int) -> tuple[Unknowns, Unknowns, Unknowns]:
    """The ``ModelStructure``'s unknowns with their dependencies, FMI 2.0 and 3.0 alike.

    Parameters
    ----------
    model : FlatModel
        The model.
    base : int
        Added to a value reference to name a variable: 1 for FMI 2.0 (the index in
        ``ModelVariables``), 0 for FMI 3.0 (the value reference itself).

    Returns
    -------
    outputs, derivatives, initial : list of (int, list of int)
        Each unknown and the sorted variables it depends on: the outputs sorted, the
        derivatives in state order, the initial unknowns (:func:`_initial_unknowns`) sorted.

    """
    layout = Layout.of(model)
    x_u = ca.vertcat(model.x, model.u)
    x_u_index = [base + layout.vr_x + i for i in range(layout.nx)]
    x_u_index += [base + layout.vr_u + i for i in range(layout.nu)]
    state_names = [s.name for s in model.states]
    alg_names = [v.name for v in model.algebraic_outputs]
    ya_deps = dependencies_of(model.algebraic_output_values, x_u, x_u_index)
    outputs = []
    for name in model.outputs:
        if name in state_names:
            index = base + layout.vr_x + state_names.index(name)
            outputs.append((index, [index]))
        else:
            k = alg_names.index(name)
            outputs.append((base + layout.vr_ya + k, ya_deps[k]))
    dx_deps = dependencies_of(model.derivatives, x_u, x_u_index)
    derivatives = [(base + layout.vr_dx + i, dx_deps[i]) for i in range(layout.nx)]
    return sorted(outputs), derivatives, _initial_unknowns(model, layout, base)


def _initial_unknowns(model: FlatModel, layout: Layout, base: int) -> Unknowns:
    """Calculated states, derivatives and algebraic outputs, as functions of the knowns.

    Knowns at initialisation: states with an exact start, inputs and parameters.
    """
    calculated = model.start_is_calculated()
    exact = [i for i in range(layout.nx) if not calculated[i]]
    knowns = ca.vertcat(*[model.x[i] for i in exact], model.u, model.p)
    known_index = [base + layout.vr_x + i for i in exact]
    known_index += [base + layout.vr_u + i for i in range(layout.nu)]
    known_index += [base + layout.vr_p + i for i in range(layout.np)]
    # Calculated states take their start from the parameters.
    x_init = ca.vertcat(*[model.start[i] if calculated[i] else model.x[i]
                          for i in range(layout.nx)])

    def at_start(expr: ca.SX) -> ca.SX:
        return ca.substitute(expr, model.x, x_init) if layout.nx else expr

    start_deps = dependencies_of(model.start, knowns, known_index)
    entries = [(base + layout.vr_x + i, start_deps[i]) for i in range(layout.nx)
               if calculated[i]]
    for i, deps in enumerate(dependencies_of(at_start(model.derivatives), knowns, known_index)):
        entries.append((base + layout.vr_dx + i, deps))
    ya = at_start(model.algebraic_output_values)
    for i, deps in enumerate(dependencies_of(ya, knowns, known_index)):
        entries.append((base + layout.vr_ya + i, deps))
    return sorted(entries)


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
    _model_variables3(root, model)
    _model_structure3(root, model)
    return serialize(root)


#: the order of the attributes of a ``Float64`` variable after its own
FLOAT64_ORDER = ("start", "unit", "min", "max", "derivative")


def _model_variables3(root: ET.Element, model: FlatModel) -> None:
    variables = ET.SubElement(root, "ModelVariables")
    ET.SubElement(variables, "Float64", {
        "name": "time", "valueReference": str(Layout.of(model).nv),
        "description": "Simulation time", "causality": "independent",
        "variability": "continuous", "unit": "s"})
    for attrs, typed in model_variables(model, base=0, setup="fmi3EnterInitializationMode"):
        ET.SubElement(variables, "Float64",
                      {**attrs, **{k: typed[k] for k in FLOAT64_ORDER if k in typed}})


def _model_structure3(root: ET.Element, model: FlatModel) -> None:
    outputs, derivatives, initial = structure_unknowns(model, base=0)
    structure = ET.SubElement(root, "ModelStructure")
    for tag, unknowns in (("Output", outputs), ("ContinuousStateDerivative", derivatives),
                          ("InitialUnknown", initial)):
        for vr, deps in unknowns:
            ET.SubElement(structure, tag, {"valueReference": str(vr),
                                           "dependencies": " ".join(map(str, deps))})
