"""``cosim-formation export-fmu``: writes the FMU and says what it holds; what it cannot
carry it refuses by key with the reason (exit 2) before it builds anything, and an FMU is
written whole or not at all: a refused or failed export leaves the file that was there."""

from __future__ import annotations

import re
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from single_support import BAND, difference, fmpy_rows, master_record

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scenario"))
from scenario_files import base_scenario, to_toml

from cosim_formation.cli import main
from cosim_formation.master import Block, Port
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.kinds import BlockKind, registered

OLD = b"the FMU that was there"


def _write(tmp_path: Path, data: dict, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(to_toml(data))
    return path


def _export(scenario: Path, out: Path, plant_dir: Path, *extra: str) -> int:
    return main(["export-fmu", str(scenario), "--out", str(out), "--fmu-dir", str(plant_dir),
                 *extra])


def test_export_fmu_writes_the_scenario_with_its_tolerance(tmp_path, capsys, plant_fmus):
    """Integrator tolerances (which an SSP package refuses) are carried: the plants'."""
    plant = plant_fmus["Nonlinear"]
    data = base_scenario(plant, stop_time=1.0)
    data["simulation"]["record"] = ["leader.theta", "follower1.e_x"]
    scenario = _write(tmp_path, data)
    out = tmp_path / "out" / "s.fmu"
    assert _export(scenario, out, plant.parent, "--fmi-version", "3") == 0
    text = capsys.readouterr().out
    assert re.search(r"FMI 3\.0 Co-Simulation, .* \d+ parameters .* \d+ outputs", text)
    assert "default experiment to 1.0 s in steps of 0.01 s" in text
    loaded = load_scenario(scenario, fmu_dirs=[plant.parent])
    diff = difference(fmpy_rows(out, loaded), master_record(loaded))
    assert diff.error <= BAND, diff
    import fmpy

    variables = {v.name: v for v in fmpy.read_model_description(str(out)).modelVariables}
    # the outputs: what the scenario records, and every vehicle's position
    assert {n for n, v in variables.items() if v.causality == "output"} == {
        "leader.theta", "follower1.e_x",
        *(f"{v}.{a}" for v in ("leader", "follower1", "follower2") for a in "xyz")}
    assert diff.compared == 11
    assert float(variables["leader__plant.tolerance"].start) == 1e-10
    # nothing is left beside the FMU
    assert sorted(p.name for p in out.parent.iterdir()) == ["s.fmu"]


def _copy_with(fmu: Path, target: Path, change) -> Path:
    """A copy of an FMU whose modelDescription.xml is ``change(text)``."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = change(data.decode()).encode()
            dst.writestr(item, data)
    return target


@pytest.fixture()
def before(tmp_path):
    """An FMU file already there, which a refused export must leave as it was."""
    out = tmp_path / "out.fmu"
    out.write_bytes(OLD)
    return out


def _refused(capsys, out: Path) -> str:
    assert out.read_bytes() == OLD
    assert [p.name for p in out.parent.iterdir() if p.name.startswith(".out.fmu")] == []
    return capsys.readouterr().err


def test_what_the_fmu_cannot_carry_is_refused_by_key(tmp_path, capsys, plant_fmus, before):
    plant = plant_fmus["LinearHover"]
    data = base_scenario(plant, stop_time=1.0)
    data["simulation"]["algorithm"] = "gauss-seidel"
    data["vehicles"][2]["plant_map"] = {"variables": {"u1": {"name": "u1", "gain": 2.0}}}
    foreign = _copy_with(plant, tmp_path / "Foreign.fmu", lambda t: re.sub(
        r'generationTool="[^"]*"', 'generationTool="OtherTool 1.0"', t))
    exchange = _copy_with(plant, tmp_path / "Exchange.fmu", lambda t: re.sub(
        r"<CoSimulation.*?</CoSimulation>", "", t, flags=re.DOTALL))
    data["vehicles"][0]["plant"] = str(foreign)
    data["vehicles"][1]["plant"] = str(exchange)
    assert _export(_write(tmp_path, data), before, plant.parent) == 2
    err = _refused(capsys, before)
    assert "the single FMU cannot carry this scenario" in err
    assert "simulation.algorithm: 'gauss-seidel'" in err
    assert "vehicles[0].plant: Foreign.fmu (made by OtherTool 1.0)" in err
    assert "vehicles[1].plant: Exchange.fmu is a Model Exchange FMU" in err
    assert "vehicles[2].plant_map: its gains and offsets" in err


class _Echo(Block):
    """A Python block with no C form."""

    def __init__(self, name: str) -> None:
        super().__init__(name, outputs=[Port("y", (), "1")])

    def output(self, t: float) -> None:
        self.y["y"][...] = np.sin(t)


def test_a_block_without_a_c_form_is_refused_naming_it(tmp_path, capsys, plant_fmus, before):
    plant = plant_fmus["LinearHover"]
    scenario = _write(tmp_path, base_scenario(plant, stop_time=1.0))
    kind = BlockKind(name="echo", layout=9, build=lambda ctx, i, v: _Echo(f"{v.name}__echo"))
    with registered(kind):
        assert _export(scenario, before, plant.parent) == 2
    err = _refused(capsys, before)
    assert "block 'leader__echo' (_Echo) has no C form" in err


def test_a_failed_build_leaves_the_fmu_that_was_there(tmp_path, capsys, plant_fmus, before,
                                                      monkeypatch):
    plant = plant_fmus["LinearHover"]
    scenario = _write(tmp_path, base_scenario(plant, stop_time=1.0))
    monkeypatch.setenv("CC", "false")  # a compiler that fails
    assert _export(scenario, before, plant.parent) == 2
    assert "the C compiler failed" in _refused(capsys, before)


def test_export_replaces_its_own_fmu_and_refuses_another_file(tmp_path, capsys, plant_fmus,
                                                              before):
    """Every command that writes refuses to replace what another wrote (--force)."""
    plant = plant_fmus["LinearHover"]
    scenario = _write(tmp_path, base_scenario(plant, stop_time=1.0))
    assert _export(scenario, before, plant.parent) == 2
    err = _refused(capsys, before)
    assert f"{before}: already holds" in err and "--force" in err
    assert _export(scenario, before, plant.parent, "--force") == 0
    assert zipfile.is_zipfile(before)
    assert _export(scenario, before, plant.parent) == 0  # the same export again: its own
    other = _write(tmp_path, base_scenario(plant, stop_time=2.0), "other.toml")
    assert _export(other, before, plant.parent) == 2
    assert "already holds a zip file" in capsys.readouterr().err
