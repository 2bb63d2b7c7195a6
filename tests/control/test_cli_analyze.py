import json

import pytest

from cosim_formation import cli


@pytest.fixture(scope="module")
def run_default(tmp_path_factory):
    out = tmp_path_factory.mktemp("analysis")
    status = cli.main(["analyze", "--out", str(out)])
    return status, out


def test_writes_json_and_png(run_default, capsys):
    status, out = run_default
    assert status == 0
    data = json.loads((out / "analysis.json").read_text())
    for section, key in [("leader", "poles"), ("follower", "controllability_rank"),
                         ("closed_loop", "poles"), ("closed_loop", "hinf_norm"),
                         ("closed_loop", "hinf_norm_db"), ("closed_loop", "peak_frequency")]:
        assert key in data[section]
    assert all(len(pair) == 2 for pair in data["leader"]["poles"])
    assert len(data["closed_loop"]["poles"]) == 27
    assert (out / "sigma.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in out.iterdir()) == [".cosim-formation", "analysis.json",
                                                     "sigma.png"]


def test_report_names_the_system(tmp_path, capsys):
    assert cli.main(["analyze", "--out", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    # printed with two decimals: -18.4403 dB is 0.0047 dB from the next rounding boundary,
    # far beyond what round-off of the design and of the norm (~1e-13 dB) can move
    assert "-18.44 dB" in text and "U -> dY" in text and "||K||_inf" in text


def _scenario(tmp_path, body):
    path = tmp_path / "s.toml"
    path.write_text(body)
    return path


def test_scenario_changes_the_design(tmp_path):
    path = _scenario(tmp_path, "[design]\nfollower_mass = 1.0\nR = [50, 1, 10, 10]\n"
                               "leader_poles = " + str([[-1.0 - 0.1 * k, 0] for k in range(12)])
                     + "\n[other]\nignored = 1\n")
    out = tmp_path / "out"
    assert cli.main(["analyze", str(path), "--out", str(out)]) == 0
    data = json.loads((out / "analysis.json").read_text())
    assert data["follower"]["mass"] == 1.0
    assert sorted(re for re, _ in data["leader"]["desired_poles"])[0] == pytest.approx(-2.1)


@pytest.mark.parametrize(("body", "message"), [
    ("[design]\nleader_gain = 1\n", "design.leader_gain: unknown key (did you mean "
                                     "'leader_mass'?) (allowed: method, "),
    ("[design]\nQ = [1, 2, 3]\n", "Q: expected 27 diagonal entries or a 27x27 matrix, found 3"),
    ("[design]\nR = [1, 0, 1, 1]\n", "R: a diagonal needs entries > 0 (found 0.0)"),
    ("[design]\nR = [[1, 0], [0, 1]]\n", "R: expected size 4x4, found 2x2"),
    ("[design]\nleader_poles = [-1, -2]\n", "design.leader_poles: expected a list with at least"),
    ("[design]\nleader_mass = -2\n",
     "design.leader_mass: expected a value greater than or equal to"),
    ("[design]\ng = -9.81\n", "design.g: expected a value greater than"),
    ("[design]\nmethod = 'exact'\n", "design.method: expected 'paper' or 'from-plant'"),
    ("[design]\nmethod = 'from-plant'\n", "the file has no [[vehicles]]"),
    ("design = 3\n", "design: expected a table"),
    ("[design\n", "not valid TOML"),
    ('[design]\nleader_method = "lqr"\n',
     "design.leader_method: expected 'per-axis', 'appendix' or 'tits-yang'"),
    ('[design]\nleader_method = "appendix"\nleader_poles = ' + str([-1.0 - k for k in range(12)])
     + "\n", "leader poles cannot be set with it"),
])
def test_bad_scenario_is_a_clean_error(tmp_path, capsys, body, message):
    path = _scenario(tmp_path, body)
    assert cli.main(["analyze", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert not (tmp_path / "out" / "analysis.json").exists()


@pytest.mark.parametrize("method", ["per-axis", "appendix", "tits-yang"])
def test_leader_method_is_the_one_analysed(tmp_path, method):
    path = _scenario(tmp_path, f'[design]\nleader_method = "{method}"\n')
    out = tmp_path / "out"
    assert cli.main(["analyze", str(path), "--out", str(out)]) == 0
    leader = json.loads((out / "analysis.json").read_text())["leader"]
    assert leader["method"] == method
    # the printed gain misses the Appendix's poles by 0.052; the placements hit them
    assert (leader["pole_error_max"] > 0.05) == (method == "appendix")


def test_unknown_key_names_the_file(tmp_path, capsys):
    path = _scenario(tmp_path, "[design]\nbogus = 1\n")
    assert cli.main(["analyze", str(path)]) == 2
    assert str(path) in capsys.readouterr().err


def test_missing_file(tmp_path, capsys):
    assert cli.main(["analyze", str(tmp_path / "none.toml")]) == 2
    assert f"none.toml: no such file (looked for {tmp_path / 'none.toml'})" in \
        capsys.readouterr().err
