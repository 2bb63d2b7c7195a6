"""What each block kind offers the compiled step loop: a C kernel description.

A kernel description says, over indices of the master's signal buffer, what a block's
``output`` and ``update`` compute, so that the C loop (``loop.c``) does the same:

- :class:`FmuKernel`: an FMU block driven through its function pointers, as the stepping
  helper (:mod:`cosim_formation.fmu.stepper`) does, from its ``stepper_spec``;
- :class:`LinearKernel`: ``y = D u + C x (+ w(t))`` and ``x' = A x + B u`` (or the forward
  Euler form ``x += h (B u)``), dense matrices given as rows of (coefficient, operand)
  terms, exact zeros left out; the state is the block's own array, advanced in place;
- :class:`MixerKernel`: paper eq. (22) in the order of
  :meth:`~cosim_formation.blocks.mixer.MotorMixer.output` (bit for bit);
- :class:`SourceKernel`: outputs that are functions of time only, evaluated for a chunk of
  steps in numpy before the loop runs them (the same numbers as the block's ``output``);
- the channel: :mod:`cosim_formation.loop.channel`.

:func:`kernel_of` returns a block's description, or None when its kind has none (the run
then takes the master's plain loop). A block class may offer its own by defining
``loop_kernel(slot)``; the built-in kinds are in :data:`BUILDERS`.

Arithmetic order: sums of terms are taken in the order of the terms from the first one.
Where the block's Python sums in that order (mixer, disturbances, the followers'
integrators, sources) the values are the same bits; the controllers' gain products
(``np.dot`` / ``np.matmul``, OpenBLAS kernels with other orders and fused multiply-adds)
may differ from them in the last bits.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cosim_formation.blocks.command import CommandGenerator, CommandStream, Constant
from cosim_formation.blocks.controllers import (
    FollowerController,
    FollowerControllers,
    LeaderController,
)
from cosim_formation.blocks.disturbance import InputDisturbance, OutputDisturbance
from cosim_formation.blocks.formation import FormationGeometry
from cosim_formation.blocks.mixer import MotorMixer
from cosim_formation.blocks.prediction import LeaderPrediction
from cosim_formation.blocks.timefunctions import Sine, TimeFunction
from cosim_formation.blocks.units import POSITION_INDEX
from cosim_formation.master.block import Block

#: a column of the time table: the values at an array of times (s), same shape
Column = Callable[[np.ndarray], np.ndarray]
#: one row of a linear map: (coefficient, operand) terms, or (coefficient, operand,
#: operand) for a product of two signals (outputs only); operand >= 0 a buffer index,
#: -1 - j the state entry j; a term is (coefficient * operand) * operand
Row = list[tuple[float, int] | tuple[float, int, int]]


class Slots:
    """Buffer indices of a block's ports (from the master's ``slots``).

    Parameters
    ----------
    slots : dict of str to (int, tuple)
        ``block.port`` -> (offset, shape), inputs mapped to their source's slot.
    block : Block
        The block.

    """

    def __init__(self, slots: dict[str, tuple[int, tuple[int, ...]]], block: Block) -> None:
        self._slots = slots
        self._name = block.name

    def __call__(self, port: str) -> list[int]:
        """The buffer indices of ``port``'s elements, C order."""
        offset, shape = self._slots[f"{self._name}.{port}"]
        return list(range(offset, offset + math.prod(shape)))


@dataclass
class FmuKernel:
    """An FMU block with a ``stepper_spec``, stepped by the loop."""

    block: Any


@dataclass
class SourceKernel:
    """``buffer[dst[j]] = columns[j](t)``: outputs that depend on time only."""

    dst: list[int]
    columns: list[Column]


@dataclass
class LinearKernel:
    """``y = D u + C x (+ w(t))``; ``x' = A x + B u`` or ``x += h (B u)`` (``euler``).

    Attributes
    ----------
    y_dst : list of int
        Buffer index of each output.
    y_rows : list of Row
        Each output's terms, summed in order.
    y_columns : list of Column or None
        Per output, a time function added last (a disturbance), or None.
    state : ndarray or None
        The block's state array (float64, contiguous), advanced in place.
    x_rows : list of Row
        Each state entry's update terms.
    euler : bool
        ``x_i += (sum of terms) * h`` instead of ``x_i = sum of terms``.

    """

    y_dst: list[int]
    y_rows: list[Row]
    y_columns: list[Column | None] = field(default_factory=list)
    state: np.ndarray | None = None
    x_rows: list[Row] = field(default_factory=list)
    euler: bool = False


