"""Disturbances: added to a plant's inputs, or to a plant's position outputs.

:class:`InputDisturbance` sits between a controller and its plant: ``u_out = u_in + d(t)``
per control channel (u1 in N, u2..u4 in rad/s^2). :class:`OutputDisturbance` sits after the
plant: it adds ``d(t)`` (m) to the x, y, z entries of the state vector, as the paper does
for a wind gust ("a step function on the quadcopter's outputs"), and also gives the
disturbed positions alone. Both have direct feedthrough and no state. Disturbances that
are sums of steps are evaluated only when the time crosses one of their switch times
(:class:`~cosim_formation.blocks.sources.timefunctions.HeldVector`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from cosim_formation.blocks.sources.parameters import functions_form
from cosim_formation.blocks.sources.spec import (
    AXES,
    CHANNELS,
    input_disturbance_spec,
    output_disturbance_spec,
)
from cosim_formation.blocks.sources.timefunctions import HeldVector, Step, TimeFunction
from cosim_formation.blocks.units import INPUT_UNITS, OUTPUT_UNITS, POSITION_INDEX, STATE_UNITS
from cosim_formation.errors import BlockParameterError
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import Alias, CoreForm, FmuForm

#: x, y, z in the state vector as a slice (a strided view, no copy)
_POSITIONS = slice(POSITION_INDEX[0], POSITION_INDEX[-1] + 1, POSITION_INDEX[1] - POSITION_INDEX[0])
if tuple(range(12)[_POSITIONS]) != POSITION_INDEX:  # pragma: no cover - the state order
    raise ImportError(f"positions {POSITION_INDEX} are not equally spaced in the state")


def _functions(name: str, functions: Sequence[TimeFunction] | None, size: int
               ) -> tuple[TimeFunction, ...]:
    if functions is None:
        return tuple(TimeFunction() for _ in range(size))
    functions = tuple(functions)
    if len(functions) != size:
        raise BlockParameterError(
            f"block {name!r}: expected {size} time functions, got {len(functions)}")
    return functions


class InputDisturbance(Block):
    """``u_out = u_in + d(t)``, shape (4,), one time function per control channel.

    Parameters
    ----------
    name : str
        Block name.
    channels : sequence of 4 TimeFunction, optional
        The disturbance on u1 (N), u2, u3, u4 (rad/s^2); zero when omitted.

    """

    def __init__(self, name: str, *, channels: Sequence[TimeFunction] | None = None) -> None:
        super().__init__(name, inputs=[Port("u_in", (4,), INPUT_UNITS)],
                         outputs=[Port("u_out", (4,), INPUT_UNITS)], feedthrough=["u_in"])
        self.channels = _functions(name, channels, 4)
        self._active = [i for i, f in enumerate(self.channels) if f.terms]
        self._held = HeldVector(self.channels)

    def on_bind(self) -> None:
        """Cache the views."""
        self._in, self._out = self.u["u_in"], self.y["u_out"]

    def output(self, t: float) -> None:
        """Write ``u_in + d(t)`` (a channel without disturbance is copied as it is)."""
        out = self._out
        if len(self._active) == 4:
            np.add(self._in, self._held(t), out=out)
            return
        out[...] = self._in
        if self._active:
            d = self._held(t)
            for i in self._active:
                out[i] += d[i]

    def core_form(self, *, step: float) -> CoreForm:
        """The source core adding this disturbance's terms to u1..u4."""
        return functions_form(self.name, "InputDisturbance", input_disturbance_spec,
                              self.channels, names=CHANNELS, step=step)

    def fmu_form(self, *, step: float) -> FmuForm | None:
        """The core's FMU; none when nothing is added (the outputs are the inputs)."""
        if self._active:
            return super().fmu_form(step=step)
        return FmuForm(components=(), inputs={"u_in": ((),) * 4},
                       outputs={"u_out": tuple(Alias("u_in", i) for i in range(4))})


class OutputDisturbance(Block):
    """Adds d(t) (m) to the positions of a state vector; gives the state and the positions.

    Inputs: ``x_in`` (12,) the plant's state. Outputs: ``x_out`` (12,) the state with
    ``d`` added to x, y, z; ``y_out`` (3,) the disturbed x, y, z.

    Parameters
    ----------
    name : str
        Block name.
    axes : sequence of 3 TimeFunction, optional
        The disturbance on x, y, z (m); zero when omitted.

    """

    def __init__(self, name: str, *, axes: Sequence[TimeFunction] | None = None) -> None:
        super().__init__(name, inputs=[Port("x_in", (12,), STATE_UNITS)],
                         outputs=[Port("x_out", (12,), STATE_UNITS),
                                  Port("y_out", (3,), OUTPUT_UNITS)],
                         feedthrough=["x_in"])
        self.axes = _functions(name, axes, 3)
        self._active = [i for i, f in enumerate(self.axes) if f.terms]
        self._held = HeldVector(self.axes)

    def on_bind(self) -> None:
        """Cache the views."""
        self._in, self._x, self._y = self.u["x_in"], self.y["x_out"], self.y["y_out"]
        self._positions = self._x[_POSITIONS]

    def output(self, t: float) -> None:
        """Write the disturbed state and positions."""
        x = self._x
        x[...] = self._in
        if len(self._active) == 3:
            np.add(self._positions, self._held(t), out=self._positions)
        elif self._active:
            d = self._held(t)
            for i in self._active:
                x[POSITION_INDEX[i]] += d[i]
        self._y[...] = self._positions

    def core_form(self, *, step: float) -> CoreForm:
        """The source core adding this disturbance's terms to x, y, z."""
        return functions_form(self.name, "OutputDisturbance", output_disturbance_spec,
                              self.axes, names=AXES, step=step)

    def fmu_form(self, *, step: float) -> FmuForm | None:
        """The core's FMU; none when nothing is added (the outputs are the input's)."""
        if self._active:
            return super().fmu_form(step=step)
        return FmuForm(components=(), inputs={"x_in": ((),) * 12},
                       outputs={"x_out": tuple(Alias("x_in", i) for i in range(12)),
                                "y_out": tuple(Alias("x_in", i) for i in POSITION_INDEX)})


def disturbance_functions(items: Sequence[object], vehicle: str, n: int
                          ) -> tuple[TimeFunction, ...]:
    """The disturbance of ``vehicle`` on each of its ``n`` channels (4 input, 3 output).

    Parameters
    ----------
    items : sequence
        The ``[[disturbances.input]]`` or ``[[disturbances.output]]`` tables (``vehicle``,
        ``value`` of n, ``start`` and ``duration`` each one or n values).
    vehicle : str
        Whose disturbance.
    n : int
        Channels.

    Returns
    -------
    tuple of TimeFunction
        Per channel, a step (a pulse with a duration) for each non-zero value of an item
        for the vehicle, in item order.

    """
    terms: list[list[Step]] = [[] for _ in range(n)]
    for entry in items:
        item: Any = entry
        if item.vehicle != vehicle:
            continue
        starts, durations = _per_channel(item.start, n), _per_channel(item.duration, n)
        for i in range(n):
            if item.value[i] != 0.0:
                terms[i].append(Step(item.value[i], starts[i], durations[i]))
    return tuple(TimeFunction(tuple(t)) for t in terms)


def _per_channel(value: Any, n: int) -> list[Any]:
    return list(value) if isinstance(value, list | tuple) else [value] * n
