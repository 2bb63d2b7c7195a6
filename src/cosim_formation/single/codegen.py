"""The C of a scenario FMU: its units and the static tables of its set-up.

What :class:`~cosim_formation.loop.runner.CompiledLoop` sets up at run time from the
kernels' descriptions is written here as C, once, from a
:class:`~cosim_formation.single.forms.ScenarioForm`:

- the cores' units exactly as the compiled loop's library has them
  (:func:`cosim_formation.loop.library.sources`: each configuration's
  ``block_config`` text and its file, the symbols renamed by a prefix ``u<n>_``);
- a plant unit per plant model (``p<n>_plant.c``): the model's generated code
  (:func:`cosim_formation.export.codegen.write_model_code`, with the prefix) with
  ``c/plant_core.c`` on the plant FMU's own model core and integrator, every function
  renamed;
- ``scenario_tables.h``, read by ``c/scenario_core.c``: the units, the core instances
  (buffer indices and variables of their inputs and outputs, their values), the linear
  maps (rows of terms, coefficients or the gains they are made of, states), the ops of
  both phases, the targets of the FMU's parameters, the signals' buffer entries;
- :func:`scenario_spec`: the scenario as a core of its own (its variables: the
  parameters, the signals), which the discrete blocks' FMI interfaces wrap.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from cosim_formation.export.block_fmu import C_DIR as EXPORT_C
from cosim_formation.export.build import CORE_FILES
from cosim_formation.loop import library
from cosim_formation.native.core import ABI, CoreSpec, Variable, c_array, c_double, c_string
from cosim_formation.single.forms import CoreUse, LinearUse, ScenarioForm

if TYPE_CHECKING:
    from cosim_formation.export.frontend import FlatModel

#: the single FMU's own C files (the plants' model core and integrator are the plant
#: FMUs' own, in EXPORT_C)
C_DIR = Path(__file__).parent / "c"
SCENARIO_CORE = C_DIR / "scenario_core.c"
PLANT_CORE = C_DIR / "plant_core.c"
#: the plants' model code: the exported FMUs' core files without their FMI shell
MODEL_FILES = tuple(n for n in CORE_FILES if not n.startswith("shell_common."))
#: the functions a plant unit renames (besides the block-core ABI's): every one of these
#: headers declares
RENAMED_HEADERS = ("model_core.h", "dopri5.h", "model_interface.h")
#: stands in for the model definitions that each plant unit includes first
MODEL_DEFS_STUB = """/* The scenario FMU's plant units each include their model's definitions
 * (pN_model_defs.h) before the model core, which then finds them defined here. */
