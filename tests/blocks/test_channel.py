"""The communication channel: exact delays, down windows with relay, seeded loss, rate."""

import numpy as np
import pytest

from cosim_formation.blocks import Channel, Link, Stream, delay_steps
from cosim_formation.master import Block, Diagram, Master, Port

H = 0.1


class Source(Block):
    """Writes f(t) (shape (n,)) at every step."""

    def __init__(self, name, f, n):
        super().__init__(name, outputs=[Port("y", (n,), None)])
        self.f = f

    def output(self, t):
        self.y["y"][...] = self.f(t)


def signal(offset):
    return lambda t: np.array([np.sin(t) + offset, 0.5 * t + offset])


STREAMS = [Stream("s", 2, None), Stream("o", 2, None)]


def run(links, taps, *, stop=6.0, seed=0, relay="newest", vehicles=("L", "A", "B")):
    channel = Channel("ch", vehicles=vehicles, streams=STREAMS, links=links, taps=taps,
                      initial={v: {"s": signal(i)(0.0), "o": signal(i)(0.0)}
                               for i, v in enumerate(vehicles)},
                      step=H, seed=seed, relay=relay)
    d = Diagram().add(channel)
    for i, v in enumerate(vehicles):
        if f"{v}__s" in channel.inputs:
            d.add(Source(v, signal(i), 2))
            d.connect(f"{v}.y", f"ch.{v}__s").connect(f"{v}.y", f"ch.{v}__o")
    result = Master(d, step=H).run(stop)
    return result, channel


def test_delay_steps_exact_for_whole_steps_and_rounded_up_otherwise():
    assert delay_steps(1.0, 0.01) == 100
    assert delay_steps(0.3, 0.1) == 3
    assert delay_steps(0.25, 0.1) == 3
    assert delay_steps(0.0, 0.1) == 1


