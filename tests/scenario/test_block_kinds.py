"""The block-kind registry: CONTRIBUTING.md's worked example, followed as written."""

import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from cosim_formation.errors import ScenarioError
from cosim_formation.master import Block, Master, Port
from cosim_formation.master.block import stack_views
from cosim_formation.scenario import build, kinds, load_scenario
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.run import signal_names
from cosim_formation.ssp.expressible import ssp_problems
from role_signals import FOLLOWER_SIGNALS, LEADER_SIGNALS

REPO = Path(__file__).resolve().parents[2]

#: the columns of one vehicle in timeseries.csv (the file format, written out)
COMMON = ("x", "vx", "y", "vy", "z", "vz", "psi", "dpsi", "theta", "dtheta", "phi", "dphi",
          "plant_x", "plant_y", "plant_z", "u1", "u2", "u3", "u4",
          "pwm1", "pwm2", "pwm3", "pwm4")


def contributing_example() -> str:
    text = (REPO / "CONTRIBUTING.md").read_text(encoding="utf-8")
    section = text[text.index("### Worked example"):]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


@pytest.fixture()
def speed_kind():
    """Run the example's code (it registers the kind); unregister it afterwards."""
    namespace: dict = {}
    try:
        exec(compile(contributing_example(), "CONTRIBUTING.md", "exec"), namespace)
        yield namespace["SPEED"]
    finally:
        kinds.unregister("speed")


@pytest.fixture()
def short_table1(write, linear_fmu):
    data = tomllib.loads((REPO / "scenarios" / "paper-table1.toml").read_text())
    for vehicle in data["vehicles"]:
        vehicle["plant"] = str(linear_fmu)
    data["simulation"]["stop_time"] = 2.0
    data.setdefault("report", {})["settle_time"] = 1.0
    return data


def test_the_built_in_kinds_give_the_columns_of_timeseries_csv():
    assert (*COMMON, "r_x", "r_y", "r_z") == LEADER_SIGNALS
    assert (
        *COMMON, "d_x", "d_y", "d_z", "e_x", "e_y", "e_z", "leader_x", "leader_y",
        "leader_z", "age_states", "age_outputs") == FOLLOWER_SIGNALS
    assert len({k.layout for k in kinds.KINDS}) == len(kinds.KINDS)


def test_a_kind_added_as_contributing_says_flies_and_is_recorded(speed_kind, write,
                                                                  short_table1):
    loaded = load_scenario(write(short_table1))
    assert signal_names(loaded)[len(COMMON) + 3] == "leader.speed"
    record, flight, _, error = fly(loaded)
    assert error is None
    assert {"leader__speed", "follower1__speed", "follower2__speed"} <= set(flight.blocks)
    for v in ("leader", "follower1", "follower2"):
        velocity = np.stack([record.signals[f"{v}.{n}"] for n in ("vx", "vy", "vz")])
        expected = np.sqrt((velocity ** 2).sum(axis=0))
        assert expected.max() > 1e-3  # the vehicles move
        np.testing.assert_allclose(record.signals[f"{v}.speed"], expected, rtol=1e-14,
                                   atol=1e-15)
    assert ssp_problems(loaded.scenario) == ssp_problems_without(loaded.scenario)


def ssp_problems_without(scenario):
    saved = list(kinds.KINDS)
    try:
        kinds.unregister("speed")
        return ssp_problems(scenario)
    finally:
        kinds.KINDS[:] = saved


def test_a_signal_of_a_kind_is_recordable_only_while_it_is_registered(write, short_table1):
    short_table1["simulation"]["record"] = ["leader.x", "follower1.speed"]
    path = write(short_table1)
    with pytest.raises(ScenarioError, match="'follower1' has no signal 'speed'"):
        load_scenario(path)
    namespace: dict = {}
    try:
        exec(compile(contributing_example(), "CONTRIBUTING.md", "exec"), namespace)
        assert load_scenario(path).scenario.simulation.record == ["leader.x",
                                                                   "follower1.speed"]
    finally:
        kinds.unregister("speed")


def test_a_kind_the_ssp_package_does_not_carry_is_refused_by_export(short_table1, write):
    kind = kinds.BlockKind(name="toy", layout=9, build=lambda ctx, i, vehicle: None)
    scenario = load_scenario(write(short_table1)).scenario
    with kinds.registered(kind):
        assert any("'toy' block" in p for p in ssp_problems(scenario))
        with pytest.raises(ScenarioError, match="registered already"):
            kinds.register(kind)
    assert not any("'toy'" in p for p in ssp_problems(scenario))


class Constant(Block):
    """One output ``c`` (2,), no input, no state."""

    def __init__(self, name):
        super().__init__(name, outputs=[Port("c", (2,), None)])

    def output(self, t):
        self.y["c"][...] = 1.0


@pytest.mark.parametrize(("group", "in_place"), [(9, True), (kinds.kind("out").layout, False)])
def test_a_kind_in_a_group_of_its_own_keeps_the_follower_bank_reading_in_place(
        write, short_table1, group, in_place):
    # a kind with a block for follower1 only: in the group of the output disturbances it
    # breaks the equal spacing of their ports, in a group of its own it does not
    third = {**short_table1["vehicles"][2], "name": "follower3", "position": [0.3, 0.0, 0.0]}
    short_table1["vehicles"].append(third)
    short_table1["formation"]["separation"]["follower3"] = [0.2, -0.4, 0.0]
    short_table1["links"].append({"sender": "leader", "receiver": "follower3"})
    odd = kinds.BlockKind(
        name="odd", layout=group,
        build=lambda ctx, i, v: Constant(f"{v.name}__odd") if v.name == "follower1" else None,
        ssp_problems=lambda scenario: [])
    with kinds.registered(odd):
        flight = build(load_scenario(write(short_table1)))
        Master(flight.diagram, step=short_table1["simulation"]["step"])
    bank = flight.blocks["followers__ctrl"]
    followers = [v["name"] for v in short_table1["vehicles"] if v["role"] == "follower"]
    views = [bank.u[f"{f}__x"] for f in followers]
    assert (stack_views(views) is not None) is in_place
