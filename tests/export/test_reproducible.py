"""Building twice gives the same modelDescription.xml and sources; fmus/README.md is current."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from cosim_formation.export import build_fmus
from cosim_formation.export.manifest import summarize

REPO = Path(__file__).resolve().parents[2]


def read_manifest_checksums(path):
    """Checksums per FMU file name from a README.md that build-fmus wrote."""
    result = {}
    current = None
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            current = result.setdefault(line[3:].strip(), {})
        elif current is not None and line.startswith("- sha256 "):
            what, _, value = line[len("- sha256 "):].partition(": ")
            current[what] = value.strip("`")
    return result


def contents(path):
    with zipfile.ZipFile(path) as archive:
        return {n: archive.read(n) for n in archive.namelist()
                if n == "modelDescription.xml" or n.startswith("sources/")}


@pytest.mark.slow
def test_two_builds_are_byte_identical(plant_fmus, tmp_path):
    again = build_fmus(out_dir=tmp_path, modelica_dir=REPO / "modelica")
    assert sorted(again) == sorted(plant_fmus)
    for name, path in again.items():
        assert contents(path) == contents(plant_fmus[name]), name


def test_committed_manifest_matches_a_fresh_build(plant_fmus):
    committed = read_manifest_checksums(REPO / "fmus" / "README.md")
    assert sorted(committed) == sorted(f"{name}.fmu" for name in plant_fmus)
    for name, path in plant_fmus.items():
        fresh = summarize(path)
        sums = committed[f"{name}.fmu"]
        assert sums["modelDescription.xml"] == fresh.model_description_sha256, name
        assert sums["sources/"] == fresh.sources_sha256, name
