"""Every relative link and image of README.md and docs/*.md points at a file that exists."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s#]+)(?:#[^)]*)?\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_relative_links_exist(page):
    missing = [target for target in LINK.findall(page.read_text(encoding="utf-8"))
               if "://" not in target and not (page.parent / target).exists()]
    assert missing == []


def test_the_tests_readme_names_as_skipped_exist_and_are_counted():
    """README names each test skipped without Chromium, ffmpeg or Octave, and counts them."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    paragraph = text[text.index("`./run.sh test` skips"):text.index("## Commands")]
    count = int(re.search(r"skips (\d+) tests", paragraph).group(1))
    names, current = [], None
    for path, name in re.findall(r"`(tests/[\w/]+\.py)?::(\w+)`", paragraph):
        current = path or current
        names.append((current, name))
    assert len(names) == count
    for path, name in names:
        source = (REPO / path).read_text(encoding="utf-8")
        assert re.search(rf"^def {name}\(", source, flags=re.M), f"{path}::{name}"
