"""Measurement noise: its generator, its block in both loops, its FMU, its scenario key.

The normal numbers are checked against their distribution (a Kolmogorov-Smirnov test
against scipy's normal CDF, and the sample moments within 5 standard errors); the block
against its closed form; the C core (the compiled loop's and the FMU's) against the Python
block bit for bit; the generator's streams against numpy's own seeding.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.stats

from block_driver import instance
from cosim_formation.blocks.noise import MeasurementNoise, generator, noise_spec, normal
from cosim_formation.errors import BlockParameterError, ScenarioError
from cosim_formation.export.block_fmu import build_block_fmu_of
from cosim_formation.master import Block, Diagram, Master, Port, Recorder
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.scenario.loader import scenario_from_data
from cosim_formation.scenario.run import fly_run

REPO = Path(__file__).resolve().parents[2]
TABLE1 = REPO / "scenarios" / "paper-table1.toml"
H = 0.01
POSITIONS = [0, 2, 4]


class Wave(Block):
    """A smooth state of 12 entries."""

    def __init__(self, name: str) -> None:
        super().__init__(name, outputs=[Port("x", (12,), None)])

    def output(self, t: float) -> None:
        self.y["x"][...] = np.sin(t + np.arange(12)) * 10.0 ** (np.arange(12) % 4 - 2)


def fly_block(make, *, engine: str, stop: float = 3.0, period: int = 1):
    block = make()
    block.period = period
    d = Diagram().add(Wave("w"), block).connect("w.x", f"{block.name}.x_in")
    master = Master(d, step=H, recorder=Recorder(["w.x", f"{block.name}.x_out",
                                                   f"{block.name}.y_out"]),
                    policy=ExecutionPolicy(engine=engine))
    result = master.run(stop)
    assert master.compiled == (engine == "compiled")
    return result, master


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float).view(np.int64)


def test_the_normal_numbers_have_the_normal_distribution():
    rng = generator(2026, 3)
    z = np.array([normal(*rng.random(2).tolist()) for _ in range(20000)])
    assert scipy.stats.kstest(z, "norm").pvalue > 1e-3
    se = 1.0 / np.sqrt(len(z))
    assert abs(z.mean()) < 5 * se and abs(z.var() - 1.0) < 5 * np.sqrt(2) * se


def test_streams_are_numpys_seeding_and_differ_by_vehicle_and_seed():
    words = np.array([5, 0, 2, 1], dtype=np.uint32)
    expected = np.random.default_rng(np.random.SeedSequence(words)).random(4)
    assert np.array_equal(generator(5, 2).random(4), expected)
    draws = {(seed, stream): generator(seed, stream).random(3).tobytes()
             for seed in (0, 5, 2**40 + 5) for stream in (0, 1, 2)}
    assert len(set(draws.values())) == len(draws)
    # none is the channel's generator of the same seed
    assert generator(5, 0).random(3).tobytes() != np.random.default_rng(5).random(3).tobytes()


@pytest.mark.parametrize("period", [1, 3])
def test_the_block_adds_bias_and_scaled_normal_numbers_in_both_loops(period):
    sigma, bias = [0.02, 0.5, 0.0], [0.1, 0.0, -0.3]

    def make():
        return MeasurementNoise("n", sigma=sigma, bias=bias, seed=2**40 + 7, stream=1)

    plain, _ = fly_block(make, engine="plain", period=period)
    compiled, master = fly_block(make, engine="compiled", period=period)
    assert np.array_equal(bits(plain.values), bits(compiled.values))  # the C core, bit for bit
    assert master.provenance.blocks["n"]["form"] == "core MeasurementNoise (noise_core.c)"
    assert master.provenance.blocks["n"]["seed"] == 2**40 + 7
    due = slice(None, None, period)  # the block runs every period steps, held between
    x_in, x_out, y_out = plain["w.x"][due], plain["n.x_out"][due], plain["n.y_out"][due]
    others = [e for e in range(12) if e not in POSITIONS]
    assert np.array_equal(x_out[:, others], x_in[:, others])
    assert np.array_equal(y_out, x_out[:, POSITIONS])
    z = (x_out[:, POSITIONS] - x_in[:, POSITIONS] - bias)[:, :2] / sigma[:2]
    rng = generator(2**40 + 7, 1)  # the closed form: one sample per base step, in turn
    samples = np.array([[normal(*rng.random(2).tolist()) for _ in range(3)]
                        for _ in range(len(plain))])
    np.testing.assert_allclose(z, samples[due][:, :2], rtol=1e-9, atol=1e-12)
    assert np.array_equal(x_out[:, 4], x_in[:, 4] - 0.3)  # no noise on z: the bias alone


def test_a_run_again_draws_the_same_numbers_and_state_is_restored():
    block = MeasurementNoise("n", sigma=[1.0, 1.0, 1.0], bias=[0, 0, 0], seed=4, stream=0)
    first, _ = fly_block(lambda: block, engine="plain", stop=0.5)
    again, _ = fly_block(lambda: block, engine="plain", stop=0.5)
    assert np.array_equal(first.values, again.values)
    state = block.get_state()
    block.update(0.0, H)
    block.set_state(state)
    assert block.get_state()[0] == state[0]


@pytest.mark.parametrize("version", [2, 3])
def test_the_noise_fmu_gives_the_block_bit_for_bit(tmp_path, version):
    block = MeasurementNoise("n", sigma=[0.3, 0.01, 2.0], bias=[1.0, -2.0, 0.5], seed=2**63 + 9,
                             stream=4)
    path = build_block_fmu_of(block, tmp_path / "Noise.fmu", step=H, fmi_version=version)
    expected, _ = fly_block(lambda: block, engine="plain", stop=0.5)
    x_in = expected["w.x"]
    names = [f"x_out[{e + 1}]" for e in range(12)] + [f"y_out[{i + 1}]" for i in range(3)]
    with instance(path) as fmu:  # the block's values are the FMU's defaults
        fmu.initialize()
        ins = [fmu.refs[f"x_in[{e + 1}]"] for e in range(12)]
        outs = [fmu.refs[n] for n in names]
        got = []
        for k in range(len(x_in)):
            if k:
                fmu.do_step((k - 1) * H, H)
            fmu.set_refs(ins, x_in[k].tolist())
            got.append(fmu.get_refs(outs))
        fmu.fmu.terminate()
    want = np.column_stack([expected["n.x_out"], expected["n.y_out"]])
    assert np.array_equal(bits(np.array(got)), bits(want))


def test_bad_values_are_refused_naming_them():
    with pytest.raises(BlockParameterError, match="sigma must be 3 finite numbers >= 0"):
        MeasurementNoise("n", sigma=[0.1, -0.1, 0.0], bias=[0, 0, 0], seed=0, stream=0)
    with pytest.raises(BlockParameterError, match="bias must be 3 finite numbers"):
        MeasurementNoise("n", sigma=[0, 0, 0], bias=[0, 0], seed=0, stream=0)
    with pytest.raises(BlockParameterError, match="seed -1 must be in"):
        MeasurementNoise("n", sigma=[0, 0, 0], bias=[0, 0, 0], seed=-1, stream=0)
    assert [v.name for v in noise_spec().integers] == ["seed", "seed_high", "seed_top",
                                                       "stream"]


# --- in a scenario --------------------------------------------------------------------
@pytest.fixture
def linear_fmu(plant_fmus):
    return plant_fmus["LinearHover"]


def table1(linear_fmu, **noise):
    data = tomllib.loads(TABLE1.read_text(encoding="utf-8"))
    data["simulation"]["stop_time"] = 4.0
    data["report"]["settle_time"] = 1.0
    if noise:
        data["noise"] = [{"vehicle": "follower1", **noise}]
    return data


def load(data, linear_fmu):
    return scenario_from_data(data, path=TABLE1, source="noise", fmu_dirs=[linear_fmu.parent])


def test_without_noise_the_diagram_and_the_columns_are_todays(linear_fmu):
    loaded = load(table1(linear_fmu), linear_fmu)
    flown = fly_run(loaded)
    assert not [b for b in flown.flight.blocks if b.endswith("__noise")]
    assert not [s for s in flown.record.signals if ".measured_" in s]
    assert flown.flight.diagram.check().sources  # wired as before: ctrl reads __out
    sources = {str(d): str(s) for d, s in flown.flight.diagram.check().sources.items()}
    assert sources["followers__ctrl.follower1__x"] == "follower1__out.x_out"


def test_noise_in_a_scenario_reaches_the_controller_and_the_channel(linear_fmu):
    data = table1(linear_fmu, sigma=[0.01, 0.0, 0.02], bias=[0.0, 0.005, 0.0])
    flown = fly_run(load(data, linear_fmu))
    assert flown.error is None
    sources = {str(d): str(s) for d, s in flown.flight.diagram.check().sources.items()}
    assert sources["followers__ctrl.follower1__x"] == "follower1__noise.x_out"
    assert sources["channel.follower1__states"] == "follower1__noise.x_out"
    assert sources["follower1__noise.x_in"] == "follower1__out.x_out"
    signals = flown.record.signals
    noise = signals["follower1.measured_x"] - signals["follower1.x"]
    assert 0.005 < noise.std() < 0.015
    np.testing.assert_allclose(signals["follower1.measured_y"] - signals["follower1.y"],
                               0.005, rtol=0, atol=1e-15)  # the bias, and no noise on y
    block = flown.provenance["blocks"]["follower1__noise"]
    assert block["path"] == "compiled" and block["seed"] == data["simulation"]["seed"]
    assert block["stream"] == 1  # the vehicle's index
    # the scenario's seed is the default; a seed of its own gives another draw
    own = fly_run(load(table1(linear_fmu, sigma=[0.01, 0.0, 0.02], seed=99), linear_fmu))
    assert own.provenance["blocks"]["follower1__noise"]["seed"] == 99
    assert not np.array_equal(own.record.signals["follower1.measured_x"],
                              signals["follower1.measured_x"])
    plain = fly_run(load(data, linear_fmu), policy=ExecutionPolicy(engine="plain"))
    for name, values in signals.items():  # the controllers' BLAS sums: last bits only
        np.testing.assert_allclose(plain.record.signals[name], values, rtol=1e-12,
                                   atol=1e-12, err_msg=name)


@pytest.mark.parametrize(("noise", "says"), [
    ([{"vehicle": "nobody", "sigma": [0.1, 0.1, 0.1]}], r"noise\[0\]\.vehicle: unknown"),
    ([{"vehicle": "leader", "sigma": [0.1, 0.1, 0.1]}] * 2, r"noise\[1\]\.vehicle: 'leader' "
                                                             "has noise twice"),
    ([{"vehicle": "leader", "sigma": [0.1, -0.1, 0.1]}],
     r"noise\[0\]\.sigma\[1\]: expected a value greater than or equal to 0, found -0\.1"),
    ([{"vehicle": "leader", "sigma": [0.1, 0.1]}], r"noise\[0\]\.sigma"),
    ([{"vehicle": "leader", "sigma": [0.1, 0.1, 0.1], "gain": 2}], r"noise\[0\]\.gain"),
])
def test_a_bad_noise_table_is_refused_by_key(linear_fmu, noise, says):
    data = table1(linear_fmu)
    data["noise"] = noise
    with pytest.raises(ScenarioError, match=says):
        load(data, linear_fmu)


def test_a_campaign_sweeps_the_noise_with_its_runs_seeds(linear_fmu, tmp_path):
    """Each run of a reseeding campaign has its own seed, so its own noise; and a campaign
    can set the noise's keys (here sigma) like any other."""
    from cosim_formation.scenario.formations import write_scenario
    from cosim_formation.sweep import load_campaign
    from cosim_formation.sweep.sampling import spec
    from cosim_formation.sweep.worker import execute_run

    data = table1(linear_fmu, sigma=[0.01, 0.01, 0.01])
    data["simulation"]["stop_time"] = 2.0
    data["vehicles"] = [{**v, "plant": str(linear_fmu)} for v in data["vehicles"]]
    base = write_scenario(data, tmp_path / "base.toml")
    campaign = tmp_path / "noise.toml"
    campaign.write_text('base = "base.toml"\nruns = 2\nseed = 5\n\n[[parameters]]\n'
                        'name = "sigma"\nkey = "noise[0].sigma[0]"\nkind = "grid"\n'
                        'values = [0.0, 0.02]\n', encoding="utf-8")
    loaded = load_campaign(campaign)
    runs = [spec(loaded, i) for i in range(loaded.campaign.total_runs)]
    assert [r.scenario["noise"][0]["sigma"][0] for r in runs] == [0.0, 0.0, 0.02, 0.02]
    seeds = {r.scenario_seed for r in runs}
    assert len(seeds) == 4
    results = [execute_run(r, base=base) for r in runs[2:]]
    assert all(r["status"] == "ok" for r in results), results
    metrics = [{k: v for k, v in r["metrics"].items() if k != "wall_time"} for r in results]
    assert metrics[0] != metrics[1]  # another seed, another noise
