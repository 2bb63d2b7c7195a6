"""What the fmu command promises: exit codes, one-line messages, the log off stdout,
a bounded validate, the default experiment and --start-time (against fmpy)."""

import time
import zipfile

import fmpy
import numpy as np
import pytest

from cosim_formation import cli


def _xml_only(tmp_path, name, xml):
    path = tmp_path / f"{name}.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
    return path


FMI1 = """<?xml version="1.0"?>
<fmiModelDescription fmiVersion="1.0" modelName="Old" modelIdentifier="old" guid="{1}"
  numberOfContinuousStates="0" numberOfEventIndicators="0"><ModelVariables/>
</fmiModelDescription>"""
SE_ONLY = """<?xml version="1.0"?>
<fmiModelDescription fmiVersion="3.0" modelName="Sched" instantiationToken="{1}">
  <ScheduledExecution modelIdentifier="sched"/>
  <ModelVariables><Float64 name="time" valueReference="0" causality="independent"/></ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"""


def _one_error_line(capsys):
    """The error: one line after the FMU's own log lines (which start with [instance]).

    The notice that the plain loop runs is said once per process, so it comes or not with
    the order the tests run in; it is not part of the error.
    """
    err = [line for line in capsys.readouterr().err.strip().splitlines()
           if not line.startswith(("[", "cosim-formation: the plain loop runs"))]
    assert len(err) == 1, err
    return err[0]


@pytest.mark.parametrize("action", ["info", "simulate", "validate"])
def test_an_fmu_of_no_supported_kind_exits_2_saying_what_it_is(tmp_path, capsys, action):
    old = _xml_only(tmp_path, "Old", FMI1)
    assert cli.main(["fmu", action, str(old)]) == 2
    assert "Old.fmu: FMI 1.0 is not supported" in _one_error_line(capsys)
    sched = _xml_only(tmp_path, "Sched", SE_ONLY)
    assert cli.main(["fmu", action, str(sched)]) == 2
    assert "Sched.fmu: ScheduledExecution only" in _one_error_line(capsys)


