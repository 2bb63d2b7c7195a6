"""Modelica front end: parse a package with pymoca and make an explicit ODE model of a class.

pymoca parses the ``.mo`` files and flattens the class into CasADi expressions: implicit
residual equations in the derivatives, the algebraic variables, the states, the inputs and
the parameters. This module solves them for the derivatives and the algebraic variables
(equations must be linear in those unknowns, which every explicit ODE model is) and returns
a :class:`FlatModel` of CasADi SX expressions, the variables' units and description strings.

Every failure is an :class:`~cosim_formation.errors.ExportError` that names the model, the
file and, where the parser knows it, the line.
"""

from __future__ import annotations

import logging
import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import casadi as ca

from cosim_formation.errors import ExportError

#: Name of the integrator-tolerance parameter the FMI shell adds to every model.
TOLERANCE_NAME = "tolerance"


@dataclass(frozen=True)
class Variable:
    """A scalar variable of the flat model.

    Attributes
    ----------
    name : str
        Modelica name (array elements as ``a[1]``).
    unit : str
        Modelica unit string, ``""`` when none is given.
    description : str
        The declaration's description string.

    """

    name: str
    unit: str
    description: str


@dataclass(frozen=True)
class Parameter(Variable):
    """A parameter with its numeric default value (in ``unit``)."""

    value: float
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class Input(Variable):
    """An input with its start value (in ``unit``)."""

    start: float


@dataclass(frozen=True)
class FlatModel:
    """An explicit ODE model ``dx = f(x, u, p)``, ``ya = g(x, u, p)``, ``x(0) = s(p)``.

    Attributes
    ----------
    name : str
        Full Modelica class name, e.g. ``QuadcopterFormation.Plants.Nonlinear``.
    description : str
        The class's description string.
    source : Path
        The file that defines the class.
    states, inputs, parameters : tuple
        The variables, in the order of the vectors ``x`` (n_x), ``u`` (n_u), ``p`` (n_p).
    outputs : tuple of str
        Names of the output variables, in declaration order; each is a state or an
        algebraic output.
    algebraic_outputs : tuple of Variable
        Outputs that are not states, in the order of ``ya`` (n_ya).
    x, u, p : casadi.SX
        Symbols, column vectors of n_x, n_u, n_p.
    derivatives : casadi.SX
        ``dx`` (n_x) as an expression of ``x``, ``u``, ``p``.
    algebraic_output_values : casadi.SX
        ``ya`` (n_ya) as an expression of ``x``, ``u``, ``p``.
    start : casadi.SX
        Initial state (n_x) as an expression of ``p``.

    """

    name: str
    description: str
    source: Path
    states: tuple[Variable, ...]
    inputs: tuple[Input, ...]
    parameters: tuple[Parameter, ...]
    outputs: tuple[str, ...]
    algebraic_outputs: tuple[Variable, ...]
    x: ca.SX
    u: ca.SX
    p: ca.SX
    derivatives: ca.SX
    algebraic_output_values: ca.SX
    start: ca.SX

    @property
    def identifier(self) -> str:
        """Short name used as the FMU's model identifier, e.g. ``Nonlinear``."""
        return self.name.rsplit(".", 1)[-1]

    def start_is_calculated(self) -> list[bool]:
        """Which states take their start value from parameters (n_x booleans)."""
        return [bool(ca.depends_on(self.start[i], self.p)) for i in range(self.start.numel())]


@dataclass(frozen=True)
class ParsedLibrary:
    """The merged pymoca tree of a folder of Modelica files and where each class is defined."""

    tree: object
    class_files: dict[str, Path]

    def file_of(self, class_name: str) -> Path | None:
        """The file that defines ``class_name`` or its innermost enclosing package."""
        parts = class_name.split(".")
        for n in range(len(parts), 0, -1):
            found = self.class_files.get(".".join(parts[:n]))
            if found is not None:
                return found
        return None


def parse_library(folder: Path) -> ParsedLibrary:
    """Parse every ``.mo`` file below ``folder`` into one pymoca tree.

    Parameters
    ----------
    folder : Path
        Folder that holds Modelica packages (e.g. ``modelica/``).

    Returns
    -------
    ParsedLibrary

    Raises
    ------
    ExportError
        A file does not parse (the message has the file and line), or no file is found.

    """
    from pymoca import parser  # slow import: only when building

    files = sorted(Path(folder).rglob("*.mo"))
    if not files:
        raise ExportError(f"no Modelica files (*.mo) found in {folder}")
    tree = None
    class_files: dict[str, Path] = {}
    for path in files:
        text = path.read_text(encoding="utf-8")
        try:
            parsed = parser.parse(text)
        except SyntaxError as exc:
            line = f", line {exc.lineno}" if exc.lineno else ""
            raise ExportError(f"{path}{line}: Modelica syntax error: {exc.msg}") from None
        except NotImplementedError as exc:
            raise ExportError(f"{path}: not supported by the Modelica front end: {exc}") from None
        if parsed is None:
            raise ExportError(f"{path}: the Modelica parser returned nothing")
        for class_name in _defined_classes(parsed):
            class_files.setdefault(class_name, path)
        if tree is None:
            tree = parsed
        else:
            tree.extend(parsed)
    return ParsedLibrary(tree=tree, class_files=class_files)


