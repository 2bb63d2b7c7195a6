"""docs/python.md works as written: its Python blocks run in order, in one namespace, in a
folder holding the plant FMUs (as after ``cosim-formation build-fmus``)."""

from __future__ import annotations

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "python.md"


def blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown page, in order."""
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.M | re.S)


def test_every_python_block_of_the_page_runs(plant_fmus, tmp_path, monkeypatch, capsys):
    (tmp_path / "fmus").symlink_to(plant_fmus["LinearHover"].parent, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    code = blocks(DOC.read_text(encoding="utf-8"))
    assert len(code) >= 5
    namespace: dict = {"__name__": "docs_python"}
    for i, block in enumerate(code):
        exec(compile(block, f"{DOC.name} block {i + 1}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "cannot be changed in place" in out and "did you mean 'stop_time'?" in out
    assert (tmp_path / "results" / "short" / "timeseries.npz").is_file()
    assert (tmp_path / "altitude.png").is_file()