def test_a_foreign_binary_or_a_wrong_guid_exits_2_with_one_line(c_fmus, tmp_path, capsys):
    assert cli.main(["fmu", "simulate", str(c_fmus["Win2"])]) == 2
    line = _one_error_line(capsys)
    assert "Win2.fmu: no binary for linux64" in line and "it has win64" in line
    wrong = tmp_path / "Wrong.fmu"
    with zipfile.ZipFile(c_fmus["Types2"]) as src, zipfile.ZipFile(wrong, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "modelDescription.xml":
                data = data.replace(b"{types2-0000}", b"{not-the-guid}")
            dst.writestr(item, data)
    assert cli.main(["fmu", "simulate", str(wrong)]) == 2
    line = _one_error_line(capsys)
    assert "Wrong.fmu" in line and "fmi2Instantiate failed" in line
    assert "wrong GUID" in line                     # the FMU's own last log message
    assert ".result" not in line and "None" not in line


def test_a_run_failing_part_way_exits_1_naming_file_function_and_time(mock_fmus, capsys):
    rc = cli.main(["fmu", "simulate", str(mock_fmus[2]), "--start", "fail_time=0.35",
                   "--stop-time", "1", "--step", "0.05"])
    assert rc == 1
    line = _one_error_line(capsys)
    assert "Mock2.fmu" in line and "fmi2DoStep returned status 3 (error)" in line
    assert "t = 0.35 s" in line and ".result" not in line


def test_the_fmus_log_goes_to_stderr_or_a_file_never_stdout(c_fmus, tmp_path, capsys):
    args = ["fmu", "simulate", str(c_fmus["Types2"]), "--start", "stop_at=0.25"]
    assert cli.main(args) == 0
    out, err = capsys.readouterr()
    assert out.splitlines()[0].startswith("time,x,") and "stop_at reached" not in out
    assert len(out.splitlines()) == 4 and "[Types2] discard: stop_at reached" in err
    assert cli.main([*args, "--log-level", "off"]) == 0
    assert "stop_at reached" not in capsys.readouterr().err
    log = tmp_path / "fmu.log"
    assert cli.main([*args, "--log-file", str(log)]) == 0
    assert "stop_at reached" not in capsys.readouterr().err
    assert "stop_at reached" in log.read_text()


def test_validate_of_a_1e8_s_experiment_is_bounded_and_says_what_it_checked(c_fmus, capsys):
    began = time.perf_counter()
    assert cli.main(["fmu", "validate", str(c_fmus["Long2"])]) == 0
    assert time.perf_counter() - began < 10.0                      # the default budget
    out = capsys.readouterr().out
    assert "fmpy's validation of the model description passed" in out
    assert "1000 of 1000 steps of 0.01 s simulated from t = 0 s" in out
    assert "budget 1000 steps, 10 s of computing" in out


def test_validate_stops_at_its_wall_time_budget(c_fmus, capsys):
    began = time.perf_counter()
    assert cli.main(["fmu", "validate", str(c_fmus["Slow2"]), "--wall-time", "0.3"]) == 0
    assert time.perf_counter() - began < 5.0
    out = capsys.readouterr().out
    assert "the wall-time budget of 0.3 s ran out" in out and "of 1000 steps" in out


def test_validate_accepts_an_fmu_that_ends_the_simulation(c_fmus, tmp_path, capsys):
    assert cli.main(["fmu", "validate", str(c_fmus["Ending2"])]) == 0
    out = capsys.readouterr().out
    assert "valid" in out and "4 of 10 steps" in out
    assert "the FMU asked to end the simulation at t = 0.4 s" in out


def test_simulate_uses_the_default_experiment_and_start_time_like_fmpy(c_fmus, tmp_path):
    out = tmp_path / "s.csv"
    inp = tmp_path / "in.csv"
    inp.write_text("time,u\n0,1\n0.5,3\n")
    rc = cli.main(["fmu", "simulate", str(c_fmus["Types2"]), "--start-time", "0.3",
                   "--input", str(inp), "--out", str(out)])
    assert rc == 0
    table = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    ref = fmpy.simulate_fmu(str(c_fmus["Types2"]), start_time=0.3, stop_time=1.0,
                            output_interval=0.1,
                            input=np.array([(0.0, 1.0), (0.5, 3.0)],
                                           dtype=[("time", float), ("u", float)]))
    t = np.arange(0.3, 1.0 + 1e-9, 0.1)
    np.testing.assert_allclose(table["time"], t, rtol=1e-12)
    np.testing.assert_array_equal(table["count"], ref["count"])      # steps from t = 0.3 s
    # held (the default): u = 1 before 0.5 s, 3 from then on, over each step
    u = np.where(t < 0.5 - 1e-9, 1.0, 3.0)
    np.testing.assert_allclose(table["x"][1:], np.cumsum(0.1 * u[:-1]), rtol=1e-12)
    # interpolated: fmpy sets the input interpolated at t_k and holds it over the step
    rc = cli.main(["fmu", "simulate", str(c_fmus["Types2"]), "--start-time", "0.3",
                   "--input", str(inp), "--input-mode", "linear", "--out", str(out), "--force"])
    assert rc == 0  # other options into the same file: --force replaces it
    linear = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding="utf-8")
    np.testing.assert_allclose(linear["x"], ref["x"], rtol=1e-12, atol=1e-15)


def test_info_shows_types_and_dimensions(c_fmus, capsys):
    assert cli.main(["fmu", "info", str(c_fmus["Types3"])]) == 0
    rows = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines()[2:]}
    assert rows["a"][3:5] == ["Float64", "[2,3]"] and rows["v"][3:5] == ["Float64", "[n=3]"]
    assert rows["u64"][3] == "UInt64" and rows["bin"][3] == "Binary"


def test_integer_and_boolean_inputs_from_a_csv(c_fmus, tmp_path):
    inp = tmp_path / "in.csv"
    inp.write_text("time,ki,bi\n0,2,0\n0.5,-4,1\n")
    out = tmp_path / "o.csv"
    assert cli.main(["fmu", "simulate", str(c_fmus["Types2"]), "--input", str(inp),
                     "--out", str(out)]) == 0
    table = np.genfromtxt(out, delimiter=",", names=True)
    early = table["time"] < 0.5 - 1e-9
    np.testing.assert_array_equal(table["ko"], np.where(early, 6, -12))
    np.testing.assert_array_equal(table["bo"], np.where(early, 1, 0))
