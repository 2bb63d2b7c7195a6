"""The leader's command generator: r(t) = (x, y, z) in m, one time function per axis.

:class:`CommandStream` is what the leader sends about its command for delay compensation:
the command and its rate of change, ``[r, dr/dt]``; :class:`Constant` a source of fixed
values (the command input of a sender whose own command nobody receives).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim_formation.blocks.sources.parameters import constant_form, functions_form
from cosim_formation.blocks.sources.spec import AXES, command_spec, command_stream_spec
from cosim_formation.blocks.sources.timefunctions import HeldVector, TimeFunction
from cosim_formation.blocks.units import COMMAND_STREAM_UNITS, OUTPUT_UNITS
from cosim_formation.errors import BlockParameterError
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import CoreForm


class CommandGenerator(Block):
    """Writes the command ``r`` (shape (3,), m) at every communication point.

    Parameters
    ----------
    name : str
        Block name.
    axes : sequence of TimeFunction
        The command along x, y and z (three functions of time, m).

    """

    def __init__(self, name: str, *, axes: Sequence[TimeFunction]) -> None:
        super().__init__(name, outputs=[Port("r", (3,), OUTPUT_UNITS)])
        self.axes = tuple(axes)
        if len(self.axes) != 3:
            raise BlockParameterError(
                f"block {name!r}: expected 3 axis functions, got {len(self.axes)}")
        self._held = HeldVector(self.axes)

    def on_bind(self) -> None:
        """Cache the output view."""
        self._r = self.y["r"]

    def output(self, t: float) -> None:
        """Write r(t), m (sums of steps evaluated only when t crosses a switch time)."""
        self._r[...] = self._held(t)

    def core_form(self, *, step: float) -> CoreForm:
        """The source core summing this command's terms on x, y, z."""
        return functions_form(self.name, "CommandGenerator", command_spec, self.axes,
                              names=AXES, step=step)


class CommandStream(Block):
    """Writes ``c = [r, dr/dt]`` (shape (6,), m and m/s) at every communication point.

    ``r`` is the value of each axis function (the same numbers as
    :class:`CommandGenerator`), ``dr/dt`` its rate just after ``t``
    (:meth:`~cosim_formation.blocks.sources.timefunctions.TimeFunction.rate_at`): a receiver that
    gets this sample ``a`` seconds late knows the command over the last ``a`` seconds
    exactly when it was linear in time there (steps and ramps between their switches).

    Parameters
    ----------
    name : str
        Block name.
    axes : sequence of TimeFunction
        The command along x, y and z (m).

    """

    def __init__(self, name: str, *, axes: Sequence[TimeFunction]) -> None:
        super().__init__(name, outputs=[Port("c", (6,), COMMAND_STREAM_UNITS)])
        self.axes = tuple(axes)
        if len(self.axes) != 3:
            raise BlockParameterError(
                f"block {name!r}: expected 3 axis functions, got {len(self.axes)}")

    def on_bind(self) -> None:
        """Cache the output view."""
        self._c = self.y["c"]

    def output(self, t: float) -> None:
        """Write [r(t), dr/dt(t)]."""
        self._c[...] = self.value(t)

    def value(self, t: float) -> np.ndarray:
        """``[r(t), dr/dt(t)]`` at ``t`` (s), shape (6,)."""
        return np.array([a.value_at(t) for a in self.axes] + [a.rate_at(t) for a in self.axes])

    def core_form(self, *, step: float) -> CoreForm:
        """The source core giving this command's values and rates."""
        return functions_form(self.name, "CommandStream", command_stream_spec, self.axes,
                              names=AXES, step=step)


class Constant(Block):
    """A source that writes the same value at every point: output ``y``.

    Parameters
    ----------
    name : str
        Block name.
    value : array_like
        The value, shape (n,).
    unit : str or tuple of str or None
        Unit of ``y``.

    """

    def __init__(self, name: str, *, value: Sequence[float] | np.ndarray,
                 unit: str | tuple[str, ...] | None) -> None:
        self.value = np.array(value, dtype=float).reshape(-1)
        super().__init__(name, outputs=[Port("y", self.value.shape, unit)])

    def output(self, t: float) -> None:
        """Write the value."""
        self.y["y"][...] = self.value

    def core_form(self, *, step: float) -> CoreForm:
        """The source core writing this value."""
        unit = self.outputs["y"].unit
        return constant_form(self.value.tolist(), unit, step=step)
