"""Generated formations: shapes, topologies, valid files that load and fly."""

import numpy as np
import pytest

from cosim_formation.cli import main
from cosim_formation.errors import ScenarioError
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.formations import formation_scenario, link_count, links, separations
from cosim_formation.scenario.loader import load_scenario, read_toml, validate


def test_v_wings_are_mirror_images_behind_the_leader():
    seps = separations("v", 6, spacing=0.5)
    np.testing.assert_allclose(seps[0::2, 0], seps[1::2, 0])
    np.testing.assert_allclose(seps[0::2, 1], -seps[1::2, 1])
    np.testing.assert_allclose(seps[0::2, 0], [-0.5, -1.0, -1.5])
    assert np.all(seps[:, 2] == 0.0)


@pytest.mark.parametrize("shape", ["v", "line", "grid"])
def test_every_place_is_distinct_and_away_from_the_leader(shape):
    places = np.vstack([np.zeros(3), separations(shape, 11, spacing=0.4)])
    gaps = np.linalg.norm(places[:, None] - places[None, :], axis=-1)
    assert gaps[~np.eye(len(places), dtype=bool)].min() >= 0.4 - 1e-12


@pytest.mark.parametrize(("topology", "count"), [("star", 7), ("chain", 7), ("mesh", 7 * 7)])
def test_topologies_have_their_links_and_reach_every_follower(topology, count):
    data = formation_scenario(shape="v", followers=7, topology=topology)
    assert len(data["links"]) == count == link_count(topology, 7)
    assert all(len(links(shape, topology, n, spacing=1.0, delay=0.0, step=0.01))
               == link_count(topology, n) for n in range(1, 9) for shape in ("v", "line", "grid"))
    validate(data, source="generated")  # every follower reachable from the leader
    if topology == "chain":
        senders = {k["receiver"]: k["sender"] for k in data["links"]}
        assert senders["follower1"] == senders["follower2"] == "leader"
        assert senders["follower5"] == "follower3" and senders["follower6"] == "follower4"


def test_link_delay_grows_with_the_link_length_in_whole_steps():
    star = links("line", "star", 3, spacing=0.5, delay=0.1, step=0.01)
    assert [k["delay_states"] for k in star] == [0.1, 0.2, 0.3]
    short = links("line", "chain", 3, spacing=0.5, delay=0.001, step=0.01)
    assert {k["delay_outputs"] for k in short} == {0.01}


def test_unknown_shape_or_topology_is_refused():
    with pytest.raises(ScenarioError, match="shape"):
        formation_scenario(shape="circle")
    with pytest.raises(ScenarioError, match="topology"):
        formation_scenario(topology="ring")
    with pytest.raises(ScenarioError, match="followers"):
        formation_scenario(followers=0)


@pytest.mark.parametrize(("shape", "topology"), [("v", "chain"), ("grid", "mesh")])
def test_written_file_loads_and_flies(tmp_path, linear_fmu, capsys, shape, topology):
    path = tmp_path / "formation.toml"
    assert main(["make-formation", "--shape", shape, "--followers", "4", "--topology",
                 topology, "--stop-time", "1.0", "--plant", str(linear_fmu),
                 "--out", str(path)]) == 0
    assert "4 followers" in capsys.readouterr().out
    assert read_toml(path)["channel"]["relay"] == "shortest"
    loaded = load_scenario(path)
    record, _, _, error = fly(loaded)
    assert error is None and len(record) == 101
    # starting in formation, each follower stays near its place on the axes the leader
    # holds and takes up a good part of its climb to 1 m (0.29 m in this 1 s), which it
    # sees 0.1-0.3 s late: its gap stays below 70 % of the leader's move
    for k in range(1, 5):
        f, sep = f"follower{k}", loaded.scenario.formation.separation[f"follower{k}"]
        for axis, offset in zip("xyz", sep, strict=True):
            lead = record.signals[f"leader.{axis}"]
            gap = record.signals[f"{f}.{axis}"] - lead - offset
            assert np.abs(gap).max() < 0.02 + 0.7 * np.abs(lead - lead[0]).max()
    ages = record.signals["follower3.age_states"][-1]
    assert ages > 0.0
