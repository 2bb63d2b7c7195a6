"""The prediction core's configuration: mode, followers, variables; its values.

The core (``prediction_core.c``, beside this module) computes what
:class:`~cosim_formation.blocks.prediction.block.LeaderPrediction` computes:

- ``"velocity"``: the positions of the held state and of the held position moved by their
  ages times the state's velocities (the sums of
  :func:`cosim_formation.control.compensation.extrapolate`; bit for bit);
- ``"model"``: the leader's sampled closed loop run over the state's age from the held
  state and command stream, ``(M^N)[:12] [x, r, dr/dt]`` with ``M`` the one-step matrix of
  :class:`cosim_formation.control.compensation.LeaderPredictor` and ``N`` the age in
  whole steps of ``h``; ``M^N`` by numpy's ``matrix_power`` decomposition of ``N``.

The configuration fixes the mode and the followers served; the variables are the
block's ports (``{follower}__xl[e]``, ``{follower}__xl_age``, ``{follower}__yl[e]``,
``{follower}__yl_age``, ``{follower}__c[e]``; outputs ``{follower}__xl_hat[e]``,
``{follower}__yl_hat[e]``). The design values (``h``, ``Phi_cl``, ``Gamma_cl``) are
parameters. Direct feedthrough: each output depends on its follower's inputs only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from cosim_formation.blocks.units import (
    COMMAND_STREAM_UNITS,
    OUTPUT_UNITS,
    POSITION_INDEX,
    STATE_UNITS,
)
from cosim_formation.control.compensation import LeaderPredictor
from cosim_formation.errors import ExportError
from cosim_formation.native.core import CoreSpec, Variable

#: The core's C file, beside this module.
CORE = Path(__file__).with_name("prediction_core.c")
#: the modes the block computes (``"none"`` needs no block)
PREDICTING_MODES = ("velocity", "model")
#: Leader states, command entries (r; the stream carries [r, dr/dt]).
N_STATES, N_COMMAND = 12, 3
#: A follower's inputs, in the core's order: (port, size, units, the port of its age)
INPUTS = (("xl", N_STATES, STATE_UNITS, "xl_age"), ("yl", 3, OUTPUT_UNITS, "yl_age"),
          ("c", 2 * N_COMMAND, COMMAND_STREAM_UNITS, None))


@dataclass(frozen=True)
class PredictionLayout:
    """What a prediction core's configuration fixes.

    Parameters
    ----------
    mode : {"velocity", "model"}
        The compensation.
    followers : tuple of str
        The followers served, distinct, in the order of the block's ports.

    """

    mode: str
    followers: tuple[str, ...]

    def __post_init__(self) -> None:
        if self.mode not in PREDICTING_MODES:
            raise ExportError(f"prediction FMU: mode {self.mode!r}; allowed "
                              f"{PREDICTING_MODES}")
        if not self.followers or len(set(self.followers)) != len(self.followers):
            raise ExportError("prediction FMU: followers must be distinct and not empty, got "
                              f"{list(self.followers)}")
        for name in self.followers:
            if not isinstance(name, str) or not name or "[" in name or "]" in name:
                raise ExportError(f"prediction FMU: {name!r} is no valid vehicle name")

    @property
    def inputs(self) -> tuple[tuple[str, int, tuple[str, ...], str | None], ...]:
        """The input ports per follower: (port, size, units, port of its age)."""
        return INPUTS if self.mode == "model" else INPUTS[:2]


def _parameters(layout: PredictionLayout) -> list[Variable]:
    if layout.mode != "model":
        return []
    out = [Variable("h", "Real", 0, "parameter", 0.01, "s",
                    "step of the leader's sampled closed loop")]
    for i in range(N_STATES):
        for j in range(N_STATES):
            out.append(Variable(f"Phi_cl[{i + 1},{j + 1}]", "Real", len(out), "parameter",
                                1.0 if i == j else 0.0, None,
                                "closed-loop transition: X_{k+1} = Phi_cl X_k + Gamma_cl r_k"))
    for i in range(N_STATES):
        for j in range(N_COMMAND):
            out.append(Variable(f"Gamma_cl[{i + 1},{j + 1}]", "Real", len(out), "parameter",
                                0.0, None, "closed-loop command input"))
    return out


def _dependencies(layout: PredictionLayout, f: str) -> dict[str, tuple[str, ...]]:
    states = [f"{f}__xl[{e + 1}]" for e in range(N_STATES)]
    age = f"{f}__xl_age"
    deps: dict[str, tuple[str, ...]] = {}
    for e in range(N_STATES):
        name = f"{f}__xl_hat[{e + 1}]"
        if layout.mode == "model":
            deps[name] = (*states, age, *[f"{f}__c[{k + 1}]" for k in range(6)])
        elif e in POSITION_INDEX:
            deps[name] = (states[e], states[e + 1], age)
        else:
            deps[name] = (states[e],)
    for e, p in enumerate(POSITION_INDEX):
        name = f"{f}__yl_hat[{e + 1}]"
        deps[name] = deps[f"{f}__xl_hat[{p + 1}]"] if layout.mode == "model" else \
            (f"{f}__yl[{e + 1}]", states[p + 1], f"{f}__yl_age")
    return deps


def prediction_spec(layout: PredictionLayout) -> CoreSpec:
    """The prediction core's variables, dependencies and layout constants."""
    out = _parameters(layout)
    n_parameters = len(out)
    deps: dict[str, tuple[str, ...]] = {}
    for f in layout.followers:
        for port, size, units, age in layout.inputs:
            for e in range(size):
                out.append(Variable(f"{f}__{port}[{e + 1}]", "Real", len(out), "input",
                                    0.0, units[e] or None, f"the leader's data as {f} holds it"))
            if age is not None:
                out.append(Variable(f"{f}__{age}", "Real", len(out), "input", 0.0, "s",
                                    f"age of the leader's {port} held by {f}"))
    stride = (len(out) - n_parameters) // len(layout.followers)
    for f in layout.followers:
        for e in range(N_STATES):
            out.append(Variable(f"{f}__xl_hat[{e + 1}]", "Real", len(out), "output", None,
                                STATE_UNITS[e], f"{f}'s estimate of the leader's state"))
        for e in range(3):
            out.append(Variable(f"{f}__yl_hat[{e + 1}]", "Real", len(out), "output", None,
                                OUTPUT_UNITS[e], f"{f}'s estimate of the leader's position"))
        deps.update(_dependencies(layout, f))
    names = ", ".join(f'"{f}"' for f in layout.followers)
    config = (f"#define PR_MODEL {int(layout.mode == 'model')}\n"
              f"#define PR_N_FOLLOWERS {len(layout.followers)}\n"
              f"#define PR_VR_INPUT {n_parameters}\n#define PR_IN_STRIDE {stride}\n"
              f"static const char *const PR_FOLLOWER_NAMES[] = {{{names}}};\n")
    return CoreSpec(
        identifier=f"Prediction_{layout.mode}",
        description=f"Delay compensation ({layout.mode}): the leader's present state and "
                    f"position from the delayed samples of {len(layout.followers)} followers",
        variables=tuple(out), core=CORE, feedthrough=True, dependencies=deps,
        config=config, step_size="h" if layout.mode == "model" else None,
        fixed=("h",) if layout.mode == "model" else ())