_BUILTIN_CLASSES = frozenset({"Real", "Integer", "Boolean", "String", "StateSelect", "Clock"})


def _defined_classes(parsed: object, prefix: str = "") -> list[str]:
    """Full names of the classes a file defines: the leaves of its ``within`` nesting."""
    names = []
    for name, cls in parsed.classes.items():  # type: ignore[attr-defined]
        if not prefix and name in _BUILTIN_CLASSES:
            continue
        full = f"{prefix}{name}"
        inner = _defined_classes(cls, f"{full}.")
        names.extend(inner if inner else [full])
    return names


def flatten_model(library: ParsedLibrary, model_name: str) -> FlatModel:
    """Flatten ``model_name`` and solve it into an explicit ODE model.

    Parameters
    ----------
    library : ParsedLibrary
        From :func:`parse_library`.
    model_name : str
        Full class name, e.g. ``QuadcopterFormation.Plants.Nonlinear``.

    Returns
    -------
    FlatModel

    Raises
    ------
    ExportError
        Unknown class, a construct the front end does not support, equations the solver
        cannot make explicit, a parameter without a numeric value.

    """
    source = library.file_of(model_name)
    where = f"model {model_name} ({source})" if source else f"model {model_name}"
    if model_name not in library.class_files:
        known = ", ".join(sorted(n for n in library.class_files if "." in n)[:20])
        raise ExportError(f"{where}: no such class; classes found include {known}")
    pymoca_model, flat_class = _run_pymoca(library, model_name, where)
    return _explicit_model(pymoca_model, flat_class, model_name, source or Path(), where)


