"""The timing rule of SSP packages: feedthrough depths, sub-steps, and the feedthrough each
block FMU declares (ssp/timing.py, docs/ssp-timing.md)."""

from __future__ import annotations

import pytest

from cosim_formation.blocks.channel import Link, Stream
from cosim_formation.blocks.channel.spec import ChannelTopology, channel_spec
from cosim_formation.ssp.fmus import BlockFmus
from cosim_formation.ssp.timing import feedthrough_depths, has_feedthrough, sub_steps


def test_depths_count_the_longest_chain_of_feedthrough_components():
    feed = {"plant": False, "out": True, "ctrl": True, "in": True, "mixer": True,
            "channel": False, "pred": True, "integ": False}
    wires = [("plant", "out"), ("out", "ctrl"), ("ctrl", "in"), ("in", "plant"),
             ("in", "mixer"), ("out", "channel"), ("channel", "pred"), ("pred", "ctrl"),
             ("pred", "integ"), ("out", "integ"), ("integ", "ctrl")]
    depths = feedthrough_depths(feed, wires)
    assert depths == {"plant": 0, "out": 1, "ctrl": 2, "in": 3, "mixer": 4, "channel": 0,
                      "pred": 1, "integ": 0}
    assert sub_steps(depths, wires) == 4  # in (3) -> plant; the mixer (4) is read only
    assert sub_steps(depths, [w for w in wires if w != ("in", "plant")]) == 4  # the mixer
    assert sub_steps(depths, [("pred", "integ")]) == 4  # the largest depth still counts
    two = {"a": False, "b": False}
    assert sub_steps(feedthrough_depths(two, [("a", "b")]), [("a", "b")]) == 1


def test_an_algebraic_loop_is_refused_naming_it():
    from cosim_formation.errors import SspError

    feed = {"a": True, "b": True, "c": False}
    with pytest.raises(SspError, match=r"algebraic loop .*(a -> b -> a|b -> a -> b)"):
        feedthrough_depths(feed, [("a", "b"), ("b", "a"), ("c", "a")])


def test_each_controller_and_plant_fmu_declares_its_feedthrough(controller_fmus, plant_fmus):
    fmus = controller_fmus[2]
    assert has_feedthrough(fmus["LeaderStateFeedback"])
    assert has_feedthrough(fmus["FollowerFeedback"])
    assert not has_feedthrough(fmus["TrackingErrorIntegrator"])
    assert not has_feedthrough(plant_fmus["LinearHover"])
    assert not has_feedthrough(plant_fmus["Nonlinear"])


def test_the_channel_fmu_has_no_feedthrough():
    blocks = BlockFmus()
    topology = ChannelTopology(vehicles=("a", "b"), streams=(Stream("s", 2, None),),
                               links=(("a", "b"),), taps=(("b", "a"),))
    assert not has_feedthrough(blocks(channel_spec(topology)))
    # built once per configuration: the same file again
    assert blocks(channel_spec(topology)) == blocks(channel_spec(topology))


def test_the_channel_fmu_answers_in_initialization_mode(tmp_path):
    """ECOS reads outputs in initialization mode and passes them on before the first step:
    the channel must hold its initial values (age 0) there, not zeros."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from cosim_formation.blocks.channel.spec import start_values

    topology = ChannelTopology(vehicles=("a", "b"), streams=(Stream("s", 2, None),),
                               links=(("a", "b"),), taps=(("b", "a"),))
    fmu = BlockFmus()(channel_spec(topology))
    values = start_values(topology, links=[Link("a", "b", delays={"s": 0.02})],
                          initial={"a": {"s": [1.5, -2.0]}}, step=0.01)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "x")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ch")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        reals = {k: v for k, v in values.items() if isinstance(v, float)}
        slave.setReal([vr[k] for k in reals], list(reals.values()))
        assert slave.getReal([vr["b__a__s[1]"], vr["b__a__s[2]"], vr["b__a__s_age"]]) == \
            [1.5, -2.0, 0.0]
        slave.exitInitializationMode()
    finally:
        slave.terminate()
        slave.freeInstance()
