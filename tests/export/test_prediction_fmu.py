"""The prediction FMU (FMI 2.0 and 3.0) driven by fmpy against the Python block.

The block :class:`~cosim_formation.blocks.prediction.LeaderPrediction` is flown by our
master on seeded random inputs (ages whole steps of h, some of them large); the FMU gets
the same inputs step by step at h, and its outputs after setting the inputs of t_k are
compared with the block's outputs at t_k:

- ``"velocity"``: bit for bit (the same sums, in the same order);
- ``"model"``: per sample, every entry within ``1e-12 * max(|rows| @ |z|)``, relative to
  the largest magnitude of the terms summed into the predicted state (``rows`` the first
  12 rows of ``M^N``, ``z = [x, r, rho]``). The reason: numpy multiplies the matrices with
  BLAS, whose kernels sum the products in another order and with fused multiply-adds, the
  FMU in index order; both follow numpy's ``matrix_power`` decomposition of the age, so
  they differ by rounding, which the repeated squaring carries at the scale of the largest
  entries (norm-wise: an entry that decays to ~0 over a long age keeps an absolute
  difference of that scale).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from block_driver import instance
from cosim_formation.blocks.prediction import (
    LeaderPrediction,
    PredictionLayout,
    prediction_parameters,
    prediction_spec,
)
from cosim_formation.control import design_leader, linear_model
from cosim_formation.control.compensation import LeaderPredictor
from cosim_formation.errors import ExportError
from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.master import Block, Diagram, Master, Port, Recorder
from cosim_formation.scenario.builder import PREDICTION, build
from cosim_formation.scenario.kinds import CHANNEL
from cosim_formation.scenario.loader import read_toml, scenario_from_data

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "paper-table1-compensated.toml"

FOLLOWERS = ("follower1", "follower2", "follower3")
STEPS = 40
#: relative to the largest magnitude of the terms summed (see the module docstring)
MODEL_TOLERANCE = 1e-12


@pytest.fixture
def prediction_fmus(prediction_fmu):
    """(mode, fmi_version) -> the session's FMU serving FOLLOWERS."""
    return lambda mode, version: prediction_fmu(
        PredictionLayout(mode=mode, followers=FOLLOWERS), version)


class Table(Block):
    """Writes row k of a table at t_k = k h."""

    def __init__(self, name: str, table: np.ndarray, h: float) -> None:
        super().__init__(name, outputs=[Port("y", table.shape[1:], None)])
        self.table, self.h = table, h

    def output(self, t: float) -> None:
        self.y["y"][...] = self.table[round(t / self.h)]


PORTS = {"xl": "states", "yl": "outputs", "xl_age": "states_age", "yl_age": "outputs_age",
         "c": "command"}


def from_prediction(block):
    """The layout and values of the core that is this block."""
    form = block.core_form(step=block.predictor.h if block.predictor else 0.01)
    return PredictionLayout(mode=block.mode, followers=block.followers), dict(form.parameters)


def input_names(layout, follower):
    """A follower's inputs in the core's reference order (its ports' variables)."""
    spec = prediction_spec(layout)
    return [v.name for v in spec.reals if v.causality == "input"
            and v.name.startswith(f"{follower}__")]


def output_names(follower):
    """A follower's outputs in reference order: xl_hat (12), yl_hat (3)."""
    return ([f"{follower}__xl_hat[{e + 1}]" for e in range(12)]
            + [f"{follower}__yl_hat[{e + 1}]" for e in range(3)])


def random_ages(rng, h, steps):
    """Whole steps of h: most below 400 steps, one in five up to 20000 steps."""
    short = rng.integers(0, 400, size=(steps + 1, 1))
    long = rng.integers(0, 20000, size=(steps + 1, 1))
    return np.where(rng.random((steps + 1, 1)) < 0.2, long, short) * h


def random_inputs(mode, h, rng, *, steps=STEPS):
    """Per follower and block port, a table (steps + 1, ...) of seeded random values."""
    out = {}
    for f in FOLLOWERS:
        out[f] = {"xl": rng.normal(size=(steps + 1, 12)) * rng.choice([1e-3, 1.0, 50.0]),
                  "yl": rng.normal(size=(steps + 1, 3)),
                  "xl_age": random_ages(rng, h, steps), "yl_age": random_ages(rng, h, steps)}
        if mode == "model":
            out[f]["c"] = rng.normal(size=(steps + 1, 6))
    return out


