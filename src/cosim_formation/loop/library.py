"""The compiled loop's C library: its source put together, compiled once, and its structs.

The source is ``fmu/stepper/stepper.c`` (the FMU calls), then, when the diagram has a
channel, the channel FMU's core with that channel's generated configuration, then
``loop.c``: one self-contained C file, written into the cache folder under the SHA-256 of
its text and compiled by :func:`cosim_formation.native.load` (gcc at first use; None
without a compiler). The ctypes structures here mirror ``loop.c``'s.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
from pathlib import Path

from cosim_formation import native
from cosim_formation.cachedir import cache_dir
from cosim_formation.fmu.stepper import SOURCE as STEPPER_SOURCE

LOOP_SOURCE = Path(__file__).with_name("loop.c")

#: every pointer of the structures: an address (int), as numpy gives them
_ptr = ctypes.c_void_p


class Op(ctypes.Structure):
    """``cl_op``: one due call of a phase."""

    _fields_ = [("kind", ctypes.c_int), ("index", ctypes.c_int), ("period", ctypes.c_int),
                ("h", ctypes.c_double)]


class Linear(ctypes.Structure):
    """``cl_linear``: rows of terms (CSR) for the outputs and the state update."""

    _fields_ = [("n_y", ctypes.c_int), ("y_dst", _ptr), ("y_start", _ptr),
                ("y_src", ctypes.c_void_p), ("y_src2", ctypes.c_void_p),
                ("y_coef", _ptr), ("y_column", _ptr),
                ("n_x", ctypes.c_int), ("x", _ptr), ("x_next", _ptr),
                ("x_start", _ptr), ("x_src", ctypes.c_void_p), ("x_coef", _ptr),
                ("euler", ctypes.c_int)]


class Mixer(ctypes.Structure):
    """``cl_mixer``: eq. (22)."""

    _fields_ = [("u", ctypes.c_int * 4), ("pwm", ctypes.c_int * 4), ("hover", ctypes.c_double)]


class Source(ctypes.Structure):
    """``cl_source``: buffer entries written from columns of the time table."""

    _fields_ = [("n", ctypes.c_int), ("dst", _ptr), ("column", _ptr)]


class Context(ctypes.Structure):
    """``cl_ctx``: everything one run of the loop reads and writes."""

    _fields_ = [
        ("buf", _ptr), ("t0", ctypes.c_double), ("h", ctypes.c_double),
        ("k", ctypes.c_int64), ("k_last", ctypes.c_int64), ("stage", ctypes.c_int),
        ("op", ctypes.c_int),
        ("n_out", ctypes.c_int), ("n_upd", ctypes.c_int),
        ("out", _ptr), ("upd", _ptr),
        ("units", ctypes.c_void_p), ("linear", _ptr),
        ("mixer", _ptr), ("source", _ptr),
        ("table", _ptr), ("k_table", ctypes.c_int64), ("table_rows", ctypes.c_int64),
        ("channel", ctypes.c_void_p), ("ch_n_in", ctypes.c_int), ("ch_n_out", ctypes.c_int),
        ("ch_in_buf", _ptr), ("ch_in_vr", _ptr), ("ch_out_buf", _ptr),
        ("ch_out_vr", _ptr), ("ch_counts", _ptr), ("ch_relayed", _ptr),
        ("ch_last_k", ctypes.c_int64),
        ("limits", _ptr), ("n_buf", ctypes.c_int64),
        ("n_obs", ctypes.c_int), ("obs_period", _ptr),
        ("rec_every", ctypes.c_int64), ("rec_n", ctypes.c_int), ("rec_index", _ptr),
        ("rec_row", _ptr), ("rec_free", ctypes.c_int64), ("rec_written", ctypes.c_int64),
        ("failed_unit", ctypes.c_size_t), ("failed_function", ctypes.c_int),
        ("status", ctypes.c_int), ("flagged", ctypes.c_int64), ("message", _ptr),
    ]


def source_text(channel_core: str | None) -> str:
    """The loop's whole C source, with the channel core's text when there is one."""
    parts = [STEPPER_SOURCE.read_text(encoding="utf-8")]
    if channel_core is not None:
        parts.append(channel_core)
    parts.append(LOOP_SOURCE.read_text(encoding="utf-8"))
    return "\n".join(parts)


_loaded: dict[str | None, ctypes.CDLL | None] = {}


def load(channel_core: str | None) -> ctypes.CDLL | None:
    """The compiled library of the loop (with ``channel_core``'s text), or None.

    Loaded once per process and channel core (a folder that cannot be written, or no
    compiler, gives None, for this process).
    """
    if channel_core not in _loaded:
        _loaded[channel_core] = _load(channel_core)
    return _loaded[channel_core]


def _load(channel_core: str | None) -> ctypes.CDLL | None:
    try:
        text = source_text(channel_core)
    except OSError:  # an installation without the C sources: the plain loop
        return None
    tag = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = cache_dir()
    base = Path(tempfile.mkdtemp(prefix="cosim-loop-")) if folder is None \
        else folder / "native" / "sources"
    path = base / f"cosim_loop_{tag}.c"
    try:
        if not path.is_file():  # written whole (processes may race for it), then renamed
            base.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".c", dir=base)
            with os.fdopen(fd, "w", encoding="utf-8") as handle:
                handle.write(text)
            os.replace(tmp, path)
    except OSError:
        return None
    lib = native.load(path)
    if lib is not None and lib.cl_run.argtypes is None:
        lib.cl_run.argtypes = [ctypes.POINTER(Context), ctypes.c_int64]
        lib.cl_run.restype = ctypes.c_int
        if hasattr(lib, "cl_channel_new"):
            lib.cl_channel_new.restype = ctypes.c_void_p
            lib.cl_channel_free.argtypes = [ctypes.c_void_p]
            lib.cl_channel_real.restype = ctypes.c_void_p
            lib.cl_channel_real.argtypes = [ctypes.c_void_p]
            lib.cl_channel_integer.restype = ctypes.c_void_p
            lib.cl_channel_integer.argtypes = [ctypes.c_void_p]
            lib.cl_channel_start.restype = ctypes.c_void_p
            lib.cl_channel_start.argtypes = [ctypes.c_void_p, ctypes.c_double]
            lib.cl_channel_length.restype = ctypes.c_int
            lib.cl_channel_length.argtypes = [ctypes.c_void_p, ctypes.c_int]
            lib.cl_channel_copy.restype = None
            lib.cl_channel_copy.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int,
                                            ctypes.c_int] + [ctypes.c_void_p] * 6
            lib.cl_channel_use_ring.restype = None
            lib.cl_channel_use_ring.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                                ctypes.c_void_p, ctypes.c_int]
            lib.cl_channel_rng.restype = None
            lib.cl_channel_rng.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
    return lib
