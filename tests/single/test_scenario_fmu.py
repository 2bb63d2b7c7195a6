"""Every shipped scenario as one FMU (``export-fmu``), FMI 2.0 and 3.0: fmpy's
``simulate_fmu`` flies it as our master flies the scenario, within 1e-9 on every recorded
signal at every step; the FMU passes fmpy's validation, and its C sources rebuild it with
fmpy's ``build_platform_binary`` into an FMU that flies the same.

The reference is our master flying the scenario (the compiled loop and the plant FMUs
through fmpy); the FMU is the loop's C and the blocks' cores with the plants' model code
compiled in, run by fmpy through plain FMI.
"""

from __future__ import annotations

import shutil
import zipfile
from pathlib import Path

import pytest
from single_support import BAND, FULL, SHIPPED, difference, fmpy_rows

NAMES = [p.stem for p in SHIPPED]
#: rebuilt from their sources by default (every one with COSIM_FMU_FULL=1): two plant
#: models in one FMU (FMI 3.0), and Table 1 (FMI 2.0)
REBUILT = [("paper-table1", 2), ("ssp-formation", 3)]


def test_every_shipped_scenario_is_here():
    assert {"paper-table1", "paper-table1-compensated", "paper-link-loss-relay",
            "paper-fig8-sine", "ssp-formation"} <= set(NAMES)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_fmpy_flies_the_scenario_fmu_as_our_master(name, version, scenario_fmus, records):
    loaded, fmu = scenario_fmus(name, version)
    record = records(name, loaded)
    diff = difference(fmpy_rows(fmu, loaded), record)
    print(f"{name} FMI {version}.0: {diff}")  # shown with -rP
    assert diff.compared == len(record.signals) >= 3 * len(loaded.scenario.vehicles)
    assert diff.error <= BAND, diff
    # not a flight at the origin: the leader moves
    assert abs(record.signals["leader.x"][-1] - record.signals["leader.x"][0]) > 0.01


def _rebuilt(fmu: Path, folder: Path) -> Path:
    """The FMU with its binaries removed and built again from sources/ by fmpy."""
    from fmpy.build import build_platform_binary

    unzipped = folder / "unzipped"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(unzipped)
    shutil.rmtree(unzipped / "binaries")
    build_platform_binary(unzipped.resolve(), build_dir=folder / "build")
    out = folder / f"rebuilt-{fmu.name}"
    with zipfile.ZipFile(out, "w") as zf:
        for path in sorted(unzipped.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(unzipped).as_posix())
    return out


@pytest.mark.parametrize(("name", "version"),
                         [(n, v) for n in NAMES for v in (2, 3)] if FULL else REBUILT)
def test_the_fmu_validates_and_its_sources_rebuild_it(name, version, scenario_fmus, records,
                                                      tmp_path):
    from fmpy.validation import validate_fmu

    loaded, fmu = scenario_fmus(name, version)
    assert validate_fmu(str(fmu)) == []
    (tmp_path / "build").mkdir()
    rebuilt = _rebuilt(fmu, tmp_path)
    assert validate_fmu(str(rebuilt)) == []
    diff = difference(fmpy_rows(rebuilt, loaded), records(name, loaded))
    assert diff.error <= BAND, diff


@pytest.mark.parametrize("version", [2, 3])
def test_the_fmu_says_what_it_fixed_and_what_it_exposes(version, scenario_fmus):
    import fmpy

    loaded, fmu = scenario_fmus("paper-table1", version)
    md = fmpy.read_model_description(str(fmu))
    sim = loaded.scenario.simulation
    assert float(md.defaultExperiment.stopTime) == sim.stop_time
    assert float(md.defaultExperiment.stepSize) == sim.step
    assert md.coSimulation is not None and md.modelExchange is None
    variables = {v.name: v for v in md.modelVariables}
    assert not [v for v in md.modelVariables if v.causality == "input"]
    # the structure is fixed and listed: the grid, the delays, the links
    for fixed in ("channel.leader__to__follower1__delay_states = 1.0",
                  "channel.follower2__to__follower1__delay_outputs = 2.0", "channel.h = 0.01",
                  "leader->follower1", "follower2->follower1"):
        assert fixed in md.description
    assert "channel.leader__to__follower1__delay_states" not in variables
    # what the scenario's values set, with those values as defaults
    assert float(variables["leader__plant.m"].start) == 2.0
    assert float(variables["follower1__mixer.mass"].start) == 0.64
    assert float(variables["follower1__plant.z0"].start) == 0.03
    assert variables["channel.seed"].type in ("Integer", "Int32")
    assert int(variables["channel.seed"].start) == loaded.scenario.simulation.seed
    assert float(variables["channel.leader__to__follower1__down_start[1]"].start) == \
        loaded.scenario.links[0].down[0].start
    assert float(variables["follower2__in.u1__1__value"].start) == 0.02
    assert any(n.startswith("leader__ctrl.K[") for n in variables)
    assert any(n.startswith("followers__ctrl.follower1__K_I[") for n in variables)
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    assert {"leader.x", "follower1.z", "follower2.pwm4", "follower1.age_states"} <= outputs


def test_a_signal_that_is_not_finite_fails_naming_it(scenario_fmus):
    from fmpy import simulate_fmu

    _, fmu = scenario_fmus("paper-table1", 2)
    messages: list[bytes] = []

    def logger(environment, instance, status, category, message):
        messages.append(message)

    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        simulate_fmu(str(fmu), stop_time=0.1, output_interval=0.01, logger=logger,
                     start_values={"leader__mixer.g": 1e308})  # finite, but m g is not
    text = b" ".join(messages).decode()
    assert "signal leader__mixer.pwm[1] is not finite at t = 0 s" in text, text
