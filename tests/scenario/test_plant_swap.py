"""Swapping plant FMUs: HighFidelity followers, a pythonfmu plant, refused plants, designs."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from scenario_files import base_scenario

from cosim_formation import cli
from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.control.paper import PAPER_Q, PAPER_R
from cosim_formation.errors import ScenarioError
from cosim_formation.report import formation_error
from cosim_formation.scenario import load_scenario
from cosim_formation.scenario.builder import design
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.swap import parse_plant_options, with_design, with_plants

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
FOREIGN = Path(__file__).resolve().parent / "foreign" / "ForeignHover.py"
FOLLOWERS = ("follower1", "follower2")


@pytest.fixture(scope="session")
def foreign_fmu(tmp_path_factory) -> Path:
    """eq. (2) written as a pythonfmu slave, exported by pythonfmu in this test session."""
    pytest.importorskip("pythonfmu")
    out = tmp_path_factory.mktemp("foreign")
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(FOREIGN),
                    "-d", str(out)], check=True, capture_output=True)
    return out / "ForeignHover.fmu"


def edited_fmu(source: Path, target: Path, *replacements: tuple[str, str]) -> Path:
    """A copy of an FMU whose modelDescription.xml has each (old, new) replaced once."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                for old, new in replacements:
                    assert text.count(old) == 1, old
                    text = text.replace(old, new)
                data = text.encode("utf-8")
            zout.writestr(item, data)
    return target


def table1(plant_fmus):
    return load_scenario(SCENARIOS / "paper-table1.toml",
                         fmu_dirs=[plant_fmus["LinearHover"].parent])


# --- HighFidelity followers fly Table 1 ----------------------------------------------
def test_table1_with_high_fidelity_followers_keeps_the_formation(plant_fmus):
    """The full 100 s of Table 1 (about 1.2 s per run here).

    Tolerance: on HighFidelity (motor lag 0.02 s, drag 0.1 N.s/m, full rotation) each
    follower's formation error |p_F - p_L - d| stays within 2 cm of its error on the
    paper's LinearHover plant at every step (measured: 1.1 cm, after the switch at 30 s),
    its RMS after 20 s within 1 mm of LinearHover's (3.57 / 2.60 cm), and integral action
    brings it to the same final error within 0.1 mm (what is left is the leader's ramp
    over the data's age).
    """
    base = table1(plant_fmus)
    high = with_plants(base, dict.fromkeys(FOLLOWERS, plant_fmus["HighFidelity"]))
    assert {high.plants[f].name for f in FOLLOWERS} == {"HighFidelity.fmu"}
    ref, _, _, error_ref = fly(base)
    record, _, _, error = fly(high)
    assert error is None and error_ref is None
    assert len(record) == 10_001
    late = record.time >= 20.0 - 1e-9
    for f in FOLLOWERS:
        e, e_ref = formation_error(record, f), formation_error(ref, f)
        norm, norm_ref = np.linalg.norm(e, axis=1), np.linalg.norm(e_ref, axis=1)
        assert np.linalg.norm(e - e_ref, axis=1).max() < 0.02
        rms = np.sqrt(np.mean(norm[late] ** 2))
        rms_ref = np.sqrt(np.mean(norm_ref[late] ** 2))
        assert abs(rms - rms_ref) < 1e-3, (f, rms, rms_ref)
        np.testing.assert_allclose(e[-1], e_ref[-1], rtol=0, atol=1e-4)
        # the plants did differ: the followers' own positions moved apart
        plant = ("plant_x", "plant_y", "plant_z")
        assert np.abs(record.stack(f, plant) - ref.stack(f, plant)).max() > 1e-3


# --- a plant made by another exporter -------------------------------------------------
def test_a_pythonfmu_plant_flies_like_our_linear_hover(foreign_fmu, linear_fmu, write,
                                                       tmp_path):
    """pythonfmu's slave integrates eq. (2) exactly over a step, as our DOPRI5 FMU does
    to its tolerance (1e-10): the two runs agree to 1e-8 m."""
    scenario = write(base_scenario(linear_fmu, stop_time=3.0))
    out_ref, out = tmp_path / "ref", tmp_path / "foreign"
    assert cli.main(["run", str(scenario), "--out", str(out_ref), "--no-progress",
                     "--no-figures"]) == 0
    assert cli.main(["run", str(scenario), "--out", str(out), "--no-progress",
                     "--no-figures", "--plant", f"follower1={foreign_fmu}",
                     "--plant", f"follower2={foreign_fmu}"]) == 0
    ref = np.genfromtxt(out_ref / "timeseries.csv", delimiter=",", names=True)
    got = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    for f in FOLLOWERS:
        for signal in ("x", "y", "z", "vx", "vy", "vz", "theta", "phi", "psi"):
            np.testing.assert_allclose(got[f"{f}{signal}"], ref[f"{f}{signal}"], rtol=0,
                                       atol=1e-8, err_msg=f"{f}.{signal}")
    assert np.abs(got["follower1x"] - got["follower1x"][0]).max() > 0.02  # it did fly


