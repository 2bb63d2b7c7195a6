"""The controllers as FMUs: the Modelica controllers, their parameters, their wiring.

The controllers' FMUs are models of ``QuadcopterFormation.Controllers`` (exported by
``cosim-formation build-fmus --package Controllers``): the leader's
``LeaderStateFeedback``; per follower ``FollowerFeedback`` (eq. 21 from the integrated
error) and ``TrackingErrorIntegrator`` (the integrator e_y; ``FollowerLQRPI`` is both in
one). They carry their gains as array parameters whose FMU variables are named ``K[i,j]``
(1-based, row i = u_i, column j = a state or an error in the plant interface's order),
``K_I[i,j]``, ``K_XF[i,j]`` and ``K_XL[i,j]``. These functions turn a design into those
start values (for an FMU block, an SSP parameter set or any FMI tool), and a controller
block into its FMU instances (:func:`leader_form`, :func:`followers_form`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cosim_formation.blocks.units import OUTPUT_NAMES, POSITION_INDEX, STATE_NAMES
from cosim_formation.control.follower import FollowerDesign
from cosim_formation.control.leader import LeaderDesign
from cosim_formation.errors import ExportError
from cosim_formation.loop.kernels import gain_names
from cosim_formation.master.forms import Element, FmuComponent, FmuForm, ModelicaModel

#: Model identifiers (and FMU file stems) of the controller blocks.
LEADER_CONTROLLER = "LeaderStateFeedback"
FOLLOWER_FEEDBACK = "FollowerFeedback"
INTEGRATOR = "TrackingErrorIntegrator"
#: the controller FMUs a package of a formation needs
CONTROLLER_MODELS = (LEADER_CONTROLLER, FOLLOWER_FEEDBACK, INTEGRATOR)
INPUTS = ("u1", "u2", "u3", "u4")


def matrix_parameters(name: str, matrix: np.ndarray, *, shape: tuple[int, int]
                      ) -> dict[str, float]:
    """``{"name[i,j]": matrix[i-1, j-1]}`` for a matrix of ``shape``.

    Raises
    ------
    ExportError
        When the matrix has another shape or a value that is not finite.

    """
    values = np.asarray(matrix, dtype=float)
    if values.shape != shape:
        raise ExportError(f"gain {name}: expected shape {shape}, got {values.shape}")
    if not np.all(np.isfinite(values)):
        raise ExportError(f"gain {name}: has values that are not finite")
    return named_gains(name, values)


def named_gains(name: str, gain: np.ndarray) -> dict[str, float]:
    """``{"name[i,j]": gain[i-1, j-1]}`` (1-based): a kernel's gains, an FMU's start values."""
    values = np.asarray(gain, dtype=float)
    return {n: float(values[i, j]) for i, row in enumerate(gain_names(name, values.shape))
            for j, n in enumerate(row)}


def leader_parameters(design: LeaderDesign) -> dict[str, float]:
    """Start values of ``LeaderStateFeedback`` for ``design``: the 4x12 gain ``K``."""
    return matrix_parameters("K", design.K, shape=(4, 12))


def follower_parameters(design: FollowerDesign) -> dict[str, float]:
    """Start values of ``FollowerLQRPI``: ``K_I`` (4x3), ``K_XF`` and ``K_XL`` (4x12)."""
    return {
        **matrix_parameters("K_I", design.K_I, shape=(4, 3)),
        **matrix_parameters("K_XF", design.K_XF, shape=(4, 12)),
        **matrix_parameters("K_XL", design.K_XL, shape=(4, 12)),
    }


def leader_form(name: str, design: LeaderDesign) -> FmuForm:
    """The leader's controller block ``name`` as one ``LeaderStateFeedback`` instance."""
    return FmuForm(
        components=(FmuComponent(name, ModelicaModel(LEADER_CONTROLLER),
                                 leader_parameters(design)),),
        inputs={"r": tuple(((name, f"r_{a}"),) for a in OUTPUT_NAMES),
                "x": tuple(((name, s),) for s in STATE_NAMES)},
        outputs={"U": tuple((name, u) for u in INPUTS)})


def followers_form(followers: Sequence[str], designs: Sequence[FollowerDesign]
                   ) -> FmuForm:
    """The followers' controller bank as a ``FollowerFeedback`` and an integrator each.

    Follower ``f``'s instances are ``{f}__ctrl`` and ``{f}__integrator``; the integrator's
    ``ey_*`` feed the feedback's, the separation ``d`` goes to both, the positions of the
    follower's state to the integrator.
    """
    components: list[FmuComponent] = []
    inputs: dict[str, tuple[tuple[Element, ...], ...]] = {}
    outputs: dict[str, tuple[Element, ...]] = {}
    wires: list[tuple[Element, Element]] = []
    for f, design in zip(followers, designs, strict=True):
        ctrl, integ = f"{f}__ctrl", f"{f}__integrator"
        components += [FmuComponent(ctrl, ModelicaModel(FOLLOWER_FEEDBACK),
                                    follower_parameters(design)),
                       FmuComponent(integ, ModelicaModel(INTEGRATOR))]
        inputs[f"{f}__x"] = tuple(
            ((ctrl, s), *(((integ, OUTPUT_NAMES[POSITION_INDEX.index(j)]),)
                          if j in POSITION_INDEX else ()))
            for j, s in enumerate(STATE_NAMES))
        inputs[f"{f}__xl"] = tuple(((ctrl, f"{s}_L"),) for s in STATE_NAMES)
        inputs[f"{f}__yl"] = tuple(((integ, f"yl_{a}"),) for a in OUTPUT_NAMES)
        inputs[f"{f}__d"] = tuple(((ctrl, f"d_{a}"), (integ, f"d_{a}")) for a in OUTPUT_NAMES)
        outputs[f"{f}__U"] = tuple((ctrl, u) for u in INPUTS)
        outputs[f"{f}__e_y"] = tuple((integ, f"ey_{a}") for a in OUTPUT_NAMES)
        wires += [((integ, f"ey_{a}"), (ctrl, f"ey_{a}")) for a in OUTPUT_NAMES]
    return FmuForm(components=tuple(components), inputs=inputs, outputs=outputs,
                   connections=tuple(wires))