def fly_block(block, inputs, h, steps=STEPS):
    d = Diagram().add(block)
    for f, ports in inputs.items():
        for port, table in ports.items():
            d.add(Table(f"{f}_{port}", table.reshape(steps + 1, -1) if table.ndim > 1 and
                        port not in ("xl_age", "yl_age") else table[:, 0], h))
            d.connect(f"{f}_{port}.y", f"{block.name}.{f}__{port}")
    signals = [f"{block.name}.{f}__{p}" for f in inputs for p in ("xl_hat", "yl_hat")]
    result = Master(d, step=h, recorder=Recorder(signals)).run(steps * h)
    return {f: np.concatenate([np.asarray(result[f"{block.name}.{f}__xl_hat"]),
                               np.asarray(result[f"{block.name}.{f}__yl_hat"])], axis=1)
            for f in inputs}


def fly_fmu(path, layout, values, inputs, h, steps=STEPS):
    got = {f: np.empty((steps + 1, 15)) for f in layout.followers}
    with instance(path) as fmu:
        fmu.initialize(values=values)
        in_refs = [fmu.refs[n] for f in layout.followers for n in input_names(layout, f)]
        out_refs = [fmu.refs[n] for f in layout.followers for n in output_names(f)]
        for k in range(steps + 1):
            row = []
            for f in layout.followers:
                for port in ("xl", "xl_age", "yl", "yl_age", "c")[:4 + (layout.mode == "model")]:
                    row += np.atleast_1d(inputs[f][port][k]).tolist()
            if k > 0:
                fmu.do_step((k - 1) * h, h)
            fmu.set_refs(in_refs, row)  # block-port order is the FMU's input order
            flat = np.array(fmu.get_refs(out_refs)).reshape(len(layout.followers), 15)
            for i, f in enumerate(layout.followers):
                got[f][k] = flat[i]
        fmu.fmu.terminate()
    return got


@pytest.fixture(scope="module")
def leader():
    return design_leader(linear_model(mass=2.0))


def model_bound(predictor, inputs, f, h):
    """Per step, shape (steps + 1, 1): ``max(|rows(N)| @ |z|)``, the largest magnitude of
    the terms summed into one entry of the predicted state."""
    bounds = []
    for k in range(len(inputs[f]["xl"])):
        rows = predictor.rows(predictor.steps(float(inputs[f]["xl_age"][k, 0])))
        z = np.concatenate([inputs[f]["xl"][k], inputs[f]["c"][k]])
        bounds.append([(np.abs(rows) @ np.abs(z)).max()])
    return np.array(bounds)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("mode", ["velocity", "model"])
def test_prediction_fmu_gives_the_python_block(prediction_fmus, leader, mode, version):
    rng = np.random.default_rng(1900 + 10 * version + (mode == "model"))
    path = prediction_fmus(mode, version)
    for h in (0.01, 0.05):
        predictor = LeaderPredictor(leader, step=h)
        block = LeaderPrediction("pred", mode=mode, followers=FOLLOWERS, predictor=predictor)
        layout, values = from_prediction(block)
        inputs = random_inputs(mode, h, rng)
        expected = fly_block(block, inputs, h)
        got = fly_fmu(path, layout, values, inputs, h)
        for f in FOLLOWERS:
            if mode == "velocity":
                assert np.array_equal(got[f].view(np.int64), expected[f].view(np.int64)), f
            else:
                bound = MODEL_TOLERANCE * model_bound(predictor, inputs, f, h)
                error = np.abs(got[f] - expected[f])
                assert (error <= bound).all(), (f, h, (error / bound).max())
        # the prediction moves the samples: the comparison can fail
        assert max(np.abs(expected[f][:, :12] - inputs[f]["xl"]).max() for f in FOLLOWERS) > 1e-2


def scenario_record(plant_fmus, mode, seconds):
    """paper-table1-compensated.toml (with ``mode``) flown by our master for ``seconds``:
    the prediction block, the channel's outputs it reads and its outputs, per follower."""
    data = read_toml(SCENARIO)
    data["design"]["compensation"] = mode
    loaded = scenario_from_data(data, path=SCENARIO, source=SCENARIO.name,
                                fmu_dirs=[next(iter(plant_fmus.values())).parent])
    flight = build(loaded)
    block = flight.blocks[PREDICTION.format(mode=mode)]
    leader = loaded.scenario.leader.name
    ports = {f: {port: f"{CHANNEL}.{f}__{leader}__{stream}" for port, stream in PORTS.items()
                 if port != "c" or mode == "model"} for f in block.followers}
    names = [n for f in ports.values() for n in f.values()]
    names += [f"{block.name}.{f}__{p}" for f in block.followers for p in ("xl_hat", "yl_hat")]
    h = loaded.scenario.simulation.step
    result = Master(flight.diagram, step=h, recorder=Recorder(names)).run(seconds)
    inputs = {f: {port: np.asarray(result[name]).reshape(len(result[name]), -1)
                  for port, name in ports[f].items()} for f in block.followers}
    expected = {f: np.concatenate([np.asarray(result[f"{block.name}.{f}__xl_hat"]),
                                   np.asarray(result[f"{block.name}.{f}__yl_hat"])], axis=1)
                for f in block.followers}
    return block, leader, h, inputs, expected


