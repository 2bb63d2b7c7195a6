"""The fmu command: info, validate, simulate, and clear errors."""

import numpy as np

from cosim_formation import cli


def test_info_lists_variables(mock_fmus, capsys):
    assert cli.main(["fmu", "info", str(mock_fmus[2])]) == 0
    out = capsys.readouterr().out
    assert "Mock: FMI 2.0 (CS)" in out
    assert any(line.split()[:5] == ["u", "input", "continuous", "Real", "m/s"]
               for line in out.splitlines())


def test_validate_runs_validation_and_a_short_simulation(mock_fmus, capsys):
    assert cli.main(["fmu", "validate", str(mock_fmus[2])]) == 0
    assert "valid" in capsys.readouterr().out


def test_simulate_with_inputs_and_starts_writes_the_fmus_names(mock_fmus, tmp_path):
    inp = tmp_path / "in.csv"
    inp.write_text("time,u\n0,1\n0.5,3\n")
    out = tmp_path / "out.csv"
    rc = cli.main(["fmu", "simulate", str(mock_fmus[2]), "--stop-time", "1", "--step", "0.1",
                   "--start", "k=2", "--start", "x0=1", "--input", str(inp), "--out", str(out)])
    assert rc == 0
    assert out.read_text().splitlines()[0] == "time,x,y,steps"      # every type
    table = np.loadtxt(out, delimiter=",", skiprows=1)
    t = np.arange(11) * 0.1
    u = np.where(t < 0.5 - 1e-12, 1.0, 3.0)
    x = 1.0 + np.concatenate([[0.0], np.cumsum(0.1 * u[:-1])])
    np.testing.assert_allclose(table[:, 0], t, atol=1e-15)
    np.testing.assert_allclose(table[:, 1], x, rtol=1e-12)
    np.testing.assert_allclose(table[:, 2], 2 * u, rtol=1e-15)
    np.testing.assert_array_equal(table[:, 3], np.arange(11))       # Integer steps


def test_user_errors_exit_2_with_a_message(mock_fmus, tmp_path, capsys):
    assert cli.main(["fmu", "info", str(tmp_path / "none.fmu")]) == 2
    assert "no FMU file" in capsys.readouterr().err
    assert cli.main(["fmu", "simulate", str(mock_fmus[2]), "--stop-time", "1",
                     "--start", "nope=1"]) == 2
    assert "no variable 'nope'" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,u\n0,1\n")
    assert cli.main(["fmu", "simulate", str(mock_fmus[2]), "--stop-time", "1",
                     "--input", str(bad)]) == 2
    assert "first column must be 'time'" in capsys.readouterr().err
    wrong = tmp_path / "wrong.csv"
    wrong.write_text("time,zz\n0,1\n")
    assert cli.main(["fmu", "simulate", str(mock_fmus[2]), "--stop-time", "1",
                     "--input", str(wrong)]) == 2
    assert "no input 'zz'" in capsys.readouterr().err
