"""The linear model each vehicle's controller is designed on (``[design] method``).

- ``"paper"``: the hover model of the paper's eq. (2) with the design mass;
- ``"from-plant"``: the vehicle's plant FMU linearised about hover through its Model
  Exchange interface and mapped onto the paper's twelve states
  (:func:`cosim_formation.control.linear_model_from_plant`), with the start values the
  run gives the plant (mass -- the design mass when ``[design]`` sets one --, g and the
  vehicle's ``parameters``).

:class:`DesignModels` linearises each distinct (FMU, start values) once per build;
:func:`leader_poles` and :func:`weights` turn the rest of ``[design]`` into the design's
arrays. ``run`` and ``analyze`` both go through them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from cosim_formation.control.models import LinearModel, linear_model
from cosim_formation.control.paper import PAPER_Q, PAPER_R
from cosim_formation.errors import ControlDesignError, CosimError
from cosim_formation.scenario import schema

#: ``[design] method`` values
METHODS = ("paper", "from-plant")


def leader_poles(design: schema.Design) -> np.ndarray | None:
    """The leader's desired poles, shape (12,) complex, rad/s.

    None when ``[design]`` sets none: ``design_leader`` then takes the paper's poles for
    the ``leader_method``.
    """
    if design.leader_poles is None:
        return None
    return np.array([complex(*p) if isinstance(p, list) else complex(p)
                     for p in design.leader_poles])


def weights(design: schema.Design) -> tuple[np.ndarray, np.ndarray]:
    """The follower's LQR-PI weights Q, R as given (diagonal or matrix; the paper's when unset).

    Returns
    -------
    Q : ndarray, shape (27,) or (27, 27)
    R : ndarray, shape (4,) or (4, 4)

    """
    Q = PAPER_Q if design.Q is None else np.array(design.Q, dtype=float)
    R = PAPER_R if design.R is None else np.array(design.R, dtype=float)
    return Q, R


@dataclass
class DesignModels:
    """Design models of the vehicles of one scenario, linearised at most once each.

    Parameters
    ----------
    design : schema.Design
        The scenario's ``[design]``.
    plants : dict of str to Path
        Each vehicle's plant FMU.

    """

    design: schema.Design
    plants: dict[str, Path]
    _cache: dict[tuple[object, ...], LinearModel] = field(default_factory=dict, repr=False)

    def key(self, vehicle: schema.Vehicle, *, mass: float) -> tuple[object, ...]:
        """What the model of ``vehicle`` depends on (equal keys: equal models)."""
        if self.design.method == "paper":
            return ("paper", mass, self.design.g)
        start = self._start(vehicle, mass=mass)
        return ("from-plant", str(self.plants[vehicle.name]), tuple(sorted(start.items())),
                repr(vehicle.mapping()))

    def model(self, vehicle: schema.Vehicle, *, mass: float) -> LinearModel:
        """The 12-state model of ``vehicle`` with design mass ``mass`` (kg).

        Returns
        -------
        LinearModel
            A (12, 12), B (12, 4), C (3, 12) in the paper's state order.

        Raises
        ------
        ControlDesignError
            The plant FMU cannot be linearised (no Model Exchange interface, not at an
            equilibrium at hover, ...); names the vehicle and the file.

        """
        key = self.key(vehicle, mass=mass)
        if key not in self._cache:
            self._cache[key] = self._make(vehicle, mass=mass)
        return self._cache[key]

    def _start(self, vehicle: schema.Vehicle, *, mass: float) -> dict[str, float]:
        return {**vehicle.parameters, "m": mass, "g": self.design.g}

    def _make(self, vehicle: schema.Vehicle, *, mass: float) -> LinearModel:
        if self.design.method == "paper":
            return linear_model(mass=mass, g=self.design.g)
        from cosim_formation.control.from_plant import linear_model_from_plant  # scipy

        path = self.plants[vehicle.name]
        try:
            return linear_model_from_plant(path, start=self._start(vehicle, mass=mass),
                                           mapping=vehicle.mapping())
        except CosimError as exc:
            raise ControlDesignError(
                f"vehicle {vehicle.name!r}: method 'from-plant' cannot linearise its plant "
                f"{str(path)!r}: {exc}") from exc
