"""The channel's steady fast path gives the numbers of plain stepping, bit for bit."""

import numpy as np
import pytest

from channel_flights import STREAMS, H
from channel_flights import fly as fly_channel
from cosim_formation.blocks import Channel, Link


def random_links(rng, vehicles):
    links = []
    for s in vehicles:
        for r in vehicles:
            if s == r or rng.random() < 0.35:
                continue
            down = ()
            if rng.random() < 0.4:
                a = float(rng.integers(5, 40)) * H
                b = np.inf if rng.random() < 0.5 else a + float(rng.integers(1, 30)) * H
                down = ((a, b),)
            same = rng.random() < 0.5
            d_s = float(rng.integers(1, 6)) * H
            links.append(Link(s, r, delays={"s": d_s, "o": d_s if same else
                                            float(rng.integers(1, 6)) * H}, down=down))
    return links


def fly(links, vehicles, taps, relay, *, steady, stop, snapshot_at=None):
    """(result, channel, the state at ``snapshot_at`` or None)."""
    times = () if snapshot_at is None else (snapshot_at,)
    result, channel, snaps = fly_channel(links, vehicles, taps, relay, stop=stop,
                                         snapshots=times, steady=steady)
    return result, channel, snaps[0][0] if snaps else None


def same_state(a, b):
    assert a.same_as(b)


@pytest.mark.parametrize("relay", ["newest", "shortest", "none"])
@pytest.mark.parametrize("seed", range(6))
def test_random_channels_give_the_same_numbers_with_and_without_the_fast_path(relay, seed):
    rng = np.random.default_rng(seed)
    vehicles = tuple("LABCD"[: int(rng.integers(3, 6))])
    links = random_links(rng, vehicles)
    if not links:
        links = [Link("L", "A", delays={"s": H})]
    taps = [(v, "L") for v in vehicles[1:]] + ([("L", "A")] if rng.random() < 0.5 else [])
    stop = 80.0
    fast, ch_fast, snap_fast = fly(links, vehicles, taps, relay, steady=True, stop=stop,
                                   snapshot_at=30.0)
    slow, ch_slow, snap_slow = fly(links, vehicles, taps, relay, steady=False, stop=stop,
                                   snapshot_at=30.0)
    if relay != "none":  # without relay some taps never hear the leader: no steady state
        assert ch_fast.steady_path.entries > 0
    np.testing.assert_array_equal(fast.values, slow.values)
    assert ch_fast.statistics() == ch_slow.statistics()
    same_state(snap_fast, snap_slow)
    same_state(ch_fast.get_state(), ch_slow.get_state())


def test_a_steady_channel_takes_the_fast_path_and_leaves_it_at_a_link_switch():
    links = [Link("L", "A", delays={"s": 0.3, "o": 0.3}, down=((20.0, np.inf),)),
             Link("L", "B", delays={"s": 0.2, "o": 0.2}),
             Link("B", "A", delays={"s": 0.4, "o": 0.4})]
    result, channel, _ = fly(links, ("L", "A", "B"), [("A", "L"), ("B", "L")], "newest",
                             steady=True, stop=40.0)
    steady = channel.steady_path
    assert steady.entries == 2  # before the switch and after the relay took over
    t = result.time
    age = result["ch.A__L__s_age"]
    np.testing.assert_allclose(age[(t > 1.0) & (t < 20.0 - 1e-9)], 0.3, atol=1e-12)
    np.testing.assert_allclose(age[t > 21.0], 0.6, atol=1e-12)


def test_loss_or_a_slow_link_keeps_the_exact_stepping():
    lossy = Channel("ch", vehicles=("L", "A"), streams=STREAMS,
                    links=[Link("L", "A", loss=0.1)], taps=[("A", "L")], initial={}, step=H)
    slow = Channel("ch", vehicles=("L", "A"), streams=STREAMS,
                   links=[Link("L", "A", period=2)], taps=[("A", "L")], initial={}, step=H)
    assert lossy.steady_path is None and slow.steady_path is None


def relay_ring(down_at):
    """Direct links of 10 and 12 steps, and relays whose packets are never taken."""
    return [Link("L", "A", delays={"s": 1.0, "o": 1.0}, down=((down_at, np.inf),)),
            Link("L", "B", delays={"s": 1.2, "o": 1.2}),
            Link("A", "B", delays={"s": 3.0, "o": 3.0}),
            Link("B", "A", delays={"s": 3.0, "o": 2.5})]


@pytest.mark.parametrize("snapshot_at", [0.6, 2.3, 3.4, 3.9, 5.0, 9.0, 13.2, 14.1, 16.4])
def test_packets_that_are_never_taken_do_not_delay_the_fast_path(snapshot_at):
    # the relayed packets (30 steps in flight) are older than what their receivers hold;
    # the fast path starts before the first of them leave the ring, and every snapshot,
    # also one taken before the ring turned once on the fast path, is that of stepping
    vehicles, taps = ("L", "A", "B"), [("A", "L"), ("B", "L")]
    links = relay_ring(10.0)
    fast, ch_fast, snap_fast = fly(links, vehicles, taps, "newest", steady=True, stop=20.0,
                                   snapshot_at=snapshot_at)
    slow, ch_slow, snap_slow = fly(links, vehicles, taps, "newest", steady=False, stop=20.0,
                                   snapshot_at=snapshot_at)
    np.testing.assert_array_equal(fast.values, slow.values)
    same_state(snap_fast, snap_slow)
    same_state(ch_fast.get_state(), ch_slow.get_state())
    assert ch_fast.statistics() == ch_slow.statistics()


def test_the_fast_path_starts_before_the_relayed_packets_of_the_start_arrive():
    vehicles, taps = ("L", "A", "B"), [("A", "L"), ("B", "L")]
    _, channel, _ = fly(relay_ring(np.inf), vehicles, taps, "newest", steady=True, stop=4.0)
    # the first relayed packets carrying the leader's data are sent at step 10 and arrive
    # at step 40: the fast path does not wait for them to leave the ring
    assert channel.steady_path.entries == 1


def test_a_state_differs_from_its_copy_once_a_counter_or_the_generator_moves():
    _, channel, snap = fly(relay_ring(np.inf), ("L", "A", "B"), [("A", "L"), ("B", "L")],
                           "newest", steady=True, stop=2.0, snapshot_at=1.0)
    state = channel.get_state()
    assert state.same_as(state.copy()) and not state.same_as(snap)
    moved = state.copy()
    moved.rng.random()
    assert not state.same_as(moved)
    moved = state.copy()
    moved.rings[0].stamp[0, 0, 0] += 1
    assert not state.same_as(moved)


@pytest.mark.parametrize("seed", range(3))
def test_rings_rebuilt_a_few_steps_at_a_time_are_the_same(seed, monkeypatch):
    from cosim_formation.blocks.channel import steady

    monkeypatch.setattr(steady, "_REBUILD_VALUES", 7)  # one or two sent steps per chunk
    test_random_channels_give_the_same_numbers_with_and_without_the_fast_path("newest", seed)
