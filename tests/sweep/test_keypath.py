import pytest

from cosim_formation.errors import ScenarioError
from cosim_formation.scenario import keypath


def scenario():
    return {
        "vehicles": [{"name": "leader", "mass": 2.0}, {"name": "follower1", "mass": 0.64,
                                                       "position": [0.0, 0.1, 0.2]}],
        "links": [{"sender": "leader", "receiver": "follower1", "loss": 0.0},
                  {"sender": "follower1", "receiver": "leader"}],
        "formation": {"separation": {"follower1": [-0.1, -0.2, -0.3]}},
        "simulation": {"stop_time": 10.0},
    }


@pytest.mark.parametrize(("path", "value", "where"), [
    ("simulation.stop_time", 5.0, lambda d: d["simulation"]["stop_time"]),
    ("vehicles[1].mass", 0.5, lambda d: d["vehicles"][1]["mass"]),
    ("vehicles[follower1].mass", 0.5, lambda d: d["vehicles"][1]["mass"]),
    ("vehicles[follower1].position[2]", 0.7, lambda d: d["vehicles"][1]["position"][2]),
    ("links[leader->follower1].loss", 0.3, lambda d: d["links"][0]["loss"]),
    ("formation.separation.follower1[0]", 0.4,
     lambda d: d["formation"]["separation"]["follower1"][0]),
    ("formation.separation[follower1][0]", 0.4,
     lambda d: d["formation"]["separation"]["follower1"][0]),
    ("links[follower1->leader].delay_states", 1.5, lambda d: d["links"][1]["delay_states"]),
    ("design.follower_mass", 0.6, lambda d: d["design"]["follower_mass"]),
])
def test_assign_sets_exactly_one_place(path, value, where):
    data = scenario()
    before = scenario()
    assert keypath.assign(data, path, value) == 1
    assert where(data) == value
    try:
        where_before = where(before)
    except KeyError:  # a new key
        where_before = None
    assert where_before != value
    # nothing else changed: putting the old value back gives the original
    if where_before is not None:
        keypath.assign(data, path, where_before)
        assert data == before


def test_star_sets_every_element_with_its_own_copy():
    data = scenario()
    assert keypath.assign(data, "links[*].loss", 0.25) == 2
    assert [link["loss"] for link in data["links"]] == [0.25, 0.25]
    keypath.assign(data, "links[*].down", [{"start": 1.0}])
    data["links"][0]["down"].append({"start": 2.0})
    assert data["links"][1]["down"] == [{"start": 1.0}]


def test_locate_reports_the_first_new_key():
    data = scenario()
    places = keypath.locate(data, "design.follower_mass", create=True)
    assert [new for _, _, new in places] == [("design",)]
    places = keypath.locate(data, "links[*].rate")
    assert [new for _, _, new in places] == [("links", 0, "rate"), ("links", 1, "rate")]
    places = keypath.locate(data, "vehicles[0].mass")
    assert [new for _, _, new in places] == [()]


@pytest.mark.parametrize(("path", "words"), [
    ("vehicles[follower9].mass", ["no element called 'follower9'", "follower1", "index 0..1"]),
    ("vehicles[5].mass", ["index out of range", "2 elements"]),
    ("simulation.stop_time.x", ["simulation.stop_time", "a value 10.0"]),
    ("vehicles.mass", ["vehicles", "a list", "[index], [name] or [*]"]),
    ("links[0", ["unclosed"]),
    ("links..loss", ["expected a key", "character 7"]),
    ("links[0]x", ["expected '.' or '['"]),
    ("", ["expected a key"]),
])
def test_bad_paths_say_what_is_wrong(path, words):
    with pytest.raises(ScenarioError) as info:
        keypath.assign(scenario(), path, 1.0)
    for word in words:
        assert word in str(info.value)


def test_missing_tables_are_added_only_when_setting():
    with pytest.raises(ScenarioError, match=r"no key 'params'.*position"):
        keypath.locate(scenario(), "vehicles[follower1].params.m")
    data = scenario()
    keypath.assign(data, "vehicles[follower1].params.m", 1.0)
    assert data["vehicles"][1]["params"] == {"m": 1.0}