@dataclass
class MixerKernel:
    """Eq. (22): ``u`` (4 buffer indices) -> ``pwm`` (4), hover thrust m g."""

    u: list[int]
    pwm: list[int]
    hover: float


Kernel = FmuKernel | SourceKernel | LinearKernel | MixerKernel


def dense_rows(matrix: np.ndarray, operands: Sequence[int]) -> list[Row]:
    """The rows of ``matrix @ operands`` as term lists, exact zeros left out."""
    matrix = np.asarray(matrix, dtype=float)
    return [[(float(c), int(o)) for c, o in zip(row, operands, strict=True) if c != 0.0]
            for row in matrix]


def state_operands(n: int) -> list[int]:
    """Operand codes of the state entries 0 .. n-1."""
    return [-1 - j for j in range(n)]


def time_column(function: TimeFunction) -> Column:
    """The values of ``function`` at an array of times, as its block's ``output`` gets them.

    The terms are added in order from 0.0, as
    :meth:`~cosim_formation.blocks.timefunctions.TimeFunction.value_at`; a sine is evaluated
    with :func:`math.sin` time by time (numpy's ``sin`` may differ in the last bit).
    """
    def values(t: np.ndarray) -> np.ndarray:
        total = np.zeros_like(t)
        for term in function.terms:
            if isinstance(term, Sine):
                total = total + np.array([term.value_at(x) for x in t.tolist()])
            else:
                total = total + term.values(t)
        return total
    return values


def _constant(value: float) -> Column:
    return lambda t: np.full(t.shape, value)


# --- the built-in block kinds ----------------------------------------------------------
def _leader(block: LeaderController, slot: Slots) -> LinearKernel:
    u = slot("r") + slot("x")
    d = np.hstack([block.KE, -block.K])
    return LinearKernel(y_dst=slot("U"), y_rows=dense_rows(d, u))


def _integrator_rows(x: list[int], yl: list[int], d: list[int]) -> list[Row]:
    """e_y' = e_y + h ((x_pos - yl) - d), the order of the controllers' update."""
    return [[(1.0, x[p]), (-1.0, yl[i]), (-1.0, d[i])] for i, p in enumerate(POSITION_INDEX)]


def _follower(block: FollowerController, slot: Slots) -> LinearKernel:
    d, x, xl, yl = slot("d"), slot("x"), slot("xl"), slot("yl")
    gains = np.hstack([block.K_XFE, -block.K_XF, -block.K_XL, -block.K_I])
    rows = dense_rows(gains, d + x + xl + state_operands(3))
    rows += [[(1.0, -1 - i)] for i in range(3)]
    return LinearKernel(y_dst=slot("U") + slot("e_y"), y_rows=rows, state=block.e_y,
                        x_rows=_integrator_rows(x, yl, d), euler=True)


def _followers(block: FollowerControllers, slot: Slots) -> list[Kernel]:
    kernels: list[Kernel] = []
    for j, f in enumerate(block.followers):
        d, x, xl, yl = (slot(f"{f}__{p}") for p in ("d", "x", "xl", "yl"))
        rows = dense_rows(block.G[j], d + state_operands(3) + x + xl)
        rows += [[(1.0, -1 - i)] for i in range(3)]
        kernels.append(LinearKernel(
            y_dst=slot(f"{f}__U") + slot(f"{f}__e_y"), y_rows=rows,
            state=block.e_y[j], x_rows=_integrator_rows(x, yl, d), euler=True))
    return kernels