def prediction_parameters(layout: PredictionLayout, *, step: float | None = None,
                          predictor: LeaderPredictor | None = None) -> dict[str, float]:
    """The parameter values that make the core the block of these design values.

    Parameters
    ----------
    layout : PredictionLayout
        The configuration.
    step : float, optional
        The step h, s; must equal the predictor's (default: the predictor's).
    predictor : LeaderPredictor, optional
        The leader's model (required for ``"model"``, ignored for ``"velocity"``).

    Returns
    -------
    dict of str to float
        ``{}`` for ``"velocity"``; ``h``, ``Phi_cl[i,j]``, ``Gamma_cl[i,j]`` for ``"model"``.

    Raises
    ------
    ExportError
        ``"model"`` without a predictor, a predictor of other sizes, a step that is not
        the predictor's.

    """
    if layout.mode != "model":
        return {}
    if predictor is None:
        raise ExportError("prediction FMU: mode 'model' needs predictor=LeaderPredictor")
    if (predictor.n, predictor.p) != (N_STATES, N_COMMAND):
        raise ExportError(f"prediction FMU: predictor has {predictor.n} states and "
                          f"{predictor.p} command entries; the FMU carries "
                          f"{N_STATES} and {N_COMMAND}")
    if step is not None and float(step) != predictor.h:
        raise ExportError(f"prediction FMU: step {step!r} s is not the predictor's "
                          f"{predictor.h!r} s")
    M, n, p = predictor.M, N_STATES, N_COMMAND
    values = {"h": predictor.h}
    for i in range(n):
        for j in range(n):
            values[f"Phi_cl[{i + 1},{j + 1}]"] = float(M[i, j])
        for j in range(p):
            values[f"Gamma_cl[{i + 1},{j + 1}]"] = float(M[i, n + j])
    return values
