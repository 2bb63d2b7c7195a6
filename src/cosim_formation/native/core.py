"""A block's C core: what it is made of, and its generated configuration.

A block kind with a C core (the motor mixer, the channel, the sources, the prediction,
the measurement noise) writes it once, in its own folder, against the block-core ABI of
``block_core.h`` beside this module: variables indexed by value reference, and
``block_start``, ``block_evaluate`` and ``block_advance``. The same file is compiled

- into the block's FMU, behind the discrete blocks' FMI 2.0 and 3.0 interfaces
  (:mod:`cosim_formation.export.block_fmu`), and
- into the compiled step loop (:mod:`cosim_formation.loop`), where the symbols of each
  core are renamed with a prefix (:func:`unit_source`), so that any number of cores, of
  any kinds and configurations, live in one library.

A :class:`CoreSpec` describes one configuration of a core: its variables (names,
references, causality, start values, units), its C files and the generated text that
``block_config.h`` carries (:func:`config_text`). Reals come first in reference order:
parameters, inputs, outputs; then Integers (all parameters).
"""

from __future__ import annotations

import hashlib
import math
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from cosim_formation.errors import ExportError

#: This folder: ``block_core.h`` and the C pieces several cores share.
C_DIR = Path(__file__).parent
#: The ABI every core implements (block_core.h); each is renamed with a prefix in a loop.
ABI = ("block_new", "block_free", "block_reals", "block_integers", "block_start",
       "block_evaluate", "block_advance")
#: What every core is compiled with besides its own files.
ABI_FILES = (C_DIR / "block_core.h",)
#: the PCG64 generator the seeded cores share (numpy's bits): its source and header
PCG64 = (C_DIR / "pcg64.c", C_DIR / "pcg64.h")


@dataclass(frozen=True)
class Variable:
    """One scalar variable of a core (and of its FMU).

    Attributes
    ----------
    name : str
        Structured name, e.g. ``U[1]``; a port ``p`` of size n is the variables
        ``p[1]`` .. ``p[n]`` (a scalar port: ``p``).
    kind : {"Real", "Integer"}
        FMI 2.0 type (FMI 3.0: ``Float64``, ``Int32``).
    reference : int
        Value reference within its kind.
    causality : {"parameter", "input", "output"}
    start : float or int or None
        Start value (None for outputs).
    unit : str or None
    description : str

    """

    name: str
    kind: str
    reference: int
    causality: str
    start: float | int | None
    unit: str | None = None
    description: str = ""


@dataclass(frozen=True)
class CoreSpec:
    """One configuration of a block's C core.

    Attributes
    ----------
    identifier : str
        Model identifier of its FMU (the name of the binary).
    description : str
        The model description's ``description``.
    variables : tuple of Variable
        Reals in reference order (parameters, inputs, outputs), then Integers.
    core : Path
        The core's C file (the translation unit that implements the ABI).
    headers : tuple of Path
        Files the core includes (besides ``block_core.h``).
    support : tuple of Path
        C files compiled beside the core, once per library however many cores use them
        (with their headers in ``headers``).
    feedthrough : bool
        Outputs depend on the inputs of the same instant.
    dependencies : mapping of str to tuple of str
        Output name -> the inputs it depends on directly (empty: none).
    config : str
        The core's own C text in ``block_config.h`` (sizes, tables).
    exports : tuple of str
        Functions besides the ABI that the core offers a loop (renamed with the prefix).
    step_size : str or None
        The parameter whose start value is the FMU's ``DefaultExperiment`` step.
    fixed : tuple of str
        The parameters that fix the structure (the time grid, the sizes of buffers): a
        form that holds the block among others with a set-up done once (the whole
        scenario as one FMU) fixes their values when it is built.
    experiment : tuple of (str, float)
        More attributes of the FMU's ``DefaultExperiment`` (``stopTime``, ``stepSize``).
    naming : {"structured", "flat"}
        The FMU's ``variableNamingConvention``.

    """

    identifier: str
    description: str
    variables: tuple[Variable, ...]
    core: Path
    headers: tuple[Path, ...] = ()
    support: tuple[Path, ...] = ()
    feedthrough: bool = False
    dependencies: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    config: str = ""
    exports: tuple[str, ...] = ()
    step_size: str | None = None
    fixed: tuple[str, ...] = ()
    experiment: tuple[tuple[str, float], ...] = ()
    naming: str = "structured"

    @property
    def reals(self) -> list[Variable]:
        """The Real variables, in reference order."""
        return [v for v in self.variables if v.kind == "Real"]

    @property
    def integers(self) -> list[Variable]:
        """The Integer variables, in reference order."""
        return [v for v in self.variables if v.kind == "Integer"]

    def first(self, causality: str) -> int:
        """Reference of the first Real of ``causality`` (the next one's if none)."""
        order = ("parameter", "input", "output")
        before = order[: order.index(causality)]
        return sum(1 for v in self.reals if v.causality in before)

    @property
    def files(self) -> tuple[Path, ...]:
        """Every C file the core needs, the ABI's header included."""
        return (*ABI_FILES, self.core, *self.headers, *self.support)

    def by_name(self) -> dict[str, Variable]:
        """The variables by name."""
        return {v.name: v for v in self.variables}


