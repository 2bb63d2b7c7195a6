"""The animation: frames, size, link states read from the record and the schedule."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from cosim_formation.report.animation import (
    DPI,
    GIF,
    MP4,
    animate,
    frame_steps,
    link_states,
    schedules,
)


def test_gif_has_the_frames_and_the_size(flights, tmp_path):
    loaded, record, _ = flights(3)
    written = animate(record, schedules(loaded.scenario), tmp_path, frames=4, mp4=False)
    assert written.files == [tmp_path / GIF]
    assert written.frames == 4 and written.seconds > 0
    with Image.open(tmp_path / GIF) as gif:
        assert gif.n_frames == 4
        assert gif.size == (12 * DPI, 6 * DPI)
        frames = []
        for i in range(gif.n_frames):
            gif.seek(i)
            frames.append(np.asarray(gif.convert("L"), dtype=float))
    assert frames[0].std() > 5  # not blank
    assert np.abs(frames[-1] - frames[0]).mean() > 0.1  # it moves


def test_mp4_when_asked(flights, tmp_path):
    from matplotlib import animation

    if not animation.writers.is_available("ffmpeg"):
        pytest.skip("ffmpeg is not installed: no MP4 writer")
    loaded, record, _ = flights(3)
    written = animate(record, schedules(loaded.scenario), tmp_path, frames=3, mp4=True)
    assert (tmp_path / MP4) in written.files and (tmp_path / MP4).stat().st_size > 1000


def test_link_states_down_then_relayed(flights):
    loaded, record, events = flights(3)
    links = schedules(loaded.scenario)
    labels = [f"{k.sender}->{k.receiver}" for k in links]
    down = next(e for e in events if e.kind == "link down")
    relay = next(e for e in events if e.kind == "relay takes over")
    t = record.time
    before = int(np.searchsorted(t, down.start)) - 1
    inside_early = int(np.searchsorted(t, down.start)) + 1
    after_relay = int(np.searchsorted(t, relay.start)) + 1
    after_window = int(np.searchsorted(t, down.end)) + 1
    state = lambda k: dict(zip(labels, link_states(record, links, k), strict=True))  # noqa: E731
    assert set(state(before).values()) == {"up"}
    assert state(inside_early)["leader->follower1"] == "down"
    assert state(inside_early)["follower2->follower1"] == "up"  # direct sample still newer
    assert state(after_relay)["follower2->follower1"] == "relayed"
    assert state(after_relay)["leader->follower2"] == "up"
    assert set(state(after_window).values()) == {"up"}


def test_frame_steps_even_and_bounded(flights):
    _, record, _ = flights(3)
    steps = frame_steps(record, 7)
    assert steps[0] == 0 and steps[-1] == len(record) - 1 and len(steps) == 7
    assert len(frame_steps(record, 10 * len(record))) == len(record)
