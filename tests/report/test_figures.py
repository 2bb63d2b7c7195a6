"""The figures of a flight for 3, 10 and 100 followers: size, warnings, colours, legends,
events (what can be checked without looking)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from eventful import SIZES
from matplotlib.colors import to_hex
from matplotlib.legend import Legend

from cosim_formation.report import style
from cosim_formation.report.events import KINDS
from cosim_formation.report.figures import FIGURES, MAKERS, write_figures
from cosim_formation.report.style import DPI

MAX_PX = 3000


def _drawn(make, record, events):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any matplotlib (or numpy) warning fails the test
        fig = make(record, events, note="")
        fig.draw_without_rendering()
    return fig


@pytest.mark.parametrize("followers", SIZES)
@pytest.mark.parametrize("name", FIGURES)
def test_figure_size_legend_events(flights, followers, name):
    _, record, events = flights(followers)
    fig = _drawn(MAKERS[name], record, events)
    width, height = fig.get_size_inches() * DPI
    assert width <= MAX_PX and height <= MAX_PX
    canvas = fig.bbox
    legends = [a for a in fig.findobj(Legend)]
    assert legends, "every figure has a legend"
    for legend in legends:
        box = legend.get_window_extent()
        assert box.x0 >= canvas.x0 - 1 and box.x1 <= canvas.x1 + 1
        assert box.y0 >= canvas.y0 - 1 and box.y1 <= canvas.y1 + 1
        for ax in fig.axes:  # legends beside the axes, never over them
            if ax.get_label() != "<colorbar>":
                assert not box.overlaps(ax.get_window_extent()), (name, ax)
    gids = {a.get_gid() for a in fig.findobj() if a.get_gid()}
    # every kind of event of this flight is marked, and listed in the legend
    kinds = {e.kind for e in events}
    assert kinds == set(KINDS)
    assert {f"event:{k}" for k in kinds} <= gids
    texts = {t.get_text() for legend in legends for t in legend.get_texts()}
    assert set(KINDS) <= texts


@pytest.mark.parametrize("followers", SIZES)
@pytest.mark.parametrize("name", ["positions.png", "trajectory3d.png"])
def test_one_colour_per_vehicle(flights, followers, name):
    _, record, events = flights(followers)
    fig = _drawn(MAKERS[name], record, events)
    colours: dict[str, set[str]] = {}
    for artist in fig.findobj():
        gid = artist.get_gid() or ""
        if gid.startswith("vehicle:"):
            colours.setdefault(gid[8:], set()).add(to_hex(artist.get_color()))
    assert set(colours) == set(record.vehicles)  # every vehicle drawn
    assert all(len(c) == 1 for c in colours.values())  # one colour each
    assert len({next(iter(c)) for c in colours.values()}) == len(record.vehicles)
    assert colours[record.leader] == {style.LEADER_COLOR}


@pytest.mark.parametrize("n", [1, 3, 10, 11, 100, 300])
def test_follower_colors_distinct_and_not_black(n):
    colors = style.follower_colors(n)
    assert len(set(colors)) == n
    assert style.LEADER_COLOR not in colors


def test_relay_takes_over_after_the_link_goes_down(flights):
    _, record, events = flights(3)
    down = next(e for e in events if e.kind == "link down")
    relay = [e for e in events if e.kind == "relay takes over"]
    assert [e.vehicles for e in relay] == [("follower1",)]
    # follower2 relays the leader's data: 0.1 s on leader->follower2 (0.5 m * sqrt(2) of
    # 0.1 s per spacing gives 0.14 s) plus 0.1 s on follower2->follower1; the held direct
    # sample is replaced once it is older than the relayed one
    age = record.get("follower1", "age_outputs")
    k = int(np.searchsorted(record.time, relay[0].start))
    assert down.start < relay[0].start < down.start + 0.5
    assert age[k] < age[k - 1] + (record.time[k] - record.time[k - 1]) - 1e-9


def test_trajectory_shows_true_positions_not_the_output_disturbance(flights):
    _, record, events = flights(3)
    fig = _drawn(MAKERS["trajectory3d.png"], record, events)
    top = fig.axes[1]
    line = next(a for a in top.get_lines() if a.get_gid() == "vehicle:follower3")
    np.testing.assert_array_equal(line.get_ydata(), record.get("follower3", "plant_y"))
    assert not np.array_equal(record.get("follower3", "x"), record.get("follower3", "plant_x"))


def test_3d_view_to_scale(flights):
    _, record, events = flights(3)
    fig = _drawn(MAKERS["trajectory3d.png"], record, events)
    ax3 = fig.axes[0]
    spans = [np.ptp(getattr(ax3, f"get_{a}lim")()) for a in "xyz"]
    box = ax3.get_box_aspect()
    ratios = np.array(box) / np.array(spans)
    np.testing.assert_allclose(ratios, ratios[0], rtol=1e-6)


def test_write_figures_writes_every_file(flights, tmp_path):
    _, record, events = flights(3)
    paths = write_figures(record, tmp_path, events=events)
    assert [p.name for p in paths] == list(FIGURES)
    assert all(p.stat().st_size > 10_000 for p in paths)
