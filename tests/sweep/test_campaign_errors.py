import copy

import pytest
from campaign_files import small_campaign

from cosim_formation.cli import main
from cosim_formation.errors import ScenarioError
from cosim_formation.sweep import load_campaign


def test_small_campaign_loads(write_campaign):
    loaded = load_campaign(write_campaign(small_campaign()))
    assert loaded.campaign.total_runs == 8
    assert loaded.campaign.columns == ["delay", "loss", "m1"]
    assert loaded.base["design"] == {"follower_mass": 0.64}
    again = load_campaign(write_campaign(small_campaign()))
    other = load_campaign(write_campaign(small_campaign(seed=12)))
    assert loaded.fingerprint == again.fingerprint != other.fingerprint


def bad(change):
    campaign = small_campaign()
    change(campaign)
    return campaign


@pytest.mark.parametrize(("change", "words"), [
    (lambda c: c.update(runz=3), ["runz: unknown key", "allowed: title"]),
    (lambda c: c.pop("base"), ["base: required key is missing"]),
    (lambda c: c.update(runs=0), ["runs:", "greater than or equal to 1"]),
    (lambda c: c.update(runs="3"), ["runs: expected a whole number, found '3'"]),
    (lambda c: c["parameters"][2].update(high=0.5),
     ["parameters[2]: high (0.5) must be greater than low (0.6)"]),
    (lambda c: c["parameters"][2].update(kind="gauss"),
     ["parameters[2]: kind = 'gauss' is not allowed", "grid"]),
    (lambda c: c["parameters"][2].update(mean=1.0),
     ["parameters[2].mean: unknown key", "low, high"]),
    (lambda c: c["parameters"][0].update(values=[]), ["parameters[0].values"]),
    (lambda c: c["parameters"][1].update(name="delay"),
     ["parameters[1].name: 'delay' is used twice"]),
    (lambda c: c["parameters"][1].update(name="status"),
     ["parameters[1].name: 'status' is a fixed column"]),
    (lambda c: c["report"].update(x="speed"),
     ["report.x: 'speed' is not a parameter", "delay"]),
    (lambda c: c["report"].update(metric="max_err"),
     ["report.metric: unknown metric 'max_err'", "follower2.max_after_settle"]),
    (lambda c: c["report"].update(limit=-1.0), ["report.limit"]),
    (lambda c: c.update(base="nowhere.toml"), ["base: no scenario file 'nowhere.toml'"]),
    (lambda c: c["parameters"][2].update(key="vehicles[follower9].mass"),
     ["parameters[2].key: vehicles[follower9]: no element called 'follower9'",
      "follower1"]),
    (lambda c: c["parameters"][1].update(key="links[*].los"),
     ["parameters[1].key ('links[*].los'): the scenario has no key 'links[0].los'"]),
    (lambda c: c["parameters"][0].update(key=["links[*].delay_states", "simulaton.step"]),
     ["parameters[0].key[1] ('simulaton.step'): the scenario has no key 'simulaton'"]),
    (lambda c: c.update(set={"simulation.stop_time": -1.0}),
     ["with [set] applied", "simulation.stop_time"]),
    (lambda c: c.update(set={"vehicles[7].mass": 1.0}),
     ['set."vehicles[7].mass"', "index out of range"]),
])
def test_bad_campaign_names_file_and_key(write_campaign, change, words):
    path = write_campaign(bad(change))
    with pytest.raises(ScenarioError) as info:
        load_campaign(path)
    text = str(info.value)
    assert str(path) in text
    for word in words:
        assert word in text, text


def test_every_problem_is_listed_at_once(write_campaign):
    def change(c):
        c.update(runs=0, seed=-1)
        c["parameters"][2].update(high=0.1)

    with pytest.raises(ScenarioError, match="3 problems") as info:
        load_campaign(write_campaign(bad(change)))
    assert "runs:" in str(info.value) and "seed:" in str(info.value)


def test_not_toml_and_bad_base(write_campaign, plant_fmus):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_campaign(write_campaign("base = \n"))
    from campaign_files import base_scenario

    base = base_scenario(plant_fmus["LinearHover"])
    broken = copy.deepcopy(base)
    broken["vehicles"][1]["mass"] = -1.0
    with pytest.raises(ScenarioError, match=r"base.toml: vehicles\[1\].mass"):
        load_campaign(write_campaign(small_campaign(), base=broken))


def test_cli_exits_2_with_the_message(write_campaign, tmp_path, capsys):
    path = write_campaign(bad(lambda c: c.update(runs=0)))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "0"]) == 2
    err = capsys.readouterr().err
    assert "cosim-formation sweep: error:" in err and "runs:" in err
    assert not (tmp_path / "out").exists()
