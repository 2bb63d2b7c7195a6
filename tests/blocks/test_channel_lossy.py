"""The channel's fast path with loss gives the numbers of plain stepping, bit for bit."""

import numpy as np
import pytest

from channel_flights import STREAMS, H, fly
from cosim_formation.blocks import Channel, Link
from cosim_formation.blocks.channel.lossy import MIN_BLOCK
from cosim_formation.loop import ENV as LOOP_ENV


@pytest.fixture(autouse=True)
def plain_loop(monkeypatch):
    """The master's plain loop: the Python channel's paths (the compiled loop has its own)."""
    monkeypatch.setenv(LOOP_ENV, "off")


def random_links(rng, vehicles, *, shortest_delay):
    links = []
    for s in vehicles:
        for r in vehicles:
            if s == r or rng.random() < 0.3:
                continue
            down = ()
            if rng.random() < 0.4:
                a = float(rng.integers(5, 200)) * H
                b = np.inf if rng.random() < 0.4 else a + float(rng.integers(1, 80)) * H
                down = ((a, b),)
            d_s = float(rng.integers(shortest_delay, 3 * shortest_delay)) * H
            d_o = d_s if rng.random() < 0.5 else float(rng.integers(shortest_delay, 40)) * H
            links.append(Link(s, r, delays={"s": d_s, "o": d_o}, down=down,
                              loss=float(rng.choice([0.0, 0.3, 0.8, 0.98]))))
    return links


def assert_same(a, b):
    (fast, ch_fast, snaps_fast), (slow, ch_slow, snaps_slow) = a, b
    np.testing.assert_array_equal(fast.values, slow.values)
    for (state_f, stats_f), (state_s, stats_s) in zip(snaps_fast, snaps_slow, strict=True):
        assert state_f.same_as(state_s)
        assert stats_f == stats_s
    assert ch_fast.statistics() == ch_slow.statistics()
    assert ch_fast.get_state().same_as(ch_slow.get_state())


@pytest.mark.parametrize("relay", ["newest", "shortest", "none"])
@pytest.mark.parametrize("seed", range(5))
def test_random_lossy_channels_give_the_numbers_of_plain_stepping(relay, seed):
    rng = np.random.default_rng(100 + seed)
    vehicles = tuple("LABCD"[: int(rng.integers(3, 6))])
    links = random_links(rng, vehicles, shortest_delay=int(rng.choice([6, 12, 20])))
    links.append(Link("L", vehicles[1], delays={"s": 0.8, "o": 1.1}, loss=0.5))
    taps = [(v, "L") for v in vehicles[1:]] + ([("L", "A")] if rng.random() < 0.5 else [])
    snapshots = sorted(float(x) for x in rng.integers(1, 300, size=3) * H)
    runs = [fly(links, vehicles, taps, relay, lossy=lossy, stop=40.0, snapshots=snapshots)
            for lossy in (True, False)]
    assert runs[1][1].lossy_path is None
    if min(min(row) for row in runs[0][1].layout.delay_steps) > MIN_BLOCK:
        assert runs[0][1].lossy_path.blocks > 0
    assert_same(*runs)


def test_a_lossy_relay_takes_blocks_between_the_link_switches():
    links = [Link("L", "A", delays={"s": 1.0, "o": 1.0}, down=((20.0, 30.0),), loss=0.8),
             Link("L", "B", delays={"s": 1.0, "o": 1.0}, loss=0.8),
             Link("A", "B", delays={"s": 2.0, "o": 2.0}, loss=0.8),
             Link("B", "A", delays={"s": 2.0, "o": 2.0}, loss=0.8)]
    vehicles, taps = ("L", "A", "B"), [("A", "L"), ("B", "L")]
    fast = fly(links, vehicles, taps, "newest", lossy=True, stop=50.0, snapshots=(7.3, 25.0))
    slow = fly(links, vehicles, taps, "newest", lossy=False, stop=50.0,
               snapshots=(7.3, 25.0))
    # blocks of at most 9 steps (the 10-step delays), over 500 steps, three intervals
    assert fast[1].lossy_path.blocks >= 500 // 9
    stats = fast[1].statistics()["links"]
    assert stats["B->A"]["s"]["relayed"] > 0 and stats["L->A"]["s"]["lost"] > 0
    assert_same(fast, slow)


def test_one_draw_of_a_block_is_the_draws_of_its_steps():
    a, b = np.random.default_rng(7), np.random.default_rng(7)
    block = a.random((9, 4))
    steps = np.stack([b.random(4) for _ in range(9)])
    np.testing.assert_array_equal(block, steps)
    assert a.bit_generator.state == b.bit_generator.state


def test_short_delays_or_slow_links_keep_the_exact_stepping():
    short = Channel("ch", vehicles=("L", "A"), streams=STREAMS,
                    links=[Link("L", "A", loss=0.1)], taps=[("A", "L")], initial={}, step=H)
    slow = Channel("ch", vehicles=("L", "A"), streams=STREAMS,
                   links=[Link("L", "A", loss=0.1, period=2, delays={"s": 1.0, "o": 1.0})],
                   taps=[("A", "L")], initial={}, step=H)
    lossless = Channel("ch", vehicles=("L", "A"), streams=STREAMS,
                       links=[Link("L", "A", delays={"s": 1.0, "o": 1.0})],
                       taps=[("A", "L")], initial={}, step=H)
    assert short.lossy_path is None and slow.lossy_path is None
    assert lossless.lossy_path is None