#ifndef COSIM_MODEL_DEFS_H
#error "a plant unit includes its pN_model_defs.h first"
#endif
"""
_PROTOTYPE = re.compile(r"^(?!typedef)[A-Za-z_][\w \t*]*?\b([A-Za-z_]\w*)\s*\(", re.MULTILINE)


def declared_functions(header: Path) -> list[str]:
    """The functions a header declares at its top level (not its typedefs or macros)."""
    text = re.sub(r"/\*.*?\*/", "", header.read_text(encoding="utf-8"), flags=re.DOTALL)
    return list(dict.fromkeys(_PROTOTYPE.findall(text)))


@dataclass(frozen=True)
class Sources:
    """The generated C of a scenario FMU.

    Attributes
    ----------
    files : dict of str to Path or str
        File name -> a file to copy, or generated text.
    compiled : list of str
        The files compiled on their own (the others are included).

    """

    files: dict[str, Path | str]
    compiled: list[str]


def sources(form: ScenarioForm, *, token: str) -> Sources:
    """Every C file of the FMU but its FMI interface and ``block_config.h``.

    Parameters
    ----------
    form : ScenarioForm
        The scenario's C forms.
    token : str
        Written into the plants' definitions (any text: they are not FMUs here).

    """
    from cosim_formation.native.core import ABI_FILES

    specs = [u.spec for u in form.units if u.spec is not None]
    texts, units, prefixes = library.sources(specs)
    files: dict[str, Path | str] = dict(texts)
    compiled = [n for n in units if n != library.LOOP_SOURCES[0].name]
    files[SCENARIO_CORE.name] = SCENARIO_CORE
    for path in ABI_FILES:
        files[path.name] = path
    by_spec = iter(prefixes)
    unit_prefix: list[str] = []
    generated: dict[str, str] = {}
    plants = 0
    for unit in form.units:
        if unit.model is None:
            unit_prefix.append(next(by_spec))
            continue
        prefix = f"p{plants}_"
        plants += 1
        unit_prefix.append(prefix)
        generated.update(_plant_unit(unit.model, prefix, token=token))
        compiled += [f"{prefix}plant.c", f"{prefix}{unit.model.identifier}_casadi.c"]
    if plants:
        files[PLANT_CORE.name] = PLANT_CORE
        for name in MODEL_FILES:
            files[name] = EXPORT_C / name
        files["model_defs.h"] = MODEL_DEFS_STUB
    files.update(generated)
    files["scenario_tables.h"] = tables(form, unit_prefix)
    return Sources(files=files, compiled=[SCENARIO_CORE.name, *compiled])


def _plant_unit(model: FlatModel, prefix: str, *, token: str) -> dict[str, str]:
    """The files of a plant unit: its generated model code and its translation unit."""
    import tempfile

    from cosim_formation.export.codegen import write_model_code

    with tempfile.TemporaryDirectory(prefix="scenario-plant-") as tmp:
        folder = Path(tmp)
        write_model_code(model, folder, guid=token, prefix=prefix)
        out = {p.name: p.read_text(encoding="utf-8") for p in folder.iterdir()}
    names = [*ABI, *(f for h in RENAMED_HEADERS for f in declared_functions(EXPORT_C / h))]
    lines = [f"/* Generated: the plant unit {prefix} of the scenario FMU, model "
             f"{model.name} (its functions renamed). */"]
    lines += [f"#define {name} {prefix}{name}" for name in dict.fromkeys(names)]
    lines += [f'#include "{prefix}model_defs.h"',
              f'#define PLANT_GLUE "{prefix}model_glue.c"',
              f'#include "{PLANT_CORE.name}"', ""]
    out[f"{prefix}plant.c"] = "\n".join(lines)
    return out


def _ints(name: str, values: list[int]) -> str:
    return c_array("int", name, values)


def _doubles(name: str, values: list[float]) -> str:
    return c_array("double", name, [c_double(v) for v in values])


def _core_tables(i: int, use: CoreUse) -> tuple[str, str]:
    p = f"sc_c{i}_"
    text = "".join([
        _ints(f"{p}in_buf", use.in_buf), _ints(f"{p}in_vr", use.in_vr),
        _ints(f"{p}out_buf", use.out_buf), _ints(f"{p}out_vr", use.out_vr),
        _ints(f"{p}real_vr", [vr for vr, _ in use.reals]),
        _doubles(f"{p}real_value", [v for _, v in use.reals]),
        _ints(f"{p}integer_vr", [vr for vr, _ in use.integers]),
        _ints(f"{p}integer_value", [v for _, v in use.integers])])
    entry = (f"    {{{use.unit}, {int(use.feedthrough)}, {c_string(use.block)}, "
             f"{len(use.in_buf)}, {p}in_buf, {p}in_vr, {len(use.out_buf)}, {p}out_buf, "
             f"{p}out_vr, {len(use.reals)}, {p}real_vr, {p}real_value, {len(use.integers)}, "
             f"{p}integer_vr, {p}integer_value}},")
    return text, entry


def _linear_tables(i: int, use: LinearUse) -> tuple[str, str]:
    k = use.kernel
    gain_index = {name: g for g, name in enumerate(use.gains)}
    y_start, operands, coefs, made, factors, gains = [0], [], [], [0], [], []
    for r, row in enumerate(k.y_rows):
        y_start.append(y_start[-1] + len(row))
        combos = k.y_gains[r] if k.y_gains else [()] * len(row)
        for (coef, operand), combination in zip(row, combos, strict=True):
            operands.append(operand)
            coefs.append(coef)
            factors += [f for f, _ in combination]
            gains += [gain_index[name] for _, name in combination]
            made.append(len(factors))
    x_start, x_operands, x_coefs = [0], [], []
    for row in k.x_rows:
        x_start.append(x_start[-1] + len(row))
        x_operands += [o for _, o in row]
        x_coefs += [c for c, _ in row]
    p = f"sc_l{i}_"
    text = "".join([
        _ints(f"{p}y_dst", k.y_dst), _ints(f"{p}y_start", y_start),
        _ints(f"{p}y_operand", operands), _doubles(f"{p}y_coef", coefs),
        _ints(f"{p}y_made", made), _doubles(f"{p}made_factor", factors),
        _ints(f"{p}made_gain", gains),
        _doubles(f"{p}gain", [k.gains[name] for name in use.gains]),
        _doubles(f"{p}x_init", use.state), _ints(f"{p}x_start", x_start),
        _ints(f"{p}x_operand", x_operands), _doubles(f"{p}x_coef", x_coefs)])
    n_x = len(use.state)
    entry = (f"    {{{c_string(use.block)}, {len(k.y_dst)}, {p}y_dst, {p}y_start, "
             f"{p}y_operand, {p}y_coef, {p}y_made, {p}made_factor, {p}made_gain, "
             f"{len(use.gains)}, {p}gain, {n_x}, {p}x_init, {p}x_start, {p}x_operand, "
             f"{p}x_coef, {int(k.euler)}}},")
    return text, entry


def _ops(name: str, ops: list[tuple[str, int, int]], step: float, *, update: bool) -> str:
    kinds = {"core": "OP_CORE", "linear": "OP_LINEAR"}
    body = ", ".join(f"{{{kinds[kind]}, {index}, {period}, "
                     f"{c_double(period * step) if update else '0.0'}}}"
                     for kind, index, period in ops) or "{0, 0, 1, 0.0}"
    return f"static const cl_op {name}[{max(1, len(ops))}] = {{{body}}};\n"


def tables(form: ScenarioForm, prefixes: list[str]) -> str:
    """``scenario_tables.h``: the static set-up of the scenario's step loop."""
    parts = ["/* Generated by cosim_formation.single.codegen: the scenario's set-up. */\n",
             f"#define SC_H {c_double(form.step)}\n",
             f"#define SC_N_BUF {len(form.buffer_names)}\n",
             f"#define SC_N_CORES {len(form.cores)}\n",
             f"#define SC_N_LINEAR {len(form.linears)}\n",
             f"#define SC_N_OUT_OPS {len(form.out_ops)}\n",
             f"#define SC_N_UPD_OPS {len(form.upd_ops)}\n",
             f"#define SC_N_SIGNALS {len(form.signals)}\n"]
    reals = [p for p in form.parameters if p.kind == "Real"]
    integers = [p for p in form.parameters if p.kind == "Integer"]
    parts += [f"#define SC_N_REAL_PARAMETERS {len(reals)}\n",
              f"#define SC_N_INTEGER_PARAMETERS {len(integers)}\n"]
    parts += [f"SC_UNIT_FUNCTIONS({p})\n" for p in prefixes]
    units = ", ".join(f"SC_UNIT({p})" for p in prefixes) or "{0}"
    parts.append(f"static const sc_unit sc_units[{max(1, len(prefixes))}] = {{{units}}};\n")
    for ctype, name, made in (
            ("sc_core_def", "sc_cores", [_core_tables(i, u) for i, u in enumerate(form.cores)]),
            ("sc_linear_def", "sc_linear",
             [_linear_tables(i, u) for i, u in enumerate(form.linears)])):
        parts += [text for text, _ in made]  # each one's arrays, then the table of them
        entries = "\n".join(entry for _, entry in made) or "    {0}"
        parts.append(f"static const {ctype} {name}[{max(1, len(made))}] = {{\n{entries}\n}};\n")
    parts.append(_ops("sc_out_ops", form.out_ops, form.step, update=False))
    parts.append(_ops("sc_upd_ops", form.upd_ops, form.step, update=True))
    kinds = {"core": "SC_CORE_REAL", "integer": "SC_CORE_INTEGER", "gain": "SC_GAIN"}
    for name, chosen in (("sc_real_targets", reals), ("sc_integer_targets", integers)):
        body = ", ".join(f"{{{kinds[p.target[0]]}, {p.target[1]}, {p.target[2]}}}"
                         for p in chosen) or "{0, 0, 0}"
        parts.append(f"static const sc_target {name}[{max(1, len(chosen))}] = {{{body}}};\n")
    parts.append(_ints("sc_signal_buf", [s.buffer for s in form.signals]))
    parts.append(c_array("char *const", "sc_buffer_names",
                         [c_string(n) for n in form.buffer_names]))
    return "".join(parts)


