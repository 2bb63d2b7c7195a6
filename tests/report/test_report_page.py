"""report.html of a run: self-contained, tables with units, and it renders in Chromium."""

from __future__ import annotations

import json

import pytest

from browser_page import assert_renders, assert_self_contained, find_browser
from cosim_formation.report.animation import animate, schedules
from cosim_formation.report.figures import FIGURES, write_figures
from cosim_formation.report.html import COUNTERS_EXPLAINED, REPORT, write_run_page
from cosim_formation.scenario.loader import load_scenario
from cosim_formation.scenario.run import run_scenario

needs_browser = pytest.mark.skipif(
    find_browser() is None,
    reason="no Chromium (Debian: apt-get install chromium; .ci/run installs it)")


@pytest.fixture(scope="module")
def run_folder(flights, flown, tmp_path_factory):
    """A run's folder with figures, a short animation and report.html."""
    loaded, record, events = flights(3)
    metrics = flown(3)[1].metrics
    folder = tmp_path_factory.mktemp("page")
    pngs = write_figures(record, folder, events=events)
    gif = animate(record, schedules(loaded.scenario), folder, frames=3, mp4=False).files[0]
    from cosim_formation.report.summary import summarize

    summary = summarize(record, metrics=metrics, settle_time=3.0, channel=None,
                        wall_time=1.0, complete=True, scenario="v3.toml", stop_time=6.0)
    page = write_run_page(folder, summary, scenario_text="title = 'x <&>'\n", title="V of 3",
                          description="three followers", figures=pngs, animation=gif)
    return folder, page


def test_page_is_self_contained_with_every_figure(run_folder):
    _, page = run_folder
    text = page.read_text(encoding="utf-8")
    assert_self_contained(text)
    assert text.count("data:image/png;base64,") == len(FIGURES)
    assert text.count("data:image/gif;base64,") == 1
    assert "title = &#x27;x &lt;&amp;&gt;&#x27;" in text  # the scenario, escaped
    for unit in ("[m]", "[s]"):
        assert unit in text


def test_run_writes_the_page_with_link_counters(tmp_path, plant_fmus):
    from eventful import eventful_formation

    from cosim_formation.scenario.formations import write_scenario

    path = write_scenario(eventful_formation(3, stop_time=2.0), tmp_path / "v3.toml")
    loaded = load_scenario(path, fmu_dirs=[plant_fmus["LinearHover"].parent])
    outcome = run_scenario(loaded, out_dir=tmp_path / "out")
    page = tmp_path / "out" / REPORT
    assert page in outcome.files
    assert outcome.files[-1].name == "summary.json"  # still written last
    text = page.read_text(encoding="utf-8")
    assert_self_contained(text)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    for label in summary["links"]["links"]:
        assert label.replace(">", "&gt;") in text
    for counter, _ in COUNTERS_EXPLAINED:
        assert counter.replace("≠", "≠") in text
    assert path.read_text().splitlines()[0].replace('"', "&quot;") in text


@needs_browser
def test_run_page_renders_in_chromium(run_folder):
    _, page = run_folder
    loaded = assert_renders(page)
    assert loaded.values["title"] == "V of 3"


@needs_browser
def test_the_check_sees_a_broken_page(tmp_path):
    """The browser check can fail: a console error and a missing image are caught."""
    from browser_page import load_page

    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><body><p>x</p><img src='missing.png'>"
                   "<script>console.error('on purpose')</script></body></html>")
    loaded = load_page(bad)
    assert any("on purpose" in e for e in loaded.errors)
    assert any("missing.png" in e for e in loaded.errors)
    with pytest.raises(AssertionError):
        assert_renders(bad)
