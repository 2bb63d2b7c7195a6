"""Relay policy "shortest": among the links that are up, the path of least total delay."""

import numpy as np

from cosim_formation.blocks import Channel, Link, Stream
from cosim_formation.blocks.channel import least_delay_predecessors
from cosim_formation.master import Block, Diagram, Master, Port

H = 0.1
STREAMS = [Stream("s", 2, None)]


class Source(Block):
    def __init__(self, name, offset):
        super().__init__(name, outputs=[Port("y", (2,), None)])
        self.offset = offset

    def output(self, t):
        self.y["y"][...] = [np.sin(t) + self.offset, 0.5 * t + self.offset]


def fly(links, relay, stop=6.0):
    vehicles = ("L", "A", "B", "C")
    channel = Channel("ch", vehicles=vehicles, streams=STREAMS, links=links,
                      taps=[("A", "L")], initial={}, step=H, relay=relay)
    d = Diagram().add(channel)
    for i, v in enumerate(vehicles):
        if f"{v}__s" in channel.inputs:
            d.add(Source(v, i))
            d.connect(f"{v}.y", f"ch.{v}__s")
    return Master(d, step=H).run(stop), channel


def two_relays(*, b_down=()):
    """L->A down; L->B->A takes 0.1 + 0.2 s, L->C->A 0.1 + 0.4 s (listed first)."""
    return [Link("L", "A", delays={"s": 0.1}, down=((0.0, np.inf),)),
            Link("L", "C", delays={"s": 0.1}), Link("C", "A", delays={"s": 0.4}),
            Link("L", "B", delays={"s": 0.1}), Link("B", "A", delays={"s": 0.2}, down=b_down)]


def test_the_shorter_of_two_relay_paths_is_used_with_both_delays_added():
    result, channel = fly(two_relays(), "shortest")
    t, age, got = result.time, result["ch.A__L__s_age"], result["ch.A__L__s"]
    late = t >= 0.3 - 1e-9
    np.testing.assert_allclose(age[late], 0.3, atol=1e-12)
    expected = np.stack([[np.sin(tk - 0.3), 0.5 * (tk - 0.3)] for tk in t[late]])
    np.testing.assert_allclose(got[late], expected, atol=1e-12)
    links = channel.statistics()["links"]
    # one new sample a step from 0.3 s on, but the first (stamped t0) ties the initial value
    assert links["B->A"]["s"]["relayed"] == int(late[1:].sum()) - 1
    # the longer path is not a route: C forwards nothing of the leader's to A
    assert links["C->A"]["s"]["relayed"] == 0
    assert channel.statistics()["receivers"]["A<-L"]["s"]["relayed_steps"] > 0


def test_routes_are_recomputed_when_a_link_goes_down():
    result, _ = fly(two_relays(b_down=((3.0, np.inf),)), "shortest")
    t, age = result.time, result["ch.A__L__s_age"]
    np.testing.assert_allclose(age[(t > 0.35) & (t < 3.0)], 0.3, atol=1e-12)
    # B->A is down from 3 s (the last sample came at 2.9 s, stamped 2.6 s); C becomes A's
    # route then, and its first forwarded sample (sent 3.0 s, stamped 2.9 s) arrives at 3.4 s
    waiting = (t > 2.95) & (t < 3.35)
    np.testing.assert_allclose(age[waiting], t[waiting] - 2.6, atol=1e-9)
    np.testing.assert_allclose(age[t > 3.35], 0.5, atol=1e-12)


def test_newest_floods_every_path_so_the_longer_one_is_already_there():
    result, _ = fly(two_relays(b_down=((3.0, np.inf),)), "newest")
    t, age = result.time, result["ch.A__L__s_age"]
    np.testing.assert_allclose(age[(t > 0.35) & (t < 3.0)], 0.3, atol=1e-12)
    # C has forwarded all along: its samples (0.5 s old) take over as soon as they are newer
    np.testing.assert_allclose(age[t > 3.05], 0.5, atol=1e-12)


def test_dijkstra_prefers_the_least_total_delay_then_the_direct_link():
    senders = np.array([0, 0, 1, 0, 2])
    receivers = np.array([1, 3, 3, 2, 1])
    steps = np.array([5, 3, 1, 1, 1])
    # 0->1 direct 5, 0->2->1 = 2; 0->3 direct 3, 0->1->3 = 2 + 1 = 3: a tie, direct wins
    pred = least_delay_predecessors(4, 0, senders, receivers, steps)
    assert pred.tolist() == [-1, 2, 0, 0]
    unreachable = least_delay_predecessors(4, 3, senders, receivers, steps)
    assert unreachable.tolist() == [-1, -1, -1, -1]
