"""The paper's eq. (2) as a pythonfmu Co-Simulation slave: a plant made by another exporter.

Each step integrates eq. (2) exactly for inputs held over the step (the angles are
polynomials of degree 2 in time, the positions of degree 4), so the FMU flies like our
LinearHover FMU. pythonfmu's variables declare no unit; ``Unit`` adds the ``unit``
attribute of the plant interface to the XML it writes. Nor does pythonfmu declare output
dependencies (FMI 2.0 then means: every output depends on every input); ``to_xml``
declares ``dependencies=""``, as the outputs are states. From ``crash_at`` on (never by
default) its do_step reads memory at address 0 and crashes its process, as an FMU with a
null dereference does.
"""

import ctypes

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

UNITS = {"u1": "N", "u2": "rad/s2", "u3": "rad/s2", "u4": "rad/s2",
         "x": "m", "vx": "m/s", "y": "m", "vy": "m/s", "z": "m", "vz": "m/s",
         "psi": "rad", "dpsi": "rad/s", "theta": "rad", "dtheta": "rad/s",
         "phi": "rad", "dphi": "rad/s", "m": "kg", "g": "m/s2",
         "x0": "m", "y0": "m", "z0": "m"}


class Unit(Real):
    """A pythonfmu Real that writes its unit into the model description."""

    def __init__(self, name, unit, **kwargs):
        super().__init__(name, **kwargs)
        self.unit = unit

    def to_xml(self):
        node = super().to_xml()
        node.find("Real").set("unit", self.unit)
        return node


class ForeignHover(Fmi2Slave):
    author = "cosim-formation tests"
    description = "Quadcopter linearised about hover (paper eq. 2), written with pythonfmu"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m, self.g, self.x0, self.y0, self.z0 = 0.64, 9.81, 0.0, 0.0, 0.0
        self.crash_at = 1e300
        self.u1 = self.u2 = self.u3 = self.u4 = 0.0
        for name in ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta",
                     "phi", "dphi"):
            setattr(self, name, 0.0)
        for name in ("m", "g", "x0", "y0", "z0"):
            self.register_variable(Unit(name, UNITS[name], causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Unit("crash_at", "s", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        for name in ("u1", "u2", "u3", "u4"):
            self.register_variable(Unit(name, UNITS[name], causality=Fmi2Causality.input))
        for name in ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta",
                     "phi", "dphi"):
            self.register_variable(Unit(name, UNITS[name], causality=Fmi2Causality.output))

    def to_xml(self, model_options=None):
        root = super().to_xml(model_options or {})
        for unknown in root.iterfind("ModelStructure/Outputs/Unknown"):
            unknown.set("dependencies", "")
        return root

    def exit_initialization_mode(self):
        self.x, self.y, self.z = self.x0, self.y0, self.z0

    def do_step(self, current_time, step_size):
        if current_time + step_size > self.crash_at + 1e-12:
            ctypes.string_at(0)  # a null dereference: SIGSEGV
        h, g = step_size, self.g
        # attitude: double integrators of u2 (yaw), u3 (pitch), u4 (roll)
        psi, theta, phi = self.psi, self.theta, self.phi
        dpsi, dtheta, dphi = self.dpsi, self.dtheta, self.dphi
        self.psi = psi + dpsi * h + self.u2 * h**2 / 2
        self.dpsi = dpsi + self.u2 * h
        self.theta = theta + dtheta * h + self.u3 * h**2 / 2
        self.dtheta = dtheta + self.u3 * h
        self.phi = phi + dphi * h + self.u4 * h**2 / 2
        self.dphi = dphi + self.u4 * h
        # x'' = -g theta(t), y'' = g phi(t), z'' = u1 / m
        ax = [-g * theta, -g * dtheta, -g * self.u3]
        ay = [g * phi, g * dphi, g * self.u4]
        self.x, self.vx = self._integrate(self.x, self.vx, ax, h)
        self.y, self.vy = self._integrate(self.y, self.vy, ay, h)
        self.z, self.vz = self._integrate(self.z, self.vz, [self.u1 / self.m, 0.0, 0.0], h)
        return True

    @staticmethod
    def _integrate(p, v, a, h):
        """Position and velocity after h under the acceleration a0 + a1 t + a2 t^2 / 2."""
        a0, a1, a2 = a
        return (p + v * h + a0 * h**2 / 2 + a1 * h**3 / 6 + a2 * h**4 / 24,
                v + a0 * h + a1 * h**2 / 2 + a2 * h**3 / 6)
