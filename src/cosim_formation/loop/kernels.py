"""The C forms a block offers the compiled step loop: kernel descriptions.

A block's :meth:`~cosim_formation.master.block.Block.kernels` describes, over indices of
the master's signal buffer, what its ``output`` and ``update`` compute, so that the C loop
(``loop.c``) does the same; the descriptions are plain data:

- :class:`CoreKernel`: a block core (``native/block_core.h``), the same C file as the
  block's FMU: its configuration, its parameter values, and which buffer entry goes into
  (comes out of) which of its variables (:func:`core_kernel` maps them by name: a port
  ``p`` of size n is the variables ``p[1]`` .. ``p[n]``, a scalar port the variable ``p``);
- :class:`LinearKernel`: ``y = D u + C x`` and ``x' = A x + B u`` (or the forward Euler
  form ``x += h (B u)``), dense matrices given as rows of (coefficient, operand) terms,
  exact zeros left out; the state is the block's own array, advanced in place. A kernel
  may say how its output coefficients are made of named gains (:data:`Combination`,
  :func:`gain_terms`), so that a form that takes the gains as parameters (the whole
  scenario as one FMU) computes the coefficients from them;
- :class:`FmuKernel`: an FMU instance driven through its FMI functions.

Arithmetic order: sums of terms are taken in the order of the terms from the first one.
Where the block's Python sums in that order the values are the same bits; the
controllers' gain products (``np.dot`` / ``np.matmul``, BLAS kernels with other orders and
fused multiply-adds) may differ from them in the last bits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NoReturn, Protocol

import numpy as np

from cosim_formation.errors import DiagramError
from cosim_formation.native.core import CoreSpec

#: one row of a linear map: (coefficient, operand) terms; operand >= 0 a buffer index,
#: -1 - j the state entry j
Row = list[tuple[float, int]]
#: how a coefficient is made of named gains: the sum of factor * gain, in this order
#: (empty: a fixed number)
Combination = tuple[tuple[float, str], ...]


class PortLike(Protocol):
    """What the loop reads of a port: its name and size (a block's ``Port``)."""

    @property
    def name(self) -> str: ...  # noqa: D102

    @property
    def shape(self) -> tuple[int, ...]: ...  # noqa: D102

    @property
    def size(self) -> int: ...  # noqa: D102


class Slots:
    """Buffer indices of a block's ports (from the master's ``slots``).

    Parameters
    ----------
    slots : dict of str to (int, tuple)
        ``block.port`` -> (offset, shape), inputs mapped to their source's slot.
    block : str
        The block's name.

    """

    def __init__(self, slots: Mapping[str, tuple[int, tuple[int, ...]]], block: str) -> None:
        self._slots = slots
        self._name = block

    def __call__(self, port: str) -> list[int]:
        """The buffer indices of ``port``'s elements, C order."""
        offset, shape = self._slots[f"{self._name}.{port}"]
        return list(range(offset, offset + math.prod(shape)))


class CoreHandle(Protocol):
    """A started core instance, as a kernel's hooks see it (:mod:`cosim_formation.loop.cores`)."""

    pointer: int | None
    reals: np.ndarray
    integers: np.ndarray

    def function(self, name: str, restype: Any, *argtypes: Any) -> Any:
        """The core's exported C function ``name`` (renamed with its prefix)."""


@dataclass
class CoreKernel:
    """A block core run by the loop.

    Attributes
    ----------
    block : str
        The block's name (for messages).
    spec : CoreSpec
        The core's configuration (one unit of the library per distinct one).
    parameters : mapping of str to float or int
        Values of parameters (and unconnected inputs) set before the core starts.
    in_buf, in_vr : list of int
        Buffer index and Real value reference of each input element.
    out_buf, out_vr : list of int
        The same for each output element.
    update : bool
        Call ``block_advance`` in the update phase (a core with state or time).
    prepare : callable, optional
        ``prepare(handle)`` after the parameters are set, before ``block_start``.
    finish : callable, optional
        ``finish(handle)`` when the run ends (also after an error), before it is freed.

    """

    block: str
    spec: CoreSpec
    parameters: Mapping[str, float | int]
    in_buf: list[int]
    in_vr: list[int]
    out_buf: list[int]
    out_vr: list[int]
    update: bool = True
    prepare: Callable[[CoreHandle], None] | None = None
    finish: Callable[[CoreHandle], None] | None = None


@dataclass
class LinearKernel:
    """``y = D u + C x``; ``x' = A x + B u`` or ``x += h (B u)`` (``euler``).

    Attributes
    ----------
    y_dst : list of int
        Buffer index of each output.
    y_rows : list of Row
        Each output's terms, summed in order.
    state : ndarray or None
        The block's state array (float64, contiguous), advanced in place.
    x_rows : list of Row
        Each state entry's update terms.
    euler : bool
        ``x_i += (sum of terms) * h`` instead of ``x_i = sum of terms``.
    gains : dict of str to float
        Named gains and their values (empty: the coefficients are only numbers).
    y_gains : list of list of Combination
        Per output row, per term: how its coefficient is made of ``gains`` (empty: every
        coefficient is a fixed number); evaluated in order, they give the coefficients.

    """

    y_dst: list[int]
    y_rows: list[Row]
    state: np.ndarray | None = None
    x_rows: list[Row] = field(default_factory=list)
    euler: bool = False
    gains: dict[str, float] = field(default_factory=dict)
    y_gains: list[list[Combination]] = field(default_factory=list)


@dataclass
class FmuKernel:
    """An FMU instance driven through its FMI functions (``fmu_calls.c``).

    Attributes
    ----------
    version : {2, 3}
        FMI version.
    instance : int
        The instance's address.
    functions : tuple
        The FMU's (set, get, doStep) functions for float64 values (ctypes functions).
    inputs, outputs : list of tuple
        Runs of adjacent values: (value references (ctypes array), their count, address
        of the values in the buffer, count of values).
    feedthrough : bool
        Set the inputs before getting the outputs.
    fail : callable
        ``fail(function, status, t, h, last_successful, early_return)`` raises the block's
        own error for a call that failed (function: 1 set, 2 get, 3 doStep, 4 doStep asked
        to end the run; ``h`` the step of a doStep, s; the last two: FMI 3.0 doStep's
        output arguments), or the block's ``EndRun``.
    post : ctypes function, optional
        For an FMU in a host process of its own: its proxy's ``cosim_proxy_step_post``
        (``int post(instance, t, h)``), with which the loop posts the steps of all such
        FMUs before it takes their replies, so that the hosts step at the same time.

    """

    version: int
    instance: int
    functions: tuple[Any, Any, Any]
    inputs: list[tuple]
    outputs: list[tuple]
    feedthrough: bool
    fail: Callable[[int, int, float, float, float, bool], NoReturn]
    post: Any = None


Kernel = CoreKernel | LinearKernel | FmuKernel


def dense_rows(matrix: np.ndarray, operands: Sequence[int]) -> list[Row]:
    """The rows of ``matrix @ operands`` as term lists, exact zeros left out."""
    matrix = np.asarray(matrix, dtype=float)
    return [[(float(c), int(o)) for c, o in zip(row, operands, strict=True) if c != 0.0]
            for row in matrix]


def gain_names(name: str, shape: tuple[int, ...]) -> list[list[str]]:
    """The names ``name[i,j]`` (1-based) of the entries of a gain matrix of ``shape``."""
    rows, cols = shape
    return [[f"{name}[{i + 1},{j + 1}]" for j in range(cols)] for i in range(rows)]


def gain_terms(name: str, gain: np.ndarray, *, factor: float = 1.0,
               right: np.ndarray | None = None) -> list[list[Combination]]:
    """How each entry of ``factor * gain`` (or ``factor * gain @ right``) is made of gains.

    Parameters
    ----------
    name : str
        The gain's name; its entries are ``name[i,j]`` (1-based).
    gain : ndarray, shape (r, c)
        The gain (only its shape is read).
    factor : float
        A number every entry is multiplied by (-1.0 for ``-K``).
    right : ndarray, shape (c, n), optional
        A fixed matrix on the right (an embedding); its zeros are left out.

    Returns
    -------
    list of list of Combination
        Shape (r, c), or (r, n) with ``right``.

    """
    names = gain_names(name, np.shape(gain))
    if right is None:
        return [[((factor, n),) for n in row] for row in names]
    fixed = np.asarray(right, dtype=float)
    return [[tuple((factor * float(fixed[m, j]), row[m]) for m in range(len(row))
                   if fixed[m, j] != 0.0) for j in range(fixed.shape[1])] for row in names]


def side_by_side(*blocks: list[list[Combination]]) -> list[list[Combination]]:
    """The combinations of column blocks put side by side (as ``np.hstack`` the values)."""
    return [[c for block in row for c in block] for row in zip(*blocks, strict=True)]


def kept_terms(matrix: np.ndarray, made: list[list[Combination]]) -> list[list[Combination]]:
    """The combinations of the terms :func:`dense_rows` keeps of ``matrix`` (its non-zeros)."""
    values = np.asarray(matrix, dtype=float)
    return [[made[i][j] for j, c in enumerate(row) if c != 0.0] for i, row in enumerate(values)]


def variable_names(port: PortLike) -> list[str]:
    """The core variables of a port: ``p[1]`` .. ``p[n]``, or ``p`` for a scalar."""
    if port.shape == ():
        return [port.name]
    return [f"{port.name}[{i + 1}]" for i in range(port.size)]


def core_kernel(block: str, spec: CoreSpec, parameters: Mapping[str, float | int], *,
                inputs: Sequence[PortLike], outputs: Sequence[PortLike], slots: Slots,
                update: bool = True, prepare: Callable[[CoreHandle], None] | None = None,
                finish: Callable[[CoreHandle], None] | None = None) -> CoreKernel:
    """The kernel of a block whose ports are its core's variables of the same names.

    Raises
    ------
    DiagramError
        A port element with no Real variable of its name in the core.

    """
    reals = {v.name: v for v in spec.reals}

    def mapping(ports: Sequence[PortLike], causality: str) -> tuple[list[int], list[int]]:
        buf: list[int] = []
        vrs: list[int] = []
        for port in ports:
            for index, name in zip(slots(port.name), variable_names(port), strict=True):
                variable = reals.get(name)
                if variable is None or variable.causality != causality:
                    raise DiagramError(f"block {block!r}: its core {spec.identifier} has no "
                                       f"{causality} {name!r}")
                buf.append(index)
                vrs.append(variable.reference)
        return buf, vrs

    in_buf, in_vr = mapping(inputs, "input")
    out_buf, out_vr = mapping(outputs, "output")
    return CoreKernel(block=block, spec=spec, parameters=dict(parameters), in_buf=in_buf,
                      in_vr=in_vr, out_buf=out_buf, out_vr=out_vr, update=update,
                      prepare=prepare, finish=finish)
