"""Table 1 flown under several Pythons: the largest difference of every recorded signal.

Usage:
    python bench/table1_across_pythons.py --write OUT.npz [--fmu-dir DIR]
    python bench/table1_across_pythons.py --compare A.npz B.npz [C.npz ...]

``--write`` flies ``scenarios/paper-table1.toml`` (10,001 rows) with the interpreter it
runs under, builds the plant FMUs into a temporary folder unless --fmu-dir is given, and
saves every recorded signal with the versions of Python, numpy and scipy. ``--compare``
prints, for each file against the first, the largest absolute difference over all
signals and steps, and the signal where it occurs. docs/reproducibility.md quotes it.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TABLE1 = REPO / "scenarios" / "paper-table1.toml"


def write(out: Path, fmu_dir: Path | None) -> None:
    import scipy

    from cosim_formation.scenario.flying import fly
    from cosim_formation.scenario.loader import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        if fmu_dir is None:
            from cosim_formation.export import build_fmus

            fmu_dir = Path(tmp)
            build_fmus(out_dir=fmu_dir, modelica_dir=REPO / "modelica")
        record, _, _, error = fly(load_scenario(TABLE1, fmu_dirs=[fmu_dir]))
    if error is not None:
        raise SystemExit(f"Table 1 did not fly to the end: {error}")
    stack = f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}"
    np.savez(out, time=record.time, stack=stack,
             **{f"signal:{k}": v for k, v in record.signals.items()})
    print(f"{stack}: wrote {out}")


def load(path: Path) -> tuple[str, dict[str, np.ndarray]]:
    with np.load(path) as data:
        signals = {k[len("signal:"):]: data[k] for k in data.files if k.startswith("signal:")}
        signals["time"] = data["time"]
        return str(data["stack"]), signals


def compare(paths: list[Path]) -> None:
    base_stack, base = load(paths[0])
    print(f"reference: {base_stack} ({paths[0]})")
    for path in paths[1:]:
        stack, other = load(path)
        if sorted(other) != sorted(base):
            raise SystemExit(f"{path}: other signals than {paths[0]}")
        worst = max(base, key=lambda k: np.abs(other[k] - base[k]).max())
        diff = np.abs(other[worst] - base[worst]).max()
        print(f"{stack}: largest difference {diff:.3g} ({worst}, over {len(base)} signals "
              f"x {base['time'].size} rows)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path)
    group.add_argument("--compare", type=Path, nargs="+")
    parser.add_argument("--fmu-dir", type=Path, default=None)
    args = parser.parse_args()
    if args.write is not None:
        write(args.write, args.fmu_dir)
    else:
        compare(args.compare)


if __name__ == "__main__":
    main()