def test_a_pythonfmu_plant_that_crashes_writes_its_rows_and_fails(foreign_fmu, tmp_path,
                                                                  capsys):
    """A null dereference at t = 5 s in do_step: in its host, the 5 s computed are kept."""
    out = tmp_path / "out.csv"
    code = cli.main(["fmu", "simulate", str(foreign_fmu), "--stop-time", "10", "--step",
                     "0.1", "--start", "crash_at=5", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 1
    assert "the FMU ForeignHover.fmu crashed in fmi2DoStep at t = 5 s: its host process " \
           "was killed by signal 11 (SIGSEGV" in err
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + 51 and lines[-1].startswith("5,")  # t = 0 .. 5 s


# --- refused plants -------------------------------------------------------------------
def run_refused(capsys, scenario: Path, out: Path, *options: str) -> str:
    status = cli.main(["run", str(scenario), "--out", str(out), "--no-progress",
                       "--no-figures", *options])
    assert status == 2
    assert not out.exists()  # nothing written
    return capsys.readouterr().err


def test_a_plant_lacking_an_input_is_refused_before_the_run(linear_fmu, write, tmp_path,
                                                             capsys):
    bad = edited_fmu(linear_fmu, tmp_path / "NoU3.fmu", ('name="u3"', 'name="u3_cmd"'))
    scenario = write(base_scenario(linear_fmu))
    err = run_refused(capsys, scenario, tmp_path / "out", "--plant", f"follower2={bad}")
    assert "vehicles[2].plant: vehicle 'follower2'" in err
    assert str(bad) in err
    assert "missing input 'u3'" in err
    assert "It offers inputs ['u1', 'u2', 'u3_cmd', 'u4'" in err
    assert "Traceback" not in err


def test_a_plant_with_outputs_in_other_units_is_refused(linear_fmu, write, tmp_path,
                                                        capsys):
    xml = zipfile.ZipFile(linear_fmu).read("modelDescription.xml").decode()
    x_block = xml[xml.index('<ScalarVariable name="x" '):]
    x_unit = x_block[:x_block.index("</ScalarVariable>")]
    cm = edited_fmu(linear_fmu, tmp_path / "Centimetres.fmu",
                    (x_unit, x_unit.replace('unit="m"', 'unit="cm"')))
    no_u3 = edited_fmu(linear_fmu, tmp_path / "NoU3.fmu", ('name="u3"', 'name="u3_cmd"'))
    scenario = write(base_scenario(linear_fmu))
    err = run_refused(capsys, scenario, tmp_path / "out", "--plant", f"follower1={cm}",
                      "--plant", f"follower2={no_u3}")
    assert "2 plants refused" in err  # every refused plant at once
    assert f"vehicle 'follower1': plant '{cm}'" in err
    assert "'x' has unit 'cm', expected 'm'" in err
    assert f"vehicle 'follower2': plant '{no_u3}'" in err


def test_a_plant_whose_outputs_may_depend_on_its_inputs_is_refused(foreign_fmu, linear_fmu,
                                                                   write, tmp_path, capsys):
    """FMI: an output without ``dependencies`` depends on every input (an algebraic loop)."""
    xml = zipfile.ZipFile(foreign_fmu).read("modelDescription.xml").decode()
    unknowns = xml[xml.index("<Outputs>"):xml.index("</Outputs>")]
    bad = edited_fmu(foreign_fmu, tmp_path / "Undeclared.fmu",
                     (unknowns, unknowns.replace(' dependencies=""', "")))
    err = run_refused(capsys, write(base_scenario(linear_fmu)), tmp_path / "out",
                      "--plant", f"leader={bad}")
    assert "vehicle 'leader'" in err and "must not depend directly on its inputs" in err
    assert "declare no dependencies" in err


def test_plant_options_name_known_vehicles_and_files(linear_fmu, write, tmp_path, capsys):
    scenario = write(base_scenario(linear_fmu))
    err = run_refused(capsys, scenario, tmp_path / "out", "--plant", "follower9=x.fmu")
    assert "no vehicle 'follower9'" in err and "'follower1'" in err
    err = run_refused(capsys, scenario, tmp_path / "out", "--plant",
                      f"follower1={tmp_path / 'none.fmu'}")
    assert "no FMU file" in err
    for option in (["follower1"], ["=a.fmu"], ["follower1=a.fmu", "follower1=b.fmu"]):
        with pytest.raises(ScenarioError, match="--plant"):
            parse_plant_options(option)


# --- designs from the plant FMUs ------------------------------------------------------
def test_from_plant_design_on_nonlinear_equals_the_paper_design(plant_fmus):
    base = table1(plant_fmus)
    nonlinear = with_plants(base, {v.name: plant_fmus["Nonlinear"]
                                   for v in base.scenario.vehicles})
    leader, followers = design(with_design(nonlinear, "from-plant"))
    # independent reference: the paper's eq. (2) designs
    ref_leader = design_leader(linear_model(mass=2.0))
    ref_follower = design_follower(linear_model(mass=0.64), ref_leader, Q=PAPER_Q, R=PAPER_R)
    np.testing.assert_allclose(leader.K, ref_leader.K, rtol=1e-6, atol=1e-9)
    for f in FOLLOWERS:
        np.testing.assert_allclose(followers[f].K, ref_follower.K, rtol=1e-6, atol=1e-9)


def test_from_plant_design_sees_the_high_fidelity_drag(plant_fmus):
    """On HighFidelity the design model has -c_drag/m on the velocities; the gains change,
    and the closed loop of the design model has the paper's leader poles."""
    base = table1(plant_fmus)
    high = with_design(with_plants(base, {v.name: plant_fmus["HighFidelity"]
                                          for v in base.scenario.vehicles}), "from-plant")
    leader, followers = design(high)
    paper_leader, _ = design(base)
    A = leader.model.A
    assert A[1, 1] == pytest.approx(-0.1 / 2.0, abs=1e-9)       # the leader's mass, 2 kg
    assert followers["follower1"].model.A[1, 1] == pytest.approx(-0.1 / 0.64, abs=1e-9)
    assert np.abs(leader.K - paper_leader.K).max() > 1e-3
    poles = np.linalg.eigvals(A - leader.model.B @ leader.K)
    for p in leader.desired_poles:  # each desired pole is a closed-loop pole
        assert np.abs(poles - p).min() < 1e-6, p
    assert followers["follower1"] is followers["follower2"]  # same plant: designed once


def test_from_plant_needs_model_exchange_or_a_savable_state(foreign_fmu, linear_fmu, write,
                                                            tmp_path, capsys):
    """pythonfmu's FMU is Co-Simulation only and cannot save its state."""
    scenario = write(base_scenario(linear_fmu))
    err = run_refused(capsys, scenario, tmp_path / "out", "--plant",
                      f"follower1={foreign_fmu}", "--design", "from-plant")
    assert "vehicle 'follower1'" in err and "from-plant" in err
    assert "cannot save its state (canGetAndSetFMUstate is false)" in err


def test_design_method_in_the_scenario_file(plant_fmus, write):
    data = base_scenario(plant_fmus["HighFidelity"])
    data["design"] = {"method": "from-plant"}
    leader, _ = design(load_scenario(write(data)))
    assert leader.model.A[1, 1] == pytest.approx(-0.1 / 2.0, abs=1e-9)
    data["design"] = {"method": "guess"}
    with pytest.raises(ScenarioError, match=r"design\.method"):
        load_scenario(write(data))


def test_plant_option_finds_a_file_name_in_the_fmu_folders(plant_fmus, write, tmp_path):
    fmu_dir = tmp_path / "fmus"
    fmu_dir.mkdir()
    shutil.copy(plant_fmus["HighFidelity"], fmu_dir / "HighFidelity.fmu")
    loaded = load_scenario(write(base_scenario(plant_fmus["LinearHover"])))
    swapped = with_plants(loaded, {"follower1": "HighFidelity.fmu"}, fmu_dirs=[fmu_dir])
    assert swapped.plants["follower1"] == (fmu_dir / "HighFidelity.fmu").resolve()
    assert swapped.scenario.vehicle("follower1").plant == str(swapped.plants["follower1"])
    assert swapped.plants["leader"] == loaded.plants["leader"]