def scenario_spec(form: ScenarioForm, *, identifier: str, description: str,
                  stop_time: float, files: dict[str, Path], compiled: list[str]) -> CoreSpec:
    """The scenario as a core: its variables, its files, its default experiment.

    Parameters
    ----------
    form : ScenarioForm
        The scenario's C forms.
    identifier : str
        The FMU's model identifier.
    description : str
        The model description's ``description``.
    stop_time : float
        The default experiment's stop time, s.
    files : dict of str to Path
        Every C file, written out (name -> path).
    compiled : list of str
        The files compiled on their own (besides the FMI interface).

    """
    reals = [p for p in form.parameters if p.kind == "Real"]
    integers = [p for p in form.parameters if p.kind == "Integer"]
    variables = [Variable(p.name, "Real", i, "parameter", float(p.value), p.unit,
                          p.description) for i, p in enumerate(reals)]
    variables += [Variable(s.name, "Real", len(reals) + i, "output", None, s.unit,
                           s.description) for i, s in enumerate(form.signals)]
    variables += [Variable(p.name, "Integer", i, "parameter", int(p.value), p.unit,
                           p.description) for i, p in enumerate(integers)]
    core = files[SCENARIO_CORE.name]
    support = tuple(files[n] for n in compiled if n != SCENARIO_CORE.name)
    headers = tuple(p for n, p in sorted(files.items())
                    if n not in compiled and n != "block_core.h")
    return CoreSpec(identifier=identifier, description=description,
                    variables=tuple(variables), core=core, headers=headers, support=support,
                    feedthrough=False, dependencies={s.name: () for s in form.signals},
                    experiment=(("stopTime", float(stop_time)), ("stepSize", form.step)),
                    # names such as leader.x or channel.leader__to__follower1__loss; flat,
                    # since fmpy's check of structured names parses each one (seconds for
                    # hundreds of them)
                    naming="flat")
