"""Rewrite the committed reference results: ``python tests/reference/refresh.py``.

Builds the plant FMUs into a temporary folder, designs the paper's controllers, flies
Table 1, derives the bands (a condition estimate of the gains, Table 1 flown with the gains
moved by their bands) and writes ``paper_gains.json``, ``table1_end_state.json``,
``table1_positions.csv``, ``bands.json`` and ``made_with.json`` next to this file
(reference_data.py says what each holds). Run it with the Python of the main constraints
file (3.11) and without ``OPENBLAS_CORETYPE``: made_with.json records both.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from reference_data import HERE, write_all

from cosim_formation.export import build_fmus


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        build_fmus(out_dir=Path(tmp), modelica_dir=HERE.parents[1] / "modelica")
        for path in write_all(Path(tmp)):
            print(f"wrote {path.relative_to(HERE.parents[1])}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