@pytest.mark.parametrize("mode", ["velocity", "model"])
def test_prediction_fmu_flies_the_shipped_compensated_scenario(plant_fmus, tmp_path, mode):
    """The scenario's values as the FMU's start values (nothing set), both FMI versions."""
    block, _, h, inputs, expected = scenario_record(plant_fmus, mode, 3.0)
    layout, values = from_prediction(block)
    steps = len(expected[layout.followers[0]]) - 1
    assert min(inputs[f]["xl_age"].max() for f in layout.followers) >= 1.0 - 1e-9
    for version in (2, 3):
        path = build_block_fmu(prediction_spec(layout), tmp_path / f"scenario{version}.fmu",
                               fmi_version=version, start=values)
        got = fly_fmu(path, layout, {}, inputs, h, steps=steps)
        for f in layout.followers:
            if mode == "velocity":
                assert np.array_equal(got[f].view(np.int64), expected[f].view(np.int64)), f
            else:
                bound = MODEL_TOLERANCE * model_bound(block.predictor, inputs, f, h)
                assert (np.abs(got[f] - expected[f]) <= bound).all(), f


def logged(capsys) -> str:
    """What the FMU logged through fmpy since the last call (fmpy prints it)."""
    captured = capsys.readouterr()
    return captured.out + captured.err


def test_bad_layouts_and_parameters_are_refused_by_key(leader, tmp_path):
    with pytest.raises(ExportError, match="mode 'delay'"):
        PredictionLayout(mode="delay", followers=("f1",))
    with pytest.raises(ExportError, match="distinct"):
        PredictionLayout(mode="velocity", followers=("f1", "f1"))
    with pytest.raises(ExportError, match="distinct"):
        PredictionLayout(mode="velocity", followers=())
    model = PredictionLayout(mode="model", followers=("f1",))
    with pytest.raises(ExportError, match="needs predictor"):
        prediction_parameters(model)
    with pytest.raises(ExportError, match=r"step 0\.02"):
        prediction_parameters(model, step=0.02, predictor=LeaderPredictor(leader, step=0.01))
    assert prediction_parameters(PredictionLayout("velocity", ("f1",))) == {}
    with pytest.raises(ExportError, match=r"no parameter or input named \['Phi'\]"):
        build_block_fmu(prediction_spec(model), tmp_path / "x.fmu", start={"Phi": 1.0})
    with pytest.raises(ExportError, match="fmi_version must be 2 or 3, got 4"):
        build_block_fmu(prediction_spec(model), tmp_path / "x.fmu", fmi_version=4)
    assert not (tmp_path / "x.fmu").exists()


@pytest.mark.parametrize("version", [2, 3])
def test_the_fmu_refuses_bad_parameters_and_ages_with_a_message(prediction_fmus, leader,
                                                                 capsys, version):
    path = prediction_fmus("model", version)
    layout = PredictionLayout(mode="model", followers=FOLLOWERS)
    values = prediction_parameters(layout, predictor=LeaderPredictor(leader, step=0.01))
    for key, bad in (("h", 0.0), ("h", float("nan")), ("Phi_cl[3,4]", float("inf"))):
        with instance(path) as fmu, pytest.raises(Exception, match="ExitInitializationMode"):
            fmu.initialize(values={**values, key: bad})
        assert f"parameter {key} must be" in logged(capsys)
    with instance(path) as fmu:
        fmu.initialize(values=values)
        age = fmu.refs["follower2__xl_age"]
        out = fmu.refs["follower2__xl_hat[1]"]
        fmu.set_refs([age], [0.015])
        with pytest.raises(Exception, match="Get"):
            fmu.get_refs([out])
        assert "follower2: the age 0.015" in logged(capsys)
        fmu.set_refs([age], [0.03])  # whole steps again: the FMU goes on
        fmu.get_refs([out])
        with pytest.raises(Exception, match="Set"):
            fmu.set({"h": 0.02})  # fixed after initialization
        assert "parameter h is fixed after initialization" in logged(capsys)


@pytest.mark.parametrize("mode", ["velocity", "model"])
def test_outputs_depend_directly_on_their_followers_inputs(prediction_fmus, mode):
    import fmpy

    layout = PredictionLayout(mode=mode, followers=FOLLOWERS)
    for version in (2, 3):
        md = fmpy.read_model_description(str(prediction_fmus(mode, version)))
        assert len(md.outputs) == 15 * len(FOLLOWERS)
        for unknown in md.outputs:
            follower = unknown.variable.name.split("__")[0]
            deps = {v.name for v in unknown.dependencies}
            assert deps and deps <= set(input_names(layout, follower)), unknown.variable.name
            if mode == "model":
                assert f"{follower}__c[6]" in deps
