"""The compiled loop's C library: the loop, the FMI calls and a diagram's block cores.

:func:`build` puts together ``loop.c`` (which includes ``fmu_calls.c``) and one unit per
distinct block core configuration (:func:`cosim_formation.native.core.unit_source`: the
core's file with its generated configuration, its symbols renamed by a prefix), with the
C files the cores share, and has the toolchain compile it once
(:func:`cosim_formation.native.library`, cached by the hash of every text). The ctypes
structures here mirror ``loop.c``'s.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from pathlib import Path

from cosim_formation.errors import CompileError
from cosim_formation.native import library
from cosim_formation.native.core import CoreSpec, config_text, unit_source

LOOP_SOURCES = (Path(__file__).with_name("loop.c"), Path(__file__).with_name("fmu_calls.c"))

#: every pointer of the structures: an address (int), as numpy gives them
_ptr = ctypes.c_void_p


class Op(ctypes.Structure):
    """``cl_op``: one due call of a phase."""

    _fields_ = [("kind", ctypes.c_int), ("index", ctypes.c_int), ("period", ctypes.c_int),
                ("h", ctypes.c_double)]


class Linear(ctypes.Structure):
    """``cl_linear``: rows of terms (CSR) for the outputs and the state update."""

    _fields_ = [("n_y", ctypes.c_int), ("y_dst", _ptr), ("y_start", _ptr),
                ("y_src", ctypes.c_void_p), ("y_coef", _ptr),
                ("n_x", ctypes.c_int), ("x", _ptr), ("x_next", _ptr),
                ("x_start", _ptr), ("x_src", ctypes.c_void_p), ("x_coef", _ptr),
                ("euler", ctypes.c_int)]


class Core(ctypes.Structure):
    """``cl_core``: a started block core and where its inputs and outputs are."""

    _fields_ = [("core", ctypes.c_void_p), ("real", ctypes.c_void_p),
                ("evaluate", ctypes.c_void_p), ("advance", ctypes.c_void_p),
                ("feedthrough", ctypes.c_int),
                ("n_in", ctypes.c_int), ("in_buf", _ptr), ("in_vr", _ptr),
                ("n_out", ctypes.c_int), ("out_buf", _ptr), ("out_vr", _ptr)]


class Context(ctypes.Structure):
    """``cl_ctx``: everything one run of the loop reads and writes."""

    _fields_ = [
        ("buf", _ptr), ("t0", ctypes.c_double), ("h", ctypes.c_double),
        ("k", ctypes.c_int64), ("k_last", ctypes.c_int64), ("stage", ctypes.c_int),
        ("op", ctypes.c_int),
        ("n_out", ctypes.c_int), ("n_upd", ctypes.c_int), ("n_post", ctypes.c_int),
        ("out", _ptr), ("upd", _ptr),
        ("units", ctypes.c_void_p), ("linear", _ptr), ("core", _ptr),
        ("n_watch", ctypes.c_int), ("watch", _ptr), ("watch_period", _ptr),
        ("limits", _ptr), ("n_buf", ctypes.c_int64),
        ("n_obs", ctypes.c_int), ("obs_period", _ptr),
        ("rec_every", ctypes.c_int64), ("rec_n", ctypes.c_int), ("rec_index", _ptr),
        ("rec_row", _ptr), ("rec_free", ctypes.c_int64), ("rec_written", ctypes.c_int64),
        ("failed_unit", ctypes.c_size_t), ("failed_function", ctypes.c_int),
        ("status", ctypes.c_int), ("failed_core", ctypes.c_int),
        ("flagged", ctypes.c_int64), ("message", ctypes.c_char_p),
    ]


def unit_key(spec: CoreSpec) -> tuple[str, str]:
    """What makes two configurations of a core one unit: its file and generated text."""
    return str(spec.core), config_text(spec, "")


def sources(specs: Sequence[CoreSpec]) -> tuple[dict[str, str], list[str], list[str]]:
    """The library's files, the units compiled, and the prefix of each of ``specs``.

    Raises
    ------
    CompileError
        Two different C files of the same name (they are written side by side).

    """
    files: dict[str, str] = {}
    origin: dict[str, Path] = {}
    units = [LOOP_SOURCES[0].name]

    def add(path: Path) -> None:
        if path.name in origin and origin[path.name] != path:
            raise CompileError(f"compiled loop: two C files named {path.name!r}: "
                               f"{origin[path.name]} and {path}")
        origin[path.name] = path
        files[path.name] = path.read_text(encoding="utf-8")

    for path in LOOP_SOURCES:
        add(path)
    prefixes: dict[tuple[str, str], str] = {}
    for spec in specs:
        key = unit_key(spec)
        if key not in prefixes:
            prefixes[key] = prefix = f"u{len(prefixes)}_"
            files[f"{prefix}unit.c"] = unit_source(spec, prefix)
            units.append(f"{prefix}unit.c")
            for path in spec.files:
                add(path)
            for path in spec.support:
                if path.suffix == ".c" and path.name not in units:
                    units.append(path.name)
    return files, units, [prefixes[unit_key(s)] for s in specs]


def build(specs: Sequence[CoreSpec]) -> tuple[ctypes.CDLL, list[str]]:
    """The library of the loop with the cores of ``specs``, and each one's prefix.

    Raises
    ------
    CompileError
        No compiler, or a failed compilation.

    """
    files, units, prefixes = sources(specs)
    lib = library("cosim_loop", files, units=units)
    if lib.cl_run.argtypes is None:
        lib.cl_run.argtypes = [ctypes.POINTER(Context), ctypes.c_int64]
        lib.cl_run.restype = ctypes.c_int
    return lib, prefixes