def with_parameter_values(model: FlatModel, values: Mapping[str, float], *,
                          what: str | None = None) -> FlatModel:
    """``model`` with other default values of its parameters.

    Everything made of the model follows: the generated C's start values (states whose
    start is computed from the parameters too), the model description's start values and
    the GUID / instantiation token.

    Parameters
    ----------
    model : FlatModel
        The flattened model.
    values : mapping of str to float
        Parameter name -> its new default (in the parameter's unit).
    what : str, optional
        Names the model in the messages; ``model <name>`` by default.

    Raises
    ------
    ExportError
        A name that is no parameter of the model (listing those it has), a value that is
        not a finite number, or one outside the parameter's ``min`` / ``max``.

    """
    where = what or f"model {model.name}"
    by_name = {p.name: p for p in model.parameters}
    unknown = sorted(set(values) - set(by_name))
    if unknown:
        raise ExportError(f"{where}: no parameter named {unknown[:5]} (parameters: "
                          f"{[p.name for p in model.parameters]})")
    changed = []
    for parameter in model.parameters:
        if parameter.name not in values:
            changed.append(parameter)
            continue
        raw = values[parameter.name]
        try:
            value = float(raw)
        except (TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            raise ExportError(f"{where}: parameter {parameter.name} must be a finite number, "
                              f"got {raw!r}")
        low, high = parameter.min, parameter.max
        if (low is not None and value < low) or (high is not None and value > high):
            raise ExportError(f"{where}: parameter {parameter.name} = {value!r} is outside "
                              f"[{low}, {high}]")
        changed.append(replace(parameter, value=value))
    return replace(model, parameters=tuple(changed))


def _run_pymoca(library: ParsedLibrary, model_name: str, where: str) -> tuple[object, object]:
    from pymoca import tree as pymoca_tree
    from pymoca.backends.casadi import api

    options = {"expand_vectors": True, "replace_constant_values": True, "cache": False}
    # pymoca logs "Skipping ..." warnings for what it ignores; keep them out of the output.
    logging.getLogger("pymoca").setLevel(logging.ERROR)
    try:
        flat = pymoca_tree.flatten(library.tree, model_name)
        model = api.generate_model(library.tree, model_name, options)
    except ExportError:
        raise
    except Exception as exc:  # pymoca raises many kinds; each one is a model problem
        line = getattr(exc, "lineno", None) or _locate(str(exc), library.file_of(model_name))
        at = f", line {line}" if line else ""
        raise ExportError(
            f"{where}{at}: the Modelica front end (pymoca) cannot translate it: "
            f"{type(exc).__name__}: {exc}"
        ) from None
    flat_class = next(iter(flat.classes.values()))
    return model, flat_class


#: Messages of pymoca that name a construct, and the text that construct starts with.
_CONSTRUCTS = (
    (re.compile(r"Unknown function (\w+)"), r"\b{}\s*\("),
    (re.compile(r"Statements are currently supported inside functions only"), r"^\s*algorithm\b"),
)


def _locate(message: str, source: Path | None) -> int | None:
    """The first line of ``source`` with the construct a pymoca message names, if any."""
    if source is None or not source.is_file():
        return None
    for pattern, template in _CONSTRUCTS:
        match = pattern.search(message)
        if not match:
            continue
        needle = re.compile(template.format(*(re.escape(g) for g in match.groups())))
        for number, text in enumerate(source.read_text(encoding="utf-8").splitlines(), 1):
            if needle.search(text):
                return number
    return None


def _explicit_model(
    model: Any, flat_class: Any, model_name: str, source: Path, where: str
) -> FlatModel:
    m = model  # pymoca's casadi Model
    if getattr(m, "initial_equations", None):
        raise ExportError(f"{where}: initial equations are not supported; use start values")
    if getattr(m, "discrete_states", None) or getattr(m, "delay_states", None):
        raise ExportError(f"{where}: discrete or delay states are not supported")
    for var in list(m.parameters) + list(m.states) + list(m.inputs):
        if var.symbol.name() == TOLERANCE_NAME:
            raise ExportError(
                f"{where}: the name '{TOLERANCE_NAME}' is reserved for the FMU's integrator "
                "tolerance parameter"
            )

    mx_x = [v.symbol for v in m.states]
    mx_dx = [v.symbol for v in m.der_states]
    mx_z = [v.symbol for v in m.alg_states]
    mx_u = [v.symbol for v in m.inputs]
    mx_p = [v.symbol for v in m.parameters]

    x = ca.SX.sym("x", len(mx_x))
    u = ca.SX.sym("u", len(mx_u))
    p = ca.SX.sym("p", len(mx_p))
    dx = ca.SX.sym("dx", len(mx_dx))
    z = ca.SX.sym("z", len(mx_z))

    residual_mx = ca.vertcat(*m.equations) if m.equations else ca.MX(0, 1)
    residual_fn = ca.Function(
        "residual", [_vec(mx_dx), _vec(mx_z), _vec(mx_x), _vec(mx_u), _vec(mx_p)], [residual_mx]
    ).expand()
    residual = residual_fn(dx, z, x, u, p)
    unknowns = ca.vertcat(dx, z)
    if residual.numel() != unknowns.numel():
        raise ExportError(
            f"{where}: {residual.numel()} equations for {unknowns.numel()} unknowns "
            f"({len(mx_dx)} derivatives, {len(mx_z)} algebraic variables)"
        )
    names = [v.symbol.name() for v in [*m.der_states, *m.alg_states]]
    solution = _solve_linear(residual, unknowns, where, names=names)
    dx_value = solution[: len(mx_dx)]
    z_value = solution[len(mx_dx) :]

    states = tuple(_variable(v, flat_class) for v in m.states)
    inputs = tuple(_input(v, flat_class) for v in m.inputs)
    parameters = tuple(_parameter(v, flat_class, where) for v in m.parameters)
    start = _start_values(m, mx_p, p, where)

    state_names = [s.name for s in states]
    alg_names = [v.symbol.name() for v in m.alg_states]
    outputs = tuple(str(name) for name in m.outputs)
    algebraic_outputs = []
    ya_values = []
    for name in outputs:
        if name in state_names:
            continue
        if name not in alg_names:
            raise ExportError(f"{where}: output {name} is neither a state nor computed")
        algebraic_outputs.append(_variable(m.alg_states[alg_names.index(name)], flat_class))
        ya_values.append(z_value[alg_names.index(name)])

    return FlatModel(
        name=model_name,
        description=str(getattr(flat_class, "comment", "") or ""),
        source=source,
        states=states,
        inputs=inputs,
        parameters=parameters,
        outputs=outputs,
        algebraic_outputs=tuple(algebraic_outputs),
        x=x,
        u=u,
        p=p,
        derivatives=dx_value,
        algebraic_output_values=ca.vertcat(*ya_values) if ya_values else ca.SX(0, 1),
        start=start,
    )


def _vec(symbols: list) -> ca.MX:
    return ca.vertcat(*symbols) if symbols else ca.MX(0, 1)


def _solve_linear(residual: ca.SX, unknowns: ca.SX, where: str, *, names: list[str]) -> ca.SX:
    """Solve ``residual(unknowns) = 0`` by forward substitution.

    Equations with a single unsolved unknown are solved one at a time (exact: no
    factorisation round-off); each must be linear in that unknown, but may be nonlinear in
    the unknowns already solved (``a = sqrt(b)`` with ``b`` computed before). What remains
    coupled must be linear in its unknowns and is solved with CasADi's symbolic solve.
    """
    n = unknowns.numel()
    jac = ca.jacobian(residual, unknowns)
    values: dict[int, ca.SX] = {}
    pending = list(range(n))
    sparsity = [set(jac[i, :].sparsity().get_col()) for i in range(n)]
    progress = True
    while pending and progress:
        progress = False
        for row in list(pending):
            unsolved = [c for c in sparsity[row] if c not in values]
            if len(unsolved) != 1:
                continue
            col = unsolved[0]
            known = _substitute_known(residual[row], unknowns, values)
            coefficient = ca.jacobian(known, unknowns[col])
            if ca.depends_on(coefficient, unknowns[col]):
                raise _nonlinear(where, names[col])
            rest = ca.substitute(known, unknowns[col], ca.SX(0))
            values[col] = -rest / coefficient
            pending.remove(row)
            progress = True
    if pending:
        cols = [c for c in range(n) if c not in values]
        rows = ca.vertcat(*[_substitute_known(residual[r], unknowns, values) for r in pending])
        sub_unknowns = ca.vertcat(*[unknowns[c] for c in cols])
        sub_jac = ca.jacobian(rows, sub_unknowns)
        if ca.depends_on(sub_jac, sub_unknowns):
            raise _nonlinear(where, ", ".join(names[c] for c in cols))
        if ca.sum1(ca.sum2(ca.SX(sub_jac.sparsity(), 1))).is_zero() or len(pending) != len(cols):
            raise ExportError(f"{where}: the equations are singular in {names}")
        rest = ca.substitute(rows, sub_unknowns, ca.SX.zeros(len(cols)))
        solved = ca.solve(sub_jac, -rest)
        for k, col in enumerate(cols):
            values[col] = solved[k]
    # Substitute until no unknown is left in any value.
    result = ca.vertcat(*[values[c] for c in range(n)]) if n else ca.SX(0, 1)
    for _ in range(n + 1):
        if not ca.depends_on(result, unknowns):
            break
        result = ca.substitute(result, unknowns, result)
    if n and ca.depends_on(result, unknowns):
        raise ExportError(f"{where}: could not make the equations explicit in {names}")
    return result


def _nonlinear(where: str, names: str) -> ExportError:
    return ExportError(
        f"{where}: the equations are nonlinear in the derivatives or algebraic variables "
        f"({names}); only explicit ODE models are supported"
    )


def _substitute_known(expr: ca.SX, unknowns: ca.SX, values: dict[int, ca.SX]) -> ca.SX:
    if not values:
        return expr
    cols = sorted(values)
    return ca.substitute(
        expr, ca.vertcat(*[unknowns[c] for c in cols]), ca.vertcat(*[values[c] for c in cols])
    )


def _number(value: Any) -> float | None:
    if isinstance(value, ca.MX | ca.SX | ca.DM):
        if value.is_constant():
            return float(ca.DM(value)) if isinstance(value, ca.DM) else float(ca.evalf(value))
        return None
    try:
        return float(value)  # None too is no number (TypeError)
    except (TypeError, ValueError):
        return None


def _variable(v: Any, flat_class: Any) -> Variable:
    name = v.symbol.name()
    symbol = flat_class.symbols.get(name)
    description = "" if symbol is None else str(symbol.comment or "")
    return Variable(name=name, unit=str(getattr(v, "unit", None) or ""),
                    description=description)


def _input(v: Any, flat_class: Any) -> Input:
    start = _number(getattr(v, "start", None))
    if start is None or start != start:
        start = 0.0
    return Input(**asdict(_variable(v, flat_class)), start=start)


def _parameter(v: Any, flat_class: Any, where: str) -> Parameter:
    base = _variable(v, flat_class)
    value = _number(getattr(v, "value", None))
    if value is None or value != value:
        raise ExportError(
            f"{where}: parameter {base.name} needs a numeric default value "
            "(values computed from other parameters are not supported)"
        )
    low, high = _number(getattr(v, "min", None)), _number(getattr(v, "max", None))
    return Parameter(
        **asdict(base),
        value=value,
        min=low if low is not None and abs(low) != float("inf") else None,
        max=high if high is not None and abs(high) != float("inf") else None,
    )


def _start_values(m: Any, mx_p: list, p: ca.SX, where: str) -> ca.SX:
    starts = []
    for v in m.states:
        start = getattr(v, "start", None)
        number = _number(start)
        if number is not None:
            starts.append(ca.SX(number if number == number else 0.0))
            continue
        if isinstance(start, ca.MX):
            fn = ca.Function("start", [_vec(mx_p)], [start]).expand()
            starts.append(fn(p))
            continue
        raise ExportError(f"{where}: the start value of {v.symbol.name()} is not understood")
    return ca.vertcat(*starts) if starts else ca.SX(0, 1)
