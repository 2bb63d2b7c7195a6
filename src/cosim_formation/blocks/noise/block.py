"""Measurement noise: seeded Gaussian white noise and a constant bias on measured positions.

:class:`MeasurementNoise` sits after a vehicle's output disturbance: what the vehicle's
controller and the channel see of it is ``x_out``, its state with, on x, y and z,

    x_out[p_i] = (x_in[p_i] + bias_i) + sigma_i z_i(k)

and ``y_out`` those positions; the other states pass as they are. ``z_i(k)`` are standard
normal numbers, one per axis and step k, drawn by :func:`normal` (Box-Muller) from the
uniform doubles of numpy's PCG64 seeded with the entropy ``[seed & 0xffffffff, seed >> 32,
stream, 1]`` (:func:`generator`): one stream per vehicle, none of them the channel's
(``default_rng(seed)``). The generator is written once in C too (``native/pcg64.c``), and
the block's C core (``noise_core.c``) draws the same numbers: a flight is the same bit for
bit in the plain and the compiled loop and in the block's FMU.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.blocks.units import OUTPUT_NAMES, OUTPUT_UNITS, POSITION_INDEX, STATE_UNITS
from cosim_formation.errors import BlockParameterError
from cosim_formation.master.block import Block, Port
from cosim_formation.master.forms import CoreForm
from cosim_formation.native.core import PCG64, SEED_LIMIT, CoreSpec, Variable, seed_parts

#: the core's C file, beside this module, and numpy's generator in C
CORE = Path(__file__).with_name("noise_core.c")
#: 2 pi as the double the C core has
TWO_PI = 2.0 * math.pi
#: largest stream number (an FMU's Integer parameter)
MAX_STREAM = 2**31 - 1


def generator(seed: int, stream: int) -> np.random.Generator:
    """The PCG64 generator of numpy seeded with the entropy ``[seed lo, seed hi, stream, 1]``."""
    words = np.array([seed & 0xFFFFFFFF, seed >> 32, stream, 1], dtype=np.uint32)
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(words)))


def normal(u1: float, u2: float) -> float:
    """A standard normal number from two uniform doubles in [0, 1) (Box-Muller).

    ``sqrt(-2 log(1 - u1)) cos(2 pi u2)`` with the C library's functions, as the core.
    """
    return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(TWO_PI * u2)


def draw(rng: np.random.Generator) -> np.ndarray:
    """One normal number per axis x, y, z, shape (3,)."""
    u = rng.random(6).tolist()
    return np.array([normal(u[2 * i], u[2 * i + 1]) for i in range(3)])


def _triple(name: str, key: str, values: Sequence[float], *, low: float | None) -> np.ndarray:
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.shape != (3,) or not np.all(np.isfinite(array)) or (
            low is not None and np.any(array < low)):
        allowed = "3 finite numbers" + ("" if low is None else f" >= {low:g}")
        raise BlockParameterError(f"block {name!r}: {key} must be {allowed} (x, y, z, m), "
                                  f"got {list(values)}")
    return array


def noise_spec() -> CoreSpec:
    """The noise core's variables (its ports' names), files and dependencies."""
    rows: list[tuple[str, str, float | None, str | None, str]] = [
        ("h", "parameter", 0.0, "s", "step grid: one sample per grid point t0 + k h (0: per step)")]
    for key, what in (("sigma", "standard deviation"), ("bias", "constant bias")):
        rows += [(f"{key}[{i + 1}]", "parameter", 0.0, "m", f"{what} of the measured {a}")
                 for i, a in enumerate(OUTPUT_NAMES)]
    rows += [(f"x_in[{e + 1}]", "input", 0.0, unit, "the state the output disturbance gives")
             for e, unit in enumerate(STATE_UNITS)]
    rows += [(f"x_out[{e + 1}]", "output", None, unit, "the measured state")
             for e, unit in enumerate(STATE_UNITS)]
    rows += [(f"y_out[{i + 1}]", "output", None, unit, "the measured position")
             for i, unit in enumerate(OUTPUT_UNITS)]
    reals = [Variable(name, "Real", vr, causality, start, unit, text)
             for vr, (name, causality, start, unit, text) in enumerate(rows)]
    integers = [Variable("seed", "Integer", 0, "parameter", 0, None, "seed, low 31 bits"),
                Variable("seed_high", "Integer", 1, "parameter", 0, None, "seed, bits 31-61"),
                Variable("seed_top", "Integer", 2, "parameter", 0, None, "seed, bits 62, 63"),
                Variable("stream", "Integer", 3, "parameter", 0, None,
                         "the vehicle's stream of the seed (its index)")]
    deps = {f"x_out[{e + 1}]": (f"x_in[{e + 1}]",) for e in range(12)}
    deps |= {f"y_out[{i + 1}]": (f"x_in[{p + 1}]",) for i, p in enumerate(POSITION_INDEX)}
    return CoreSpec(identifier="MeasurementNoise",
                    description="Measurement noise: seeded Gaussian white noise and a bias "
                                "on the measured x, y, z", variables=(*reals, *integers),
                    core=CORE, headers=(PCG64[1],), support=(PCG64[0],), feedthrough=True,
                    dependencies=deps, step_size=None, fixed=("h",))


class MeasurementNoise(Block):
    """Noise and bias on the positions of a measured state (see the module docstring).

    Inputs: ``x_in`` (12,). Outputs: ``x_out`` (12,), ``y_out`` (3,), m. Direct
    feedthrough; the state is the generator and the current sample.

    Parameters
    ----------
    name : str
        Block name.
    sigma, bias : sequence of 3 float
        Standard deviation (>= 0) and bias of x, y, z, m.
    seed : int
        The seed, 0 <= seed < 2**64.
    stream : int
        The vehicle's stream of the seed (its index), 0 <= stream < 2**31.

    Raises
    ------
    BlockParameterError
        A value out of those ranges, naming it.

    """

    def __init__(self, name: str, *, sigma: Sequence[float], bias: Sequence[float],
                 seed: int, stream: int) -> None:
        super().__init__(name, inputs=[Port("x_in", (12,), STATE_UNITS)],
                         outputs=[Port("x_out", (12,), STATE_UNITS),
                                  Port("y_out", (3,), OUTPUT_UNITS)], feedthrough=["x_in"])
        self.sigma = _triple(name, "sigma", sigma, low=0.0)
        self.bias = _triple(name, "bias", bias, low=None)
        if not 0 <= int(seed) < SEED_LIMIT or not 0 <= int(stream) <= MAX_STREAM:
            raise BlockParameterError(f"block {name!r}: seed {seed} must be in [0, 2**64) "
                                      f"and stream {stream} in [0, 2**31)")
        self.seed, self.stream = int(seed), int(stream)
        self.initialize(0.0)

    def initialize(self, t0: float) -> None:
        """Seed the generator; draw the sample of the start time."""
        self._rng = generator(self.seed, self.stream)
        self._z = draw(self._rng)

    def on_bind(self) -> None:
        """Cache the views."""
        self._in, self._x, self._y = self.u["x_in"], self.y["x_out"], self.y["y_out"]

    def output(self, t: float) -> None:
        """The measured state and position: the input with noise and bias on x, y, z."""
        x, x_in = self._x, self._in
        x[...] = x_in
        for i, p in enumerate(POSITION_INDEX):
            x[p] = (float(x_in[p]) + float(self.bias[i])) + float(self.sigma[i]) * self._z[i]
        self._y[...] = x[list(POSITION_INDEX)]

    def update(self, t: float, h: float) -> None:
        """Draw the samples up to the next step (one per base step of the block's period)."""
        for _ in range(self.period):
            self._z = draw(self._rng)

    def get_state(self) -> Any:
        """The generator's state and the current sample."""
        return self._rng.bit_generator.state, self._z.copy()

    def set_state(self, state: Any) -> None:
        """Restore a state from :meth:`get_state`."""
        self._rng = generator(self.seed, self.stream)
        self._rng.bit_generator.state = state[0]
        self._z = np.array(state[1], dtype=float)

    def core_form(self, *, step: float) -> CoreForm:
        """The noise core with this block's values, on the master's time grid."""
        values: dict[str, float | int] = {"h": float(step),
                                          **seed_parts(self.seed), "stream": self.stream}
        for i in range(3):
            values[f"sigma[{i + 1}]"] = float(self.sigma[i])
            values[f"bias[{i + 1}]"] = float(self.bias[i])
        return CoreForm(noise_spec(), values)

    def details(self) -> dict[str, Any]:
        """The seed and stream of the noise."""
        return {"seed": self.seed, "stream": self.stream}