def _prediction(block: LeaderPrediction, slot: Slots) -> list[Kernel] | None:
    """Velocity extrapolation: positions + age * velocities (``"model"``: no kernel)."""
    if block.mode != "velocity":
        return None
    positions, velocities = POSITION_INDEX, [p + 1 for p in POSITION_INDEX]
    kernels: list[Kernel] = []
    for f in block.followers:
        xl, yl = slot(f"{f}__xl"), slot(f"{f}__yl")
        x_age, y_age = slot(f"{f}__xl_age")[0], slot(f"{f}__yl_age")[0]
        rows: list[Row] = [[(1.0, i)] for i in xl]
        for p, v in zip(positions, velocities, strict=True):
            rows[p] = [(1.0, xl[p]), (1.0, xl[v], x_age)]
        rows += [[(1.0, yl[i]), (1.0, xl[v], y_age)] for i, v in enumerate(velocities)]
        kernels.append(LinearKernel(y_dst=slot(f"{f}__xl_hat") + slot(f"{f}__yl_hat"),
                                    y_rows=rows))
    return kernels


def _mixer(block: MotorMixer, slot: Slots) -> MixerKernel:
    return MixerKernel(u=slot("U"), pwm=slot("pwm"), hover=block.hover)


def _input_disturbance(block: InputDisturbance, slot: Slots) -> LinearKernel:
    columns: list[Column | None] = [
        time_column(f) if f.terms else None for f in block.channels]
    return LinearKernel(y_dst=slot("u_out"), y_rows=[[(1.0, i)] for i in slot("u_in")],
                        y_columns=columns)


def _output_disturbance(block: OutputDisturbance, slot: Slots) -> LinearKernel:
    x_in = slot("x_in")
    columns: list[Column | None] = [None] * len(x_in)
    for axis, entry in enumerate(POSITION_INDEX):
        if block.axes[axis].terms:
            columns[entry] = time_column(block.axes[axis])
    positions = [columns[e] for e in POSITION_INDEX]
    rows: list[Row] = [[(1.0, i)] for i in x_in]
    rows += [[(1.0, x_in[e])] for e in POSITION_INDEX]
    return LinearKernel(y_dst=slot("x_out") + slot("y_out"), y_rows=rows,
                        y_columns=columns + positions)


def _command(block: CommandGenerator, slot: Slots) -> SourceKernel:
    return SourceKernel(dst=slot("r"), columns=[time_column(a) for a in block.axes])


def _command_stream(block: CommandStream, slot: Slots) -> SourceKernel:
    def column(i: int) -> Column:
        return lambda t: np.array([block.value(x)[i] for x in t.tolist()])
    return SourceKernel(dst=slot("c"), columns=[column(i) for i in range(6)])


def _constant_source(block: Constant, slot: Slots) -> SourceKernel:
    return SourceKernel(dst=slot("y"), columns=[_constant(float(v)) for v in block.value])


def _formation(block: FormationGeometry, slot: Slots) -> SourceKernel:
    dst: list[int] = []
    columns: list[Column] = []
    last: list[Any] = [None, None]  # the times asked last and the table's rows at them

    def separation(column: int, axis: int) -> Column:
        def values(t: np.ndarray) -> np.ndarray:
            if last[0] is not t:
                last[0], last[1] = t, block.rows(t)
            return block.table[last[1], column, axis]
        return values

    for column, f in enumerate(block.followers):
        dst += slot(f)
        columns += [separation(column, axis) for axis in range(3)]
    return SourceKernel(dst=dst, columns=columns)


#: block class (exact type) -> its kernels
BUILDERS: dict[type, Callable[[Any, Slots], Kernel | list[Kernel] | None]] = {
    LeaderController: _leader,
    FollowerController: _follower,
    FollowerControllers: _followers,
    MotorMixer: _mixer,
    InputDisturbance: _input_disturbance,
    OutputDisturbance: _output_disturbance,
    CommandGenerator: _command,
    CommandStream: _command_stream,
    Constant: _constant_source,
    FormationGeometry: _formation,
    LeaderPrediction: _prediction,
}


def kernel_of(block: Block, slot: Slots) -> list[Kernel] | None:
    """The kernels that do ``block``'s work, or None when its kind offers none."""
    if getattr(block, "stepper_spec", None) is not None:
        return [FmuKernel(block)]
    if not all(p.float64 for p in (*block.inputs.values(), *block.outputs.values())):
        return None  # kernels work on the float64 buffer only
    own = getattr(block, "loop_kernel", None)
    if callable(own):
        made = own(slot)
    elif type(block) in BUILDERS:
        made = BUILDERS[type(block)](block, slot)
    else:
        return None
    if made is None:
        return None
    return list(made) if isinstance(made, list) else [made]
