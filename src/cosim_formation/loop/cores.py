"""A block core's instance in this process: created, given its parameters, started, freed.

The loop's library holds every core of a diagram, each under a prefix
(:mod:`cosim_formation.loop.library`); a :class:`CoreInstance` is one instance of one of
them, reached through its renamed ABI functions (``native/block_core.h``).
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from typing import Any

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.native.core import CoreSpec


class CoreInstance:
    """One started instance of a core.

    Parameters
    ----------
    lib : ctypes.CDLL
        The library with the core.
    prefix : str
        The core's prefix in it.
    spec : CoreSpec
        Its configuration.
    block : str
        The block it runs (for messages).

    Raises
    ------
    SimulationError
        Out of memory.

    """

    def __init__(self, lib: ctypes.CDLL, prefix: str, spec: CoreSpec, block: str) -> None:
        self._lib, self.prefix, self.spec, self.block = lib, prefix, spec, block
        new = self.function("block_new", ctypes.c_void_p)
        self._free = self.function("block_free", None, ctypes.c_void_p)
        self.pointer: int | None = new()
        #: True once block_start succeeded
        self.started = False
        if not self.pointer:
            raise SimulationError(f"block {block!r}: out of memory for its core")
        reals = self.function("block_reals", ctypes.c_void_p, ctypes.c_void_p)(self.pointer)
        integers = self.function("block_integers", ctypes.c_void_p,
                                 ctypes.c_void_p)(self.pointer)
        n_real, n_int = len(spec.reals), len(spec.integers)
        self.real_address = int(reals)
        self.reals = np.ctypeslib.as_array((ctypes.c_double * max(1, n_real)).from_address(
            int(reals)))[:n_real]
        self.integers = np.ctypeslib.as_array((ctypes.c_int * max(1, n_int)).from_address(
            int(integers)))[:n_int]

    def function(self, name: str, restype: Any, *argtypes: Any) -> Any:
        """The core's C function ``name`` (an ABI function or an export), typed."""
        fn = getattr(self._lib, self.prefix + name)
        fn.restype, fn.argtypes = restype, list(argtypes)
        return fn

    def address(self, name: str) -> int:
        """The address of the core's C function ``name``."""
        value = ctypes.cast(getattr(self._lib, self.prefix + name), ctypes.c_void_p).value
        if value is None:  # pragma: no cover - a symbol of the library
            raise SimulationError(f"block {self.block!r}: no function {name} in its core")
        return value

    def set(self, values: Mapping[str, float | int]) -> None:
        """Set parameters (and unconnected inputs) by name.

        Raises
        ------
        SimulationError
            A name that is not a variable of the core.

        """
        variables = self.spec.by_name()
        for name, value in values.items():
            v = variables.get(name)
            if v is None:
                raise SimulationError(f"block {self.block!r}: its core has no variable "
                                      f"{name!r}")
            if v.kind == "Real":
                self.reals[v.reference] = float(value)
            else:
                self.integers[v.reference] = int(value)

    def start(self, t0: float) -> None:
        """``block_start(t0)``: check the parameters and start a run.

        Raises
        ------
        SimulationError
            The core refused its parameters (its message).

        """
        start = self.function("block_start", ctypes.c_char_p, ctypes.c_void_p, ctypes.c_double)
        problem = start(self.pointer, float(t0))
        if problem:
            raise SimulationError(f"block {self.block!r}: its core refused to start: "
                                  f"{problem.decode(errors='replace')}")
        self.started = True

    def advance(self, t: float, h: float) -> None:
        """``block_advance(t, h)`` with the inputs already in :attr:`reals`.

        Raises
        ------
        SimulationError
            The core failed (its message).

        """
        advance = self.function("block_advance", ctypes.c_char_p, ctypes.c_void_p,
                                ctypes.c_double, ctypes.c_double)
        problem = advance(self.pointer, float(t), float(h))
        if problem:
            raise SimulationError(f"block {self.block!r}: its core failed at t = {t:.10g} s: "
                                  f"{problem.decode(errors='replace')}")

    def free(self) -> None:
        """Free the instance (idempotent)."""
        if self.pointer:
            self._free(self.pointer)
            self.pointer = None
