"""The delay-compensation prediction block as an FMI 2.0 or 3.0 Co-Simulation FMU.

A hand-written C model core (``c/prediction_core.c``) behind the discrete blocks' FMI
interfaces (:mod:`cosim_formation.export.block_fmu`), computing what
:class:`cosim_formation.blocks.prediction.LeaderPrediction` computes:

- ``"velocity"``: the positions of the held state and of the held position moved by their
  ages times the state's velocities (the sums of
  :func:`cosim_formation.control.compensation.extrapolate`; bit for bit);
- ``"model"``: the leader's sampled closed loop run over the state's age from the held
  state and command stream, ``(M^N)[:12] [x, r, dr/dt]`` with ``M`` the one-step matrix of
  :class:`cosim_formation.control.compensation.LeaderPredictor` and ``N`` the age in
  whole steps of ``h``; ``M^N`` by numpy's ``matrix_power`` decomposition of ``N``.

The build fixes the mode, the followers served and the leader's name (the inputs are named
as the channel FMU's outputs: ``{follower}__{leader}__states[e]``, ...). The design values
(``h``, ``Phi_cl``, ``Gamma_cl``) are parameters, so one FMU serves every scenario with the
same followers. Direct feedthrough: each output depends on its follower's inputs only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path

from cosim_formation.blocks.command import COMMAND_STREAM_UNITS
from cosim_formation.blocks.prediction import PREDICTING_MODES, LeaderPrediction
from cosim_formation.blocks.units import OUTPUT_UNITS, POSITION_INDEX, STATE_UNITS
from cosim_formation.control.compensation import LeaderPredictor
from cosim_formation.errors import ExportError
from cosim_formation.export.block_fmu import BlockSpec, Variable, build_block_fmu, with_starts

#: The model core's C file.
CORE_FILES = ("prediction_core.c",)
#: Leader states, command entries (r; the stream carries [r, dr/dt]).
N_STATES, N_COMMAND = 12, 3
#: The streams of the channel a follower's prediction reads, with their sizes and units.
STREAMS = (("states", N_STATES, STATE_UNITS), ("outputs", 3, OUTPUT_UNITS),
           ("command", 2 * N_COMMAND, COMMAND_STREAM_UNITS))


@dataclass(frozen=True)
class PredictionLayout:
    """What a prediction FMU fixes when it is built.

    Parameters
    ----------
    mode : {"velocity", "model"}
        The compensation.
    followers : tuple of str
        The followers served, distinct, in the order of the block's ports.
    leader : str
        The leader's name (the channel's origin in the input names).

    """

    mode: str
    followers: tuple[str, ...]
    leader: str = "leader"

    def __post_init__(self) -> None:
        if self.mode not in PREDICTING_MODES:
            raise ExportError(f"prediction FMU: mode {self.mode!r}; allowed "
                              f"{PREDICTING_MODES}")
        names = (*self.followers, self.leader)
        if not self.followers or len(set(names)) != len(names):
            raise ExportError("prediction FMU: followers must be distinct, not empty and not "
                              f"the leader, got followers {list(self.followers)}, leader "
                              f"{self.leader!r}")
        for name in names:
            if not isinstance(name, str) or not name or "[" in name or "]" in name:
                raise ExportError(f"prediction FMU: {name!r} is no valid vehicle name")

    @property
    def streams(self) -> tuple[tuple[str, int, tuple[str, ...]], ...]:
        """The input streams per follower: (name, size, units)."""
        return STREAMS if self.mode == "model" else STREAMS[:2]

    def tap(self, follower: str) -> str:
        """The prefix of a follower's inputs: ``{follower}__{leader}``."""
        return f"{follower}__{self.leader}"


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


