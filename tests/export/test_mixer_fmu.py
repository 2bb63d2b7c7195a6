"""The motor mixer FMU (FMI 2.0 and 3.0) driven by fmpy gives the Python mixer bit for bit.

Seeded random inputs and masses, and the shipped scenario's vehicles: the FMU's outputs
after setting the inputs of t_k equal :class:`~cosim_formation.blocks.mixer.MotorMixer`'s
outputs at t_k (the same sums in the same order), in the plain and the compiled loop.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from block_driver import instance
from cosim_formation.blocks.mixer import MotorMixer, mix, mixer_parameters, mixer_spec
from cosim_formation.errors import BlockParameterError, ExportError
from cosim_formation.export.block_fmu import build_block_fmu
from cosim_formation.master import Block, Diagram, Master, Port, Recorder
from cosim_formation.policy import ExecutionPolicy
from cosim_formation.scenario.loader import read_toml

REPO = Path(__file__).resolve().parents[2]
SCENARIO = REPO / "scenarios" / "paper-table1-compensated.toml"
H = 0.01
STEPS = 50
INPUTS = [f"U[{e + 1}]" for e in range(4)]
OUTPUTS = [f"pwm[{e + 1}]" for e in range(4)]


@pytest.fixture
def mixer_fmus(mixer_fmu) -> dict[int, Path]:
    return {v: mixer_fmu(v) for v in (2, 3)}


class Table(Block):
    def __init__(self, name: str, table: np.ndarray) -> None:
        super().__init__(name, outputs=[Port("y", (4,), None)])
        self.table = table

    def output(self, t: float) -> None:
        self.y["y"][...] = self.table[round(t / H)]


def fly_mixers(masses, g, tables, *, engine="compiled"):
    """Our master flies one mixer per mass."""
    d = Diagram()
    for i, (mass, table) in enumerate(zip(masses, tables, strict=True)):
        d.add(Table(f"u{i}", table), MotorMixer(f"m{i}", mass=mass, g=g))
        d.connect(f"u{i}.y", f"m{i}.U")
    names = [f"m{i}.pwm" for i in range(len(masses))]
    master = Master(d, step=H, recorder=Recorder(names),
                    policy=ExecutionPolicy(engine=engine))
    result = master.run(STEPS * H)
    assert master.compiled == (engine == "compiled")
    return [np.asarray(result[n]) for n in names]


def fly_fmu(path, values, table):
    got = np.empty((len(table), 4))
    with instance(path) as fmu:
        fmu.initialize(values=values)
        ins, outs = [fmu.refs[n] for n in INPUTS], [fmu.refs[n] for n in OUTPUTS]
        for k, row in enumerate(table):
            if k > 0:
                fmu.do_step((k - 1) * H, H)
            fmu.set_refs(ins, row.tolist())
            got[k] = fmu.get_refs(outs)
        fmu.fmu.terminate()
    return got


def bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=float).view(np.int64)


@pytest.mark.parametrize("version", [2, 3])
def test_mixer_fmu_gives_the_python_mixer_bit_for_bit(mixer_fmus, version):
    rng = np.random.default_rng(2200 + version)
    masses = rng.uniform(0.05, 20.0, size=4).tolist()
    g = float(rng.uniform(1.0, 25.0))
    tables = [rng.normal(size=(STEPS + 1, 4)) * rng.choice([1e-6, 1.0, 1e3], size=4)
              for _ in masses]
    tables[0][3] = [-masses[0] * g, 0.0, -0.0, 0.0]  # sums that cancel
    expected = fly_mixers(masses, g, tables)
    plain = fly_mixers(masses, g, tables, engine="plain")
    for a, b in zip(plain, expected, strict=True):  # the C core: the Python's bits
        assert np.array_equal(bits(a), bits(b))
    for mass, table, want in zip(masses, tables, expected, strict=True):
        got = fly_fmu(mixer_fmus[version], mixer_parameters(mass, g=g), table)
        assert np.array_equal(bits(got), bits(want))
        # eq. (22) itself, to rounding: the comparison can fail
        np.testing.assert_allclose(got, mix(table, mass=mass, g=g), rtol=1e-12, atol=1e-9)


def test_mixer_fmu_with_the_shipped_scenario_vehicles(mixer_fmus, tmp_path):
    data = read_toml(SCENARIO)
    g = float(data.get("design", {}).get("g", 9.81))
    rng = np.random.default_rng(22)
    path = build_block_fmu(mixer_spec(), tmp_path / "leader.fmu", fmi_version=3,
                           start=mixer_parameters(data["vehicles"][0]["mass"], g=g))
    for i, vehicle in enumerate(data["vehicles"]):
        table = rng.normal(size=(STEPS + 1, 4))
        want = fly_mixers([vehicle["mass"]], g, [table])[0]
        for version, fmu in mixer_fmus.items():
            got = fly_fmu(fmu, mixer_parameters(vehicle["mass"], g=g), table)
            assert np.array_equal(bits(got), bits(want)), (vehicle["name"], version)
        if i == 0:  # the leader's values as start values: nothing set
            assert np.array_equal(bits(fly_fmu(path, {}, table)), bits(want))


def test_mixer_parameters_and_builds_refuse_bad_values_by_key(tmp_path):
    class Vehicle:
        mass = 0.64

    assert mixer_parameters(Vehicle(), g=9.81) == {"mass": 0.64, "g": 9.81}
    assert mixer_parameters({"name": "v", "mass": 2}, g=1.5) == {"mass": 2.0, "g": 1.5}
    with pytest.raises(BlockParameterError, match="mass must be > 0"):
        mixer_parameters(0.0, g=9.81)
    with pytest.raises(BlockParameterError, match="g must be a number"):
        mixer_parameters(1.0, g="x")
    with pytest.raises(BlockParameterError, match="mass must be > 0"):
        MotorMixer("m", mass=-1.0, g=9.81)
    with pytest.raises(ExportError, match=r"no parameter or input named \['m'\]"):
        build_block_fmu(mixer_spec(), tmp_path / "m.fmu", start={"m": 1.0})
    with pytest.raises(ExportError, match="fmi_version must be 2 or 3, got '3'"):
        build_block_fmu(mixer_spec(), tmp_path / "m.fmu", fmi_version="3")  # type: ignore[arg-type]
    assert not (tmp_path / "m.fmu").exists()


@pytest.mark.parametrize("version", [2, 3])
def test_the_fmu_refuses_bad_parameters_with_a_message(mixer_fmus, capsys, version):
    for key, bad in (("mass", -1.0), ("g", 0.0), ("mass", float("inf"))):
        values = {"mass": 1.0, "g": 9.81, key: bad}
        with instance(mixer_fmus[version]) as fmu, \
                pytest.raises(Exception, match="ExitInitializationMode"):
            fmu.initialize(values=values)
        captured = capsys.readouterr()
        assert f"parameter {key} must be > 0" in captured.out + captured.err


def test_model_description_declares_direct_feedthrough(mixer_fmus):
    import fmpy

    for version, path in mixer_fmus.items():
        md = fmpy.read_model_description(str(path))
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        assert inputs == set(INPUTS)
        assert len(md.outputs) == 4
        for unknown in md.outputs:
            assert {v.name for v in unknown.dependencies} == inputs, version


@pytest.mark.parametrize("version", [2, 3])
def test_reset_gives_a_fresh_instance(mixer_fmus, version):
    """After reset the FMU takes new parameters and gives the outputs of a new instance."""
    table = np.random.default_rng(7).normal(size=(5, 4))
    fresh = fly_fmu(mixer_fmus[version], {"mass": 3.0, "g": 1.62}, table)
    with instance(mixer_fmus[version]) as fmu:
        fmu.initialize(values={"mass": 0.5, "g": 9.81})
        fmu.set({"U[1]": 4.0})
        fmu.do_step(0.0, H)
        fmu.fmu.terminate()
        fmu.fmu.reset()
        fmu.initialize(values={"mass": 3.0, "g": 1.62})
        ins, outs = [fmu.refs[n] for n in INPUTS], [fmu.refs[n] for n in OUTPUTS]
        for k, row in enumerate(table):
            if k > 0:
                fmu.do_step((k - 1) * H, H)
            fmu.set_refs(ins, row.tolist())
            assert fmu.get_refs(outs) == fresh[k].tolist()