def with_starts(spec: CoreSpec, start: Mapping[str, float | int] | None, *, what: str
                ) -> CoreSpec:
    """``spec`` with the given parameter or input start values.

    Raises
    ------
    ExportError
        A name that is no parameter or input of the core, or a value that is not a number.

    """
    if not start:
        return spec
    settable = {v.name: v for v in spec.variables if v.causality != "output"}
    unknown = sorted(set(start) - set(settable))
    if unknown:
        raise ExportError(f"{what}: no parameter or input named {unknown[:5]}")
    out = []
    for v in spec.variables:
        if v.name in start:
            value = start[v.name]
            try:
                v = replace(v, start=int(value) if v.kind == "Integer" else float(value))
            except (TypeError, ValueError) as error:
                raise ExportError(f"{what}: start value of {v.name!r} must be a number, "
                                  f"got {value!r}") from error
        out.append(v)
    return replace(spec, variables=tuple(out))


#: seeds an FMU's three Integer parameters carry (:func:`seed_parts`): every 64-bit seed
SEED_LIMIT = 2**64


def seed_parts(seed: int) -> dict[str, int]:
    """A 64-bit seed as an FMU's Integer (int32) parameters carry it.

    ``seed`` (the low 31 bits), ``seed_high`` (bits 31 to 61) and ``seed_top`` (bits 62
    and 63): ``seed = seed_top * 2**62 + seed_high * 2**31 + seed`` (``pcg64_join_seed``).

    Raises
    ------
    ExportError
        A seed outside [0, 2**64).

    """
    if not 0 <= int(seed) < SEED_LIMIT:
        raise ExportError(f"seed {seed} must be in [0, 2**64)")
    seed = int(seed)
    return {"seed": seed % 2**31, "seed_high": (seed >> 31) % 2**31, "seed_top": seed >> 62}


def c_double(x: float) -> str:
    """A C literal of the double ``x`` (infinities and NaN by name)."""
    if math.isinf(x):
        return "HUGE_VAL" if x > 0 else "-HUGE_VAL"
    if math.isnan(x):
        return "NAN"
    return repr(float(x))


def c_array(ctype: str, name: str, items: Sequence[object]) -> str:
    """A ``static const`` C array (one element at least)."""
    body = ", ".join(str(x) for x in items) if items else "0"
    return f"static const {ctype} {name}[{max(1, len(items))}] = {{{body}}};\n"


def c_string(text: str) -> str:
    """A C string literal of ``text``."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def config_text(spec: CoreSpec, token: str, *, prefix: str | None = None) -> str:
    """The generated ``block_config.h``: token, sizes, layout, names, start values.

    Parameters
    ----------
    spec : CoreSpec
        The configuration.
    token : str
        The FMU's GUID / instantiation token (any text in a loop).
    prefix : str, optional
        Rename the ABI and the core's exports to ``{prefix}{name}`` (a loop's library).

    """
    reals = spec.reals
    lines = [
        f"/* Generated by cosim_formation.native.core: {spec.identifier}. */",
        "#ifndef COSIM_BLOCK_CONFIG_H", "#define COSIM_BLOCK_CONFIG_H", "#include <math.h>",
        f"#define BLOCK_TOKEN {c_string(token)}",
        f"#define BLOCK_N_REAL {len(reals)}", f"#define BLOCK_N_INTEGER {len(spec.integers)}",
        f"#define BLOCK_VR_INPUT {spec.first('input')}",
        f"#define BLOCK_VR_OUTPUT {spec.first('output')}",
        f"#define BLOCK_FEEDTHROUGH {int(spec.feedthrough)}",
    ]
    if prefix is not None:
        lines += [f"#define {name} {prefix}{name}" for name in (*ABI, *spec.exports)]
    text = "\n".join([*lines, ""])
    text += c_array("char *const", "BLOCK_REAL_NAMES", [c_string(v.name) for v in reals])
    text += c_array("double", "BLOCK_REAL_START",
                    [c_double(float(v.start or 0.0)) for v in reals])
    text += c_array("int", "BLOCK_INTEGER_START", [int(v.start or 0) for v in spec.integers])
    return text + spec.config + "\n#endif\n"


def unit_source(spec: CoreSpec, prefix: str) -> str:
    """A translation unit of a loop's library: the core with its configuration and prefix."""
    return config_text(spec, prefix, prefix=prefix) + f'#include "{spec.core.name}"\n'


def token_of(spec: CoreSpec, fmi_version: int, *, files: Sequence[Path] = ()) -> str:
    """GUID / instantiation token: changes with the variables, the C sources, the version."""
    digest = hashlib.sha256(repr((fmi_version, spec.identifier, spec.variables,
                                  sorted(spec.dependencies.items()), spec.config)).encode())
    for path in (*spec.files, *files):
        digest.update(path.name.encode() + path.read_bytes())
    return "{" + str(uuid.UUID(digest.hexdigest()[:32])) + "}"