def test_known_signal_arrives_with_exactly_the_delay():
    link = Link("L", "A", delays={"s": 0.7, "o": 0.3})
    result, _ = run([link], [("A", "L")])
    t = result.time
    for stream, delay in (("s", 7), ("o", 3)):
        got = result[f"ch.A__L__{stream}"]
        age = result[f"ch.A__L__{stream}_age"]
        late = np.arange(len(t)) >= delay
        expected = np.stack([signal(0)(tk - delay * H) for tk in t[late]])
        np.testing.assert_allclose(got[late], expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(age[late], delay * H, atol=1e-12)
        # before the first sample arrives the receiver holds the initial value
        np.testing.assert_allclose(got[~late], np.tile(signal(0)(0.0), (delay, 1)), atol=0)


def test_down_link_hands_over_to_the_relay_with_both_delays_added():
    links = [Link("L", "A", delays={"s": 0.3, "o": 0.3}, down=((2.0, np.inf),)),
             Link("L", "B", delays={"s": 0.2, "o": 0.1}),
             Link("B", "A", delays={"s": 0.4, "o": 0.2}),
             Link("A", "B", delays={"s": 0.4, "o": 0.2})]
    result, channel = run(links, [("A", "L"), ("B", "L")])
    t = result.time
    got, age = result["ch.A__L__s"], result["ch.A__L__s_age"]
    direct = (t >= 0.3 - 1e-9) & (t < 2.0 - 1e-9)
    np.testing.assert_allclose(age[direct], 0.3, atol=1e-12)
    # after the link goes down at t = 2 the last direct sample (sent at 1.9 - 0.3 + ...)
    # ages until the relayed one, 0.2 + 0.4 s old, is newer: from t = 2.0 + 0.3 on
    relayed = t >= 2.3 - 1e-9
    np.testing.assert_allclose(age[relayed], 0.6, atol=1e-12)
    expected = np.stack([signal(0)(tk - 0.6) for tk in t[relayed]])
    np.testing.assert_allclose(got[relayed], expected, atol=1e-12)
    # outputs: 0.1 + 0.2 s through the relay
    np.testing.assert_allclose(result["ch.A__L__o_age"][relayed], 0.3, atol=1e-12)
    stats = channel.statistics()
    assert stats["links"]["B->A"]["s"]["relayed"] > 0
    assert stats["links"]["L->A"]["s"]["down"] > 0
    assert stats["receivers"]["A<-L"]["s"]["relayed_steps"] == int(relayed[:-1].sum())
    assert stats["receivers"]["B<-L"]["s"]["relayed_steps"] == 0


def test_without_relay_the_receiver_keeps_its_last_direct_sample():
    links = [Link("L", "A", delays={"s": 0.3}, down=((2.0, np.inf),)),
             Link("L", "B", delays={"s": 0.2}), Link("B", "A", delays={"s": 0.4})]
    result, _ = run(links, [("A", "L")], relay="none")
    t = result.time
    late = t >= 2.0 - 1e-9
    held = result["ch.A__L__s"][late]
    np.testing.assert_allclose(held, np.tile(signal(0)(1.9 - 0.3 + 0.1 - 0.1), (late.sum(), 1)),
                               atol=1e-12)
    np.testing.assert_allclose(result["ch.A__L__s_age"][late], t[late] - 1.6, atol=1e-9)


def test_link_back_up_resumes_direct_data():
    links = [Link("L", "A", delays={"s": 0.3}, down=((1.0, 2.0),))]
    result, channel = run(links, [("A", "L")], stop=4.0)
    t, age = result.time, result["ch.A__L__s_age"]
    # nothing sent in [1, 2) or arriving there: the sample of t = 0.6 (arrived 0.9) ages
    np.testing.assert_allclose(age[(t > 0.95) & (t < 2.25)],
                               t[(t > 0.95) & (t < 2.25)] - 0.6, atol=1e-9)
    np.testing.assert_allclose(age[t > 2.25], 0.3, atol=1e-12)
    # sent during the window: 10 packets; arriving in it: 3 more (sent 0.7, 0.8, 0.9)
    assert channel.statistics()["links"]["L->A"]["s"]["down"] == 13


@pytest.mark.parametrize("loss", [0.3])
def test_seeded_packet_loss_is_reproducible_and_has_the_right_rate(loss):
    links = [Link("L", "A", delays={"s": 0.1}, loss=loss)]
    a, ch_a = run(links, [("A", "L")], stop=100.0, seed=7)
    b, ch_b = run(links, [("A", "L")], stop=100.0, seed=7)
    c, _ = run(links, [("A", "L")], stop=100.0, seed=8)
    np.testing.assert_array_equal(a.values, b.values)
    assert ch_a.statistics() == ch_b.statistics()
    assert not np.array_equal(a.values, c.values)
    counts = ch_a.statistics()["links"]["L->A"]["s"]
    n = counts["sent"]
    assert n == 1000
    assert counts["lost"] + counts["delivered"] == n  # one step of delay: none in flight
    assert abs(counts["lost"] - loss * n) < 4 * np.sqrt(n * loss * (1 - loss))
    # the age grows by one step per lost packet in a row
    ages = np.round(a["ch.A__L__s_age"] / H).astype(int)[1:]
    assert ages.min() == 1 and ages.max() > 2


def test_update_rate_sends_every_period_steps():
    links = [Link("L", "A", delays={"s": 0.2}, period=3)]
    result, channel = run(links, [("A", "L")], stop=3.0)
    ages = np.round(result["ch.A__L__s_age"] / H).astype(int)[2:]
    assert set(ages) == {2, 3, 4}
    assert channel.statistics()["links"]["L->A"]["s"]["sent"] == 10


def test_state_snapshot_restores_the_run():
    links = [Link("L", "A", delays={"s": 0.3}, loss=0.5)]
    channel = Channel("ch", vehicles=("L", "A"), streams=STREAMS, links=links,
                      taps=[("A", "L")], initial={}, step=H, seed=3)
    source = Source("L", signal(0), 2)
    d = Diagram().add(source, channel)
    d.connect("L.y", "ch.L__s").connect("L.y", "ch.L__o")
    master = Master(d, step=H)
    master.run(1.0)
    snapshot = channel.get_state()
    out = []
    for _ in range(2):
        channel.set_state(snapshot)
        for k in range(10, 30):
            t = k * H
            source.output(t)
            channel.update(t, H)
        out.append((channel.held[0].copy(), channel.statistics()))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    assert out[0][1] == out[1][1]


def test_a_packet_in_flight_stores_its_flag_and_stamps_not_the_values():
    """Direct packets' values are the origin's own samples, kept once: 1 + 8 nt bytes each."""
    vehicles = ["L", *(f"F{i}" for i in range(20))]
    links = [Link("L", f, delays={"x": 0.1 * (i + 1)}) for i, f in enumerate(vehicles[1:])]
    channel = Channel("ch", vehicles=vehicles, streams=[Stream("x", 12, None)], links=links,
                      taps=[(f, "L") for f in vehicles[1:]], initial={}, step=0.01)
    state = channel.state
    (ring,), (samples,) = state.rings, state.samples
    slots = channel.layout.groups[0].length                    # 201: the largest delay + 1
    assert ring.ok.nbytes + ring.stamp.nbytes == slots * len(links) * (1 + 8)
    assert ring.value.size == 0                                # a star relays nothing
    assert samples.shape == (1, slots, 12)                     # the leader's, once
