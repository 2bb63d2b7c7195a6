"""Every tool here on every shipped scenario, side by side against our master.

For each shipped scenario, whole flights: our master flies the scenario (the reference);
``export-ssp`` writes its package, which ECOS flies with the parameter set named and
without it, and fmpy's ``simulate_ssp`` flies without one (it applies none); ``export-fmu``
writes it as one FMU, FMI 2.0 and 3.0, which fmpy's ``simulate_fmu`` flies. Each cell is
the largest absolute difference to our master over every signal the tool has of the
scenario, at every step (fmpy's simulate_ssp: the vehicles' positions, as their plants
have them, and in brackets every signal, each in its own unit, with the signal where the
largest is; its row of t_k compared at t_k+1). The column n
is the package's base steps per step: the chain of FMUs with direct feedthrough that a
master passing values only between steps must cross (docs/ssp-timing.md), each link of
which costs fmpy's one exchange per step a step.

Prints a Markdown table (and writes it with ``--out``, or into docs/other-tools.md between
its ``other-tools:table`` markers with ``--docs``).

usage: python bench/other_tools.py [--short] [--only NAME,NAME] [--out FILE.md] [--docs]
"""

from __future__ import annotations

import argparse
import datetime
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
sys.path.insert(0, str(REPO / "tests" / "interop"))
sys.path.insert(0, str(REPO / "tests" / "single"))

COLUMNS = ("ECOS, parameter set named", "ECOS, no parameter set",
           "fmpy simulate_ssp, no parameter set: positions (every signal)",
           "feedthrough chain n", "one FMU in fmpy, FMI 2.0", "one FMU in fmpy, FMI 3.0")


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def row(path: Path, folder: Path, plants: dict[str, Path], models, package) -> list[str]:
    from single_support import difference, fmpy_rows
    from ssp_support import (
        ecos_difference,
        export,
        fmpy_ssp_difference,
        loaded_from,
        plant_positions,
        scenario_record,
    )

    from cosim_formation.single.build import build_scenario_fmu
    from short_flights import short

    data = tomllib.loads(path.read_text())
    if ARGS.short:
        short(data)
    loaded = loaded_from(data, folder / path.name, plants)
    record = scenario_record(loaded)
    ssp = folder / f"{path.stem}.ssp"
    system = export(loaded, package, ssp)
    cells = [ecos_difference(system, ssp, record).error,
             ecos_difference(system, ssp, record, parameter_set=None).error]
    moved = fmpy_ssp_difference(system, ssp, record, plant_positions(record)).error
    every = fmpy_ssp_difference(system, ssp, record)
    out = [f"{cells[0]:.2g}", f"{cells[1]:.2g}",
           f"{moved * 1000:.2f} mm ({every.error:.2g}: `{every.signal}`)",
           str(system.sub_steps)]
    for version in (2, 3):
        fmu = build_scenario_fmu(loaded, folder / f"{path.stem}-{version}.fmu",
                                 fmi_version=version, models=models)
        out.append(f"{difference(fmpy_rows(fmu, loaded), record).error:.2g}")
    return out


def main() -> None:
    from cosim_formation.export import build_fmus
    from cosim_formation.export.modelica_fmus import ModelicaFmus
    from cosim_formation.ssp.fmus import PackageFmus

    paths = sorted((REPO / "scenarios").glob("*.toml"))
    if ARGS.only:
        paths = [p for p in paths if p.stem in ARGS.only.split(",")]
    started = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="other-tools-") as tmp:
        folder = Path(tmp)
        plants = build_fmus(out_dir=folder / "fmus", modelica_dir=REPO / "modelica")
        models = ModelicaFmus(REPO / "modelica")
        package = PackageFmus(modelica=models)
        lines = ["| scenario | " + " | ".join(COLUMNS) + " |",
                 "|---" * (len(COLUMNS) + 1) + "|"]
        for path in paths:
            cells = row(path, folder, plants, models, package)
            lines.append(f"| `{path.stem}` | " + " | ".join(cells) + " |")
            print(lines[-1], flush=True)
        package.close()
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    flights = "short flights (events 20 times earlier, 5 s)" if ARGS.short else \
        "whole flights"
    text = "\n".join([*lines, "", f"One run of `python bench/other_tools.py"
                      f"{' --short' if ARGS.short else ''}` (commit {_commit()}, {when}, "
                      f"{flights}, {time.perf_counter() - started:.0f} s)."])
    print()
    print(text)
    if ARGS.out:
        Path(ARGS.out).write_text(text + "\n")
    if ARGS.docs:
        write_between_markers(REPO / "docs" / "other-tools.md", text)


def write_between_markers(page: Path, text: str) -> None:
    """Put ``text`` between the page's ``other-tools:table`` start and end markers."""
    start, end = "<!-- other-tools:table:start -->", "<!-- other-tools:table:end -->"
    content = page.read_text(encoding="utf-8")
    if start not in content or end not in content:
        raise SystemExit(f"{page}: no {start} ... {end} markers")
    head, rest = content.split(start, 1)
    page.write_text(f"{head}{start}\n{text}\n{end}{rest.split(end, 1)[1]}", encoding="utf-8")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--short", action="store_true",
                        help="fly the short flights of the tests instead of whole ones")
    parser.add_argument("--only", help="comma-separated scenario names")
    parser.add_argument("--out", help="also write the table to this file")
    parser.add_argument("--docs", action="store_true",
                        help="also write it into docs/other-tools.md, between its markers")
    ARGS = parser.parse_args()
    main()
