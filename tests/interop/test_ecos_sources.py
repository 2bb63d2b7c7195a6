"""ECOS flies the source FMUs alone and gives the Python blocks' outputs bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from ecos_support import run_ecos

from cosim_formation.blocks import (
    CommandStream,
    FormationGeometry,
    InputDisturbance,
    Ramp,
    Sine,
    Step,
    TimeFunction,
    Waypoints,
)
from cosim_formation.export.block_fmu import build_block_fmu_of as build_block_fmu

H = 0.01
STEPS = 300


def _expected(block, ports: dict[str, int], inputs: np.ndarray | None = None) -> np.ndarray:
    """The block's outputs at t_k = k H (with the inputs of row k), one row per k."""
    outputs = {p: np.zeros(n) for p, n in ports.items()}
    u = {"u_in": np.zeros(4)} if inputs is not None else {}
    block.bind(u, outputs)
    block.start(0.0)
    rows = []
    for k in range(STEPS + 1):
        if inputs is not None:
            u["u_in"][...] = inputs[k]
        block.output(k * H)
        rows.append(np.concatenate(list(outputs.values())))
    return np.array(rows)


def _fly(block, path: Path, names: list[str], inputs=None) -> np.ndarray:
    start = {f"b::{k}": v for k, v in block.core_form(step=H).parameters.items()}
    return run_ecos({"b": path}, parameters=start, inputs=inputs, step=H, n_steps=STEPS,
                    outputs=[f"b::{n}" for n in names])


def test_ecos_flies_the_command_stream_and_formation_fmus(tmp_path):
    axes = [TimeFunction((Step(0.4), Sine(0.2, 0.3, 0.1, 0.4, 1.0))),
            TimeFunction((Step(0.1), Ramp(0.01, 0.0, 2.0))),
            TimeFunction((Waypoints((0.5, 1.5, 2.5), (0.0, 1.0, -0.5)),))]
    stream = CommandStream("b", axes=axes)
    path = build_block_fmu(stream, tmp_path / "CommandStream.fmu", step=H)
    got = _fly(stream, path, [f"c[{i}]" for i in range(1, 7)])
    assert np.array_equal(got, _expected(CommandStream("b", axes=axes), {"c": 6}))

    schedule = [(0.0, {"f1": [-0.1, -0.15, -0.05], "f2": [-0.15, -0.1, -0.1]}),
                (1.0, {"f1": [-0.2, -0.3, -0.1]}), (2.0, {"f2": [0.3, 0.2, 0.2]})]
    formation = FormationGeometry("b", schedule=schedule)
    path = build_block_fmu(formation, tmp_path / "Formation.fmu", step=H, fmi_version=3)
    got = _fly(formation, path, [f"{f}[{e}]" for f in ("f1", "f2") for e in (1, 2, 3)])
    assert np.array_equal(got, _expected(FormationGeometry("b", schedule=schedule),
                                         {"f1": 3, "f2": 3}))


def test_ecos_gives_an_input_disturbance_its_inputs_between_steps(tmp_path):
    """ECOS passes values only between steps: after the step to t_k the FMU shows
    u_in set before that step (of t_k-1) plus d(t_k), the Python block's output at t_k
    for those inputs (at t0: the start values, zero)."""
    channels = [TimeFunction((Step(0.01, 0.5),)), TimeFunction(),
                TimeFunction((Step(0.02, 1.0, 0.7), Step(-0.5, 2.0))), TimeFunction()]
    disturbance = InputDisturbance("b", channels=channels)
    path = build_block_fmu(disturbance, tmp_path / "InputDisturbance.fmu", step=H)
    table = np.random.default_rng(5).normal(size=(STEPS + 1, 4))

    def inputs(t: float) -> dict[str, float]:
        return {f"b::u_in[{i + 1}]": table[round(t / H), i] for i in range(4)}

    got = _fly(disturbance, path, [f"u_out[{i}]" for i in range(1, 5)], inputs)
    seen = np.vstack([np.zeros(4), table[:-1]])  # what the FMU has at t_k
    expected = _expected(InputDisturbance("b", channels=channels), {"u_out": 4}, seen)
    assert np.array_equal(got, expected)
