"""The campaign's output folder: one JSON file per finished run, and the table of all runs.

``DIR/campaign.json`` holds the campaign's fingerprint (a folder holds one campaign);
``DIR/runs/NNNNNN.json`` one finished run each, written to a temporary file, flushed to
disk and renamed, so a file that exists is whole; ``DIR/runs.csv`` the table assembled
from them: ``run``, ``status``, ``error``, ``scenario_seed``, the parameter columns, then
the metric columns (see :mod:`cosim_formation.sweep.worker`). Lists are written as JSON,
a missing value as an empty field.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from cosim_formation.atomic import atomic_open
from cosim_formation.errors import ScenarioError
from cosim_formation.sweep.schema import FIXED_COLUMNS, METRICS

RUNS = "runs"
TABLE = "runs.csv"
CAMPAIGN = "campaign.json"


def write_atomic(path: Path, text: str) -> Path:
    """Write a text file whole or not at all (temporary file, fsync, rename)."""
    with atomic_open(path, "w", encoding="utf-8", newline="") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    return path


class RunStore:
    """The output folder of one campaign.

    Parameters
    ----------
    out_dir : Path
        The folder (created when missing).
    fingerprint : str
        The campaign's fingerprint; a folder holding another campaign's runs is refused.
    source : str
        The campaign file, for messages.
    force : bool
        Start again in a folder holding another campaign's runs (they are removed).

    Raises
    ------
    ScenarioError
        When ``out_dir`` holds the runs of another campaign, or files that are not a
        campaign's (without ``force``).

    """

    def __init__(self, out_dir: Path, *, fingerprint: str, source: str,
                 force: bool = False) -> None:
        self.out = Path(out_dir)
        self.runs = self.out / RUNS
        marker = self.out / CAMPAIGN
        found: str | None = None
        # besides a campaign's files: runs flown again (--fly), locks and staging folders
        foreign = sorted(p.name for p in self.out.iterdir()
                         if not p.name.startswith((".", "run-"))) if self.out.is_dir() else []
        if not marker.is_file() and foreign and not force:
            names = foreign[:5]
            raise ScenarioError(
                f"{self.out}: holds files that are not a campaign's runs ({', '.join(names)}"
                f"{', ...' if len(names) == 5 else ''}; no {CAMPAIGN}); give another --out "
                "folder, or --force to use it all the same")
        if marker.is_file():
            try:
                held = json.loads(marker.read_text(encoding="utf-8"))
                found = held.get("fingerprint")
            except (OSError, ValueError, AttributeError):
                held, found = {}, None
            if found != fingerprint and not force:
                raise ScenarioError(
                    f"{self.out}: holds the runs of another campaign "
                    f"({held.get('campaign', '?') if isinstance(held, dict) else '?'}, or "
                    f"another version of {source}); give another --out folder, or --force "
                    "to remove them and start again")
            if found != fingerprint:  # forced: the other campaign's runs go
                for old in self.runs.glob("*.json") if self.runs.is_dir() else []:
                    old.unlink()
                found = None
        if not marker.is_file() or found is None:
            self.out.mkdir(parents=True, exist_ok=True)
            write_atomic(marker, json.dumps({"campaign": source, "fingerprint": fingerprint},
                                            indent=2) + "\n")
        self.runs.mkdir(parents=True, exist_ok=True)

    def path(self, index: int) -> Path:
        """The file of run ``index``."""
        return self.runs / f"{index:06d}.json"

    def write(self, record: dict[str, Any]) -> Path:
        """Record a finished run durably."""
        return write_atomic(self.path(record["run"]), json.dumps(record, indent=1) + "\n")

    def finished(self, total: int) -> dict[int, dict[str, Any]]:
        """The runs already recorded (index -> record); unreadable files are ignored."""
        done = {}
        for path in sorted(self.runs.glob("[0-9]*.json")):
            try:
                record = json.loads(path.read_text(encoding="utf-8"))
                index = int(record["run"])
            except (OSError, ValueError, KeyError, TypeError):
                continue
            if 0 <= index < total and path.name == self.path(index).name:
                done[index] = record
        return done


def columns(records: Iterable[dict[str, Any]], parameters: list[str]) -> list[str]:
    """The table's columns: fixed, parameters, the common metrics, then the others."""
    extra: list[str] = []
    for record in records:
        extra += [k for k in record["metrics"] if k not in METRICS and k not in extra]
    return [*FIXED_COLUMNS, *parameters, *METRICS, *extra]


def rows(records: list[dict[str, Any]], parameters: list[str]) -> tuple[list[str],
                                                                          list[list[Any]]]:
    """The table as columns and rows of plain values (None where missing), by run."""
    names = columns(records, parameters)
    table = []
    for record in sorted(records, key=lambda r: r["run"]):
        flat = {"run": record["run"], "status": record["status"], "error": record["error"],
                "scenario_seed": record.get("scenario_seed"), **record["parameters"],
                **record["metrics"]}
        table.append([flat.get(name) for name in names])
    return names, table


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, list | dict):
        return json.dumps(value)
    return str(value)


def write_table(path: Path, records: list[dict[str, Any]], parameters: list[str]) -> Path:
    """Write ``runs.csv`` (whole or not at all)."""
    names, table = rows(records, parameters)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    writer.writerow(names)
    writer.writerows([_cell(v) for v in row] for row in table)
    return write_atomic(path, text.getvalue())


def read_table(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    """Read ``runs.csv`` back: its columns and one dict of text per run."""
    with path.open(encoding="utf-8", newline="") as handle:
        reader = csv.DictReader(handle)
        return list(reader.fieldnames or []), list(reader)
