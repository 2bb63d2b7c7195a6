"""Numbers are validated before arithmetic: each refusal names the key and the range."""

import copy

import pytest
from scenario_files import base_scenario

from cosim_formation import cli


def _refused(write, data, tmp_path, capsys):
    out = tmp_path / "out"
    code = cli.main(["run", str(write(data)), "--out", str(out), "--no-progress",
                     "--no-figures"])
    err = capsys.readouterr().err
    assert "Traceback" not in err and cli.UNEXPECTED not in err
    assert code == 2 and not out.exists(), err
    return err


@pytest.mark.parametrize(("change", "words"), [
    (lambda d: d["links"][0].update(rate=1e-310), "links[0].rate: expected a value greater"),
    (lambda d: d["links"][0].update(rate=1e-20), "links[0].rate"),
    (lambda d: d["simulation"].update(step=1e-10, stop_time=1e308), "simulation.step"),
    (lambda d: d["simulation"].update(stop_time=1e-12), "shorter than one step"),
    (lambda d: d["simulation"].update(stop_time=0.5, record_every=51),
     "simulation.record_every: 51 is more than the 50 steps"),
    (lambda d: d["design"].update(Q=[[1, 2], [3]]), "design: Q: rows of lengths [1, 2]"),
    (lambda d: d["design"].update(R=[[1, 0], [0, -1]]), "R: the matrix must be positive "
                                                         "definite"),
    (lambda d: d["design"].update(R=[1, 0, 1]), "R: a diagonal needs entries > 0"),
    (lambda d: d["design"].update(Q=[[1, 2], [0, 1]]), "Q: the matrix is not symmetric"),
    (lambda d: d["vehicles"][1].update(mass=1e-300), "vehicles[1].mass"),
    (lambda d: d["command"]["x"][0].update(value=1e300), "command.x[0].value"),
    (lambda d: d["simulation"].update(envelope={"speed": -1.0}),
     "simulation.envelope.speed"),
])
def test_out_of_range_numbers_are_refused_naming_the_key(change, words, linear_fmu, write,
                                                         tmp_path, capsys):
    data = copy.deepcopy(base_scenario(linear_fmu, stop_time=0.5))
    data.setdefault("design", {})
    change(data)
    assert words in _refused(write, data, tmp_path, capsys)


def test_a_vehicle_named_like_an_internal_block_names_file_and_key(linear_fmu, write,
                                                                   tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=0.5)
    data["vehicles"][2]["name"] = "followers"
    data["formation"]["separation"]["followers"] = data["formation"]["separation"].pop(
        "follower2")
    data["links"][1]["receiver"] = "followers"
    path = write(data)
    err = _refused(write, data, tmp_path, capsys)
    assert str(path.name) in err or "scenario" in err
    assert "vehicles[2].name: 'followers' is the name of an internal block" in err


def test_record_nothing_writes_only_time(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=0.5)
    data["simulation"]["record"] = []
    out = tmp_path / "out"
    assert cli.main(["run", str(write(data)), "--out", str(out), "--no-progress",
                     "--no-figures"]) == 0
    lines = (out / "timeseries.csv").read_text().splitlines()
    assert lines[0] == "time" and len(lines) == 52


def test_a_long_problem_list_is_summarised(linear_fmu, write, tmp_path, capsys):
    data = base_scenario(linear_fmu, stop_time=0.5)
    data["vehicles"] += [{"name": f"f{i}", "role": "follower", "plant": str(linear_fmu),
                          "mass": 0.64} for i in range(30)]
    data["formation"]["separation"].update({f"f{i}": [0, 0, 0] for i in range(30)})
    data["links"] += [{"sender": "leader", "receiver": f"f{i}", "delay_states": 9.0}
                      for i in range(30)]
    err = _refused(write, data, tmp_path, capsys)
    assert "30 problems" in err
    assert "... and 20 more: 20 on links[*].delay_states" in err
    assert len(err.splitlines()) <= 13
