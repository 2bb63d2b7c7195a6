"""Mock blocks with known answers for the master's tests."""

from __future__ import annotations

import numpy as np

from cosim_formation.errors import SimulationError
from cosim_formation.master import Block, Port


class Clock(Block):
    """y = t."""

    def __init__(self, name, *, period=1, log=None):
        super().__init__(name, outputs=[Port("y", (), "s")], period=period)
        self.log = log

    def output(self, t):
        self.y["y"][...] = t
        if self.log is not None:
            self.log.append(self.name)


class Constant(Block):
    def __init__(self, name, value, *, unit="1"):
        value = np.asarray(value, dtype=float)
        super().__init__(name, outputs=[Port("y", value.shape, unit)])
        self.value = value

    def output(self, t):
        self.y["y"][...] = self.value


class Gain(Block):
    """y = k*u, direct feedthrough; logs its calls."""

    def __init__(self, name, k, *, unit_in="s", unit_out="s", log=None, shape=()):
        super().__init__(name, inputs=[Port("u", shape, unit_in)],
                         outputs=[Port("y", shape, unit_out)], feedthrough=["u"])
        self.k = k
        self.log = log

    def output(self, t):
        self.y["y"][...] = self.k * self.u["u"]
        if self.log is not None:
            self.log.append(self.name)


class Integrator(Block):
    """x' = u, exact for an input held over the step; y = x."""

    def __init__(self, name, *, x0=0.0, unit_in="1", unit_out="1", period=1):
        super().__init__(name, inputs=[Port("u", (), unit_in)],
                         outputs=[Port("y", (), unit_out)], period=period)
        self.x0 = x0
        self.x = x0
        self.terminated = 0

    def initialize(self, t0):
        self.x = self.x0

    def output(self, t):
        self.y["y"][...] = self.x

    def update(self, t, h):
        self.x = self.x + h * float(self.u["u"])

    def get_state(self):
        return self.x

    def set_state(self, state):
        self.x = state

    def terminate(self):
        self.terminated += 1


class Delay(Block):
    """y(t_k) = u(t_{k-1}), y(t_0) = x0."""

    def __init__(self, name, *, x0=0.0, unit="s"):
        super().__init__(name, inputs=[Port("u", (), unit)], outputs=[Port("y", (), unit)])
        self.x0 = x0
        self.x = x0

    def initialize(self, t0):
        self.x = self.x0

    def output(self, t):
        self.y["y"][...] = self.x

    def update(self, t, h):
        self.x = float(self.u["u"])


class Add(Block):
    def __init__(self, name, *, unit="s"):
        super().__init__(name, inputs=[Port("a", (), unit), Port("b", (), unit)],
                         outputs=[Port("y", (), unit)], feedthrough=["a", "b"])

    def output(self, t):
        self.y["y"][...] = self.u["a"] + self.u["b"]


class Failing(Integrator):
    """An integrator that raises in update() from a given step on; counts terminate()."""

    def __init__(self, name, *, fail_step, phase="update", **kwargs):
        super().__init__(name, **kwargs)
        self.fail_step = fail_step
        self.phase = phase
        self.h = None

    def initialize(self, t0):
        super().initialize(t0)
        if self.phase == "initialize":
            raise SimulationError(f"{self.name}: cannot start")

    def output(self, t):
        if self.phase == "output" and self.h is not None and t >= self.fail_step * self.h:
            raise SimulationError(f"{self.name}: output broke at t = {t}")
        super().output(t)

    def update(self, t, h):
        self.h = h
        if self.phase == "update" and t >= self.fail_step * h - 1e-12:
            raise SimulationError(f"{self.name}: update broke at t = {t}")
        super().update(t, h)