def prediction_spec(layout: PredictionLayout) -> BlockSpec:
    """The prediction FMU's variables, core, dependencies and layout constants."""
    out = _parameters(layout)
    n_parameters = len(out)
    deps: dict[str, tuple[str, ...]] = {}
    for f in layout.followers:
        tap = layout.tap(f)
        for stream, size, units in layout.streams:
            for e in range(size):
                out.append(Variable(f"{tap}__{stream}[{e + 1}]", "Real", len(out), "input",
                                    0.0, units[e] or None,
                                    f"the leader's {stream} as {f} holds it"))
            if stream != "command":
                out.append(Variable(f"{tap}__{stream}_age", "Real", len(out), "input", 0.0,
                                    "s", f"age of the leader's {stream} held by {f}"))
    stride = (len(out) - n_parameters) // len(layout.followers)
    for f in layout.followers:
        tap = layout.tap(f)
        states = [f"{tap}__states[{e + 1}]" for e in range(N_STATES)]
        age = f"{tap}__states_age"
        for e in range(N_STATES):
            out.append(Variable(f"{f}__xl_hat[{e + 1}]", "Real", len(out), "output", None,
                                STATE_UNITS[e], f"{f}'s estimate of the leader's state"))
            if layout.mode == "model":
                deps[f"{f}__xl_hat[{e + 1}]"] = (
                    *states, age, *[f"{tap}__command[{k + 1}]" for k in range(6)])
            elif e in POSITION_INDEX:
                deps[f"{f}__xl_hat[{e + 1}]"] = (states[e], states[e + 1], age)
            else:
                deps[f"{f}__xl_hat[{e + 1}]"] = (states[e],)
        for e in range(3):
            out.append(Variable(f"{f}__yl_hat[{e + 1}]", "Real", len(out), "output", None,
                                OUTPUT_UNITS[e], f"{f}'s estimate of the leader's position"))
            if layout.mode == "model":
                deps[f"{f}__yl_hat[{e + 1}]"] = deps[f"{f}__xl_hat[{POSITION_INDEX[e] + 1}]"]
            else:
                p = POSITION_INDEX[e]
                deps[f"{f}__yl_hat[{e + 1}]"] = (f"{tap}__outputs[{e + 1}]", states[p + 1],
                                                 f"{tap}__outputs_age")
    names = ", ".join(f'"{f}"' for f in layout.followers)
    config = (f"#define PR_MODEL {int(layout.mode == 'model')}\n"
              f"#define PR_N_FOLLOWERS {len(layout.followers)}\n"
              f"#define PR_VR_INPUT {n_parameters}\n#define PR_IN_STRIDE {stride}\n"
              f"static const char *const PR_FOLLOWER_NAMES[] = {{{names}}};\n")
    return BlockSpec(
        identifier=f"Prediction_{layout.mode}",
        description=f"Delay compensation ({layout.mode}): the leader's present state and "
                    f"position from the delayed samples of {len(layout.followers)} followers",
        variables=tuple(out), core_files=CORE_FILES, feedthrough=True,
        dependencies=deps, config=config, step_size="h" if layout.mode == "model" else None)


def prediction_parameters(layout: PredictionLayout, *, step: float | None = None,
                          predictor: LeaderPredictor | None = None) -> dict[str, float]:
    """The parameter values that make the FMU the block of these design values.

    Parameters
    ----------
    layout : PredictionLayout
        The FMU's layout.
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


def from_prediction(block: LeaderPrediction, *, leader: str
                    ) -> tuple[PredictionLayout, dict[str, float]]:
    """The layout and parameter values of the FMU that is this prediction block.

    Parameters
    ----------
    block : LeaderPrediction
        A block as a scenario builds it.
    leader : str
        The leader's name.

    Returns
    -------
    layout : PredictionLayout
    values : dict of str to float
        :func:`prediction_parameters` of the block's predictor.

    """
    layout = PredictionLayout(mode=block.mode, followers=block.followers, leader=leader)
    return layout, prediction_parameters(layout, predictor=block.predictor)


def build_prediction_fmu(layout: PredictionLayout, target: Path | str, *,
                         fmi_version: int = 2, start: Mapping[str, float] | None = None,
                         identifier: str | None = None) -> Path:
    """Build the prediction FMU of ``layout`` into ``target`` (a ``.fmu`` file).

    Parameters
    ----------
    layout : PredictionLayout
        Mode, followers, leader.
    target : Path or str
        The FMU to write; replaced only once the new one is whole and valid.
    fmi_version : {2, 3}
        FMI 2.0 or 3.0 Co-Simulation.
    start : mapping of str to float, optional
        Start values of parameters or inputs (e.g. :func:`prediction_parameters`).
    identifier : str, optional
        Model identifier (default ``Prediction_velocity`` / ``Prediction_model``).

    Returns
    -------
    Path
        ``target``.

    Raises
    ------
    ExportError
        A bad ``fmi_version``, an unknown name in ``start``, a compiler failure or an
        invalid FMU.

    """
    if not isinstance(layout, PredictionLayout):
        raise ExportError(f"prediction FMU: layout must be a PredictionLayout, got "
                          f"{type(layout).__name__}")
    spec = with_starts(prediction_spec(layout), start, what="prediction FMU")
    if identifier is not None:
        spec = replace(spec, identifier=identifier)
    return build_block_fmu(spec, Path(target), fmi_version=fmi_version)


def input_names(layout: PredictionLayout, follower: str) -> list[str]:
    """A follower's input names in reference order."""
    tap = layout.tap(follower)
    out: list[str] = []
    for stream, size, _ in layout.streams:
        out += [f"{tap}__{stream}[{e + 1}]" for e in range(size)]
        if stream != "command":
            out.append(f"{tap}__{stream}_age")
    return out


def output_names(follower: str) -> list[str]:
    """A follower's output names in reference order: xl_hat (12), yl_hat (3)."""
    return ([f"{follower}__xl_hat[{e + 1}]" for e in range(N_STATES)]
            + [f"{follower}__yl_hat[{e + 1}]" for e in range(3)])


__all__ = ["PredictionLayout", "build_prediction_fmu", "from_prediction", "input_names",
           "output_names", "prediction_parameters", "prediction_spec"]

