"""docs/summary.md documents every key of summary.json, and only those; its claim about
the packets in flight holds."""

from __future__ import annotations

import re
from pathlib import Path

from cosim_formation.scenario.run import run_scenario

DOC = Path(__file__).resolve().parents[2] / "docs" / "summary.md"


def _keys(value, prefix, names):
    """Key paths, with the names of vehicles, links, taps and streams as placeholders."""
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        return set().union(*(_keys(v, f"{prefix}[]", names) for v in value))
    if not isinstance(value, dict) or prefix in ("min_distance.pair",):
        return {prefix}
    out = set()
    for key, child in value.items():
        part = names.get((prefix, key), key)
        out |= _keys(child, f"{prefix}.{part}" if prefix else part, names)
    return out


def _placeholders(summary):
    names = {}
    for f in summary["followers"]:
        names[("followers", f)] = "<follower>"
    for block in summary["provenance"]["blocks"]:
        names[("provenance.blocks", block)] = "<block>"
    for vehicle in summary["provenance"]["fmus"]:
        names[("provenance.fmus", vehicle)] = "<vehicle>"
    for option in summary["provenance"]["overrides"]:
        names[("provenance.overrides", option)] = "<option>"
    for observer in summary["provenance"]["observers"]:
        names[("provenance.observers", observer)] = "<observer>"
    links = summary["links"]
    for group, placeholder in (("links", "<link>"), ("receivers", "<tap>"),
                               ("delay_steps", "<link>")):
        for label, streams in links[group].items():
            names[(f"links.{group}", label)] = placeholder
            for stream in streams:
                names[(f"links.{group}.{placeholder}", stream)] = "<stream>"
    return names


def test_every_key_is_documented_and_every_documented_key_exists(flights, tmp_path):
    loaded, _, _ = flights(3)
    summary = run_scenario(loaded, out_dir=tmp_path, figures=False).summary
    keys = _keys(summary, "", _placeholders(summary))
    rows = re.findall(r"^\| `([^`]+)` \| [^|]* \| (.*) \|$", DOC.read_text(encoding="utf-8"),
                      re.M)
    documented = {key for key, _ in rows}
    optional = {key for key, meaning in rows if meaning.startswith("only when")}
    assert keys <= documented  # every key documented
    assert documented - optional <= keys  # every key documented as always there is there


def test_packets_in_flight_at_the_end_are_the_delay_less_one(flights, tmp_path):
    loaded, _, _ = flights(3)
    links = run_scenario(loaded, out_dir=tmp_path, figures=False).summary["links"]
    for label, streams in links["links"].items():
        for stream, c in streams.items():
            in_flight = c["sent"] - c["delivered"] - c["lost"] - c["down"]
            assert in_flight == links["delay_steps"][label][stream] - 1, (label, stream)
