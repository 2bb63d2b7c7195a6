"""C code of one model for the generic FMI shell: CasADi's code generator and the tables.

Writes three files into a folder (see ``c/model_interface.h`` for the contract):

- ``<id>_casadi.c`` / ``.h``: CasADi's plain C for the derivatives, the algebraic outputs,
  the start values and the Jacobian;
- ``model_glue.c``: the four ``model_*`` functions the shell calls, each wrapping one
  CasADi function with work arrays sized at generation time;
- ``model_defs.h``: sizes, the value-reference layout, names, start values, nominals.

The value-reference layout is fixed by :class:`Layout`; the modelDescription writer uses
the same object, so that the XML and the binary can never disagree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from cosim_formation.export.frontend import FlatModel
from cosim_formation.native.core import c_string

#: Default relative and absolute tolerance of the embedded integrator.
DEFAULT_TOLERANCE = 1e-8


@dataclass(frozen=True)
class Layout:
    """Value references of a model's variables: contiguous ranges in a fixed order.

    States ``[0, nx)``, derivatives ``[nx, 2 nx)``, inputs, parameters, the tolerance
    parameter, then the algebraic outputs. The index of a variable in the
    modelDescription's ``ModelVariables`` is its value reference plus one.
    """

    nx: int
    nu: int
    np: int
    nya: int

    @classmethod
    def of(cls, model: FlatModel) -> Layout:
        """The layout of ``model``."""
        return cls(
            nx=len(model.states),
            nu=len(model.inputs),
            np=len(model.parameters),
            nya=len(model.algebraic_outputs),
        )

    @property
    def vr_x(self) -> int:
        """First state."""
        return 0

    @property
    def vr_dx(self) -> int:
        """First derivative."""
        return self.nx

    @property
    def vr_u(self) -> int:
        """First input."""
        return 2 * self.nx

    @property
    def vr_p(self) -> int:
        """First model parameter."""
        return 2 * self.nx + self.nu

    @property
    def vr_tol(self) -> int:
        """The integrator tolerance parameter."""
        return self.vr_p + self.np

    @property
    def vr_ya(self) -> int:
        """First algebraic output."""
        return self.vr_tol + 1

    @property
    def nv(self) -> int:
        """Number of value references."""
        return self.vr_ya + self.nya


def casadi_functions(model: FlatModel, *, prefix: str = "") -> list[ca.Function]:
    """The four CasADi functions of a model, named ``<prefix><id>_derivatives`` etc.

    Parameters
    ----------
    model : FlatModel
        The model.
    prefix : str
        Put before every function's name (a unit of a library with several models).

    Returns
    -------
    list of casadi.Function
        derivatives(x, u, p) -> dx (n_x); outputs(x, u, p) -> ya (n_ya);
        start(p) -> x0 (n_x); jacobian(x, u, p) -> dense d[dx; ya]/d[x; u].

    """
    ident = prefix + model.identifier
    x, u, p = model.x, model.u, model.p
    f = ca.densify(model.derivatives)
    ya = ca.densify(model.algebraic_output_values)
    jac = ca.densify(ca.jacobian(ca.vertcat(f, ya), ca.vertcat(x, u)))
    return [
        ca.Function(f"{ident}_derivatives", [x, u, p], [f], ["x", "u", "p"], ["dx"]),
        ca.Function(f"{ident}_outputs", [x, u, p], [ya], ["x", "u", "p"], ["ya"]),
        ca.Function(f"{ident}_start", [p], [ca.densify(model.start)], ["p"], ["x0"]),
        ca.Function(f"{ident}_jacobian", [x, u, p], [jac], ["x", "u", "p"], ["jac"]),
    ]


def write_model_code(model: FlatModel, folder: Path, *, guid: str, prefix: str = ""
                     ) -> list[str]:
    """Write the model's C files into ``folder``.

    Parameters
    ----------
    model : FlatModel
        The model.
    folder : Path
        Existing folder (the FMU's ``sources/``).
    guid : str
        The FMU's GUID, compiled into the binary and checked at instantiation.
    prefix : str
        Put before every file's name and the CasADi functions' names, so that the code
        of several models lives in one folder and one library (the glue's ``model_*``
        functions are then renamed by the unit that includes it).

    Returns
    -------
    list of str
        Names of the C files written that must be compiled (with a prefix: the CasADi
        file; the glue ``<prefix>model_glue.c`` is included by the model's unit).

    """
    functions = casadi_functions(model, prefix=prefix)
    casadi_name = f"{prefix}{model.identifier}_casadi"
    generator = ca.CodeGenerator(f"{casadi_name}.c", {"with_header": True})
    for fn in functions:
        generator.add(fn)
    generator.generate(str(folder) + "/")
    (folder / f"{prefix}model_glue.c").write_text(_glue_code(functions, casadi_name),
                                                   encoding="utf-8")
    (folder / f"{prefix}model_defs.h").write_text(_defs_header(model, guid), encoding="utf-8")
    if prefix:
        return [f"{casadi_name}.c"]
    return [f"{casadi_name}.c", "model_glue.c"]


#: the functions of ``c/model_interface.h``, one per CasADi function of
#: :func:`casadi_functions` (in its order): their name, arguments and result
GLUE = (("model_derivatives", ("x", "u", "p"), "dx"), ("model_outputs", ("x", "u", "p"), "ya"),
        ("model_start", ("p",), "x_start"), ("model_jacobian", ("x", "u", "p"), "jac"))


def _glue_code(functions: list[ca.Function], casadi_name: str) -> str:
    parts = [
        "/* Generated: the model functions of model_interface.h over CasADi's code. */",
        '#include "model_interface.h"',
        f'#include "{casadi_name}.h"',
        "",
        *[_wrapper(name, fn, args, result)
          for (name, args, result), fn in zip(GLUE, functions, strict=True)],
    ]
    return "\n".join(parts)


def _wrapper(name: str, fn: ca.Function, args: tuple[str, ...], result: str) -> str:
    signature = ", ".join([*(f"const double *{a}" for a in args), f"double *{result}"])
    sz_arg, sz_res = max(fn.sz_arg(), len(args)), max(fn.sz_res(), 1)
    sz_iw, sz_w = max(fn.sz_iw(), 1), max(fn.sz_w(), 1)
    return (
        f"int {name}({signature}) {{\n"
        f"    const casadi_real *arg[{sz_arg}] = {{{', '.join(args)}}};\n"
        f"    casadi_real *res[{sz_res}] = {{{result}}};\n"
        f"    casadi_int iw[{sz_iw}];\n"
        f"    casadi_real w[{sz_w}];\n"
        f"    return {fn.name()}(arg, res, iw, w, 0);\n"
        "}\n"
    )


def _c_double(value: float) -> str:
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def variable_names(model: FlatModel) -> list[str]:
    """Names of all value references, in value-reference order."""
    names = [s.name for s in model.states]
    names += [f"der({s.name})" for s in model.states]
    names += [v.name for v in model.inputs]
    names += [v.name for v in model.parameters]
    names += ["tolerance"]
    names += [v.name for v in model.algebraic_outputs]
    return names


def start_values(model: FlatModel) -> list[float]:
    """Default values of all value references (states at the default parameters)."""
    start_fn = ca.Function("s", [model.p], [model.start])
    p0 = [v.value for v in model.parameters]
    x0 = [float(v) for v in ca.DM(start_fn(p0)).full().ravel()] if model.states else []
    values = list(x0)
    values += [0.0] * len(model.states)
    values += [v.start for v in model.inputs]
    values += p0
    values += [DEFAULT_TOLERANCE]
    values += [0.0] * len(model.algebraic_outputs)
    return values


#: the :class:`Layout` attributes ``model_defs.h`` defines, in its order (upper case)
LAYOUT_DEFINES = ("nx", "nu", "np", "nya", "vr_x", "vr_dx", "vr_u", "vr_p", "vr_tol", "vr_ya",
                  "nv")


def _defs_header(model: FlatModel, guid: str) -> str:
    layout = Layout.of(model)
    names = variable_names(model)
    starts = start_values(model)
    calculated = model.start_is_calculated()
    lines = [
        f"/* Generated: sizes and tables of {model.name} for the FMI shell. */",
        "#ifndef COSIM_MODEL_DEFS_H",
        "#define COSIM_MODEL_DEFS_H",
        "#include <math.h>",
        "",
        f"#define MODEL_IDENTIFIER {c_string(model.identifier)}",
        f"#define MODEL_GUID {c_string(guid)}",
        *[f"#define {name.upper()} {getattr(layout, name)}" for name in LAYOUT_DEFINES],
        "",
        "static const char *const MODEL_VARIABLE_NAMES[NV] = {",
        *[f"    {c_string(n)}," for n in names],
        "};",
        "static const double MODEL_START_VALUES[NV] = {",
        *[f"    {_c_double(v)}," for v in starts],
        "};",
        f"static const int MODEL_STATE_START_CALCULATED[{max(layout.nx, 1)}] = {{",
        "    " + ", ".join("1" if c else "0" for c in calculated or [False]) + ",",
        "};",
        f"static const double MODEL_STATE_NOMINALS[{max(layout.nx, 1)}] = {{",
        "    " + ", ".join("1.0" for _ in range(max(layout.nx, 1))) + ",",
        "};",
        "",
        "#endif",
        "",
    ]
    return "\n".join(lines)
