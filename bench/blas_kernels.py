"""The paper's gains and Table 1 under several OpenBLAS kernels, against the committed ones.

Usage:
    python bench/blas_kernels.py [--kernels Haswell Sandybridge Prescott Zen] [--fmu-dir DIR]

For each kernel it runs itself again in a child process with ``OPENBLAS_CORETYPE`` set to
it (only there: nothing else sets it), and the child prints, against the files of
``tests/reference/``: the kernel numpy's and scipy's OpenBLAS report; ``||K - K_ref||_inf``
of the follower's gain as python-control's ``lqr`` gives it (raw) and as the design gives
it (refined); the same for the leader's gain; the largest difference of the Table 1
positions and end state. A kernel the CPU cannot run fails its child only. Under another
virtual environment's Python (``.venv-3.12/bin/python bench/blas_kernels.py``) the same
figures compare that Python's stack with the reference. docs/reproducibility.md quotes
the output.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "reference"))

KERNELS = ("Haswell", "Sandybridge", "Prescott", "Zen")


def child(fmu_dir: Path) -> dict[str, object]:
    """The figures of this process's kernel (see the module docstring)."""
    import control as ct
    import numpy as np
    import reference_data as ref

    from cosim_formation.control import design_follower, design_leader, linear_model
    from cosim_formation.control.follower import augment
    from cosim_formation.control.paper import PAPER_Q, PAPER_R

    committed = json.loads(ref.GAINS.read_text(encoding="utf-8"))
    leader = design_leader(linear_model(mass=2.0))
    follower_model = linear_model(mass=0.64)
    aug = augment(follower_model, leader)
    raw, _, _ = ct.lqr(aug.A, aug.B, PAPER_Q, PAPER_R)
    refined = design_follower(follower_model, leader).K
    end, positions = ref.fly_table1(fmu_dir)
    committed_end = json.loads(ref.END_STATE.read_text(encoding="utf-8"))
    return {
        "kernels": sorted({e.get("corename", "?") for e in ref.blas_runtime()}),
        "follower_K raw": ref.gain_norm(np.asarray(raw) - committed["follower_K"]),
        "follower_K": ref.gain_norm(refined - committed["follower_K"]),
        "leader_K": ref.gain_norm(leader.K - committed["leader_K"]),
        "positions": float(np.abs(positions - ref.read_positions()).max()),
        "end_state": max(abs(end[n] - committed_end[n]) for n in committed_end),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kernels", nargs="+", default=list(KERNELS))
    parser.add_argument("--fmu-dir", type=Path, default=None)
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = args.fmu_dir
        if fmu_dir is None:
            from cosim_formation.export import build_fmus

            fmu_dir = Path(tmp)
            build_fmus(out_dir=fmu_dir, modelica_dir=REPO / "modelica")
        if args.child:
            print(json.dumps(child(fmu_dir)))
            return
        import platform

        import numpy as np
        import scipy

        print(f"Python {platform.python_version()}, numpy {np.__version__}, scipy "
              f"{scipy.__version__}; differences from tests/reference/ (gains: infinity "
              f"norm; trajectories: largest absolute difference)")
        bands = json.loads((REPO / "tests" / "reference" / "bands.json").read_text())
        print(f"{'OPENBLAS_CORETYPE':18} {'runs':22} {'K raw':>9} {'K':>9} {'K_L':>9} "
              f"{'positions':>9} {'end':>9}")
        print(f"{'(bands)':18} {'':22} {'':>9} {bands['follower_K']['band']:9.2g} "
              f"{bands['leader_K']['band']:9.2g} {bands['positions']['band']:9.2g} "
              f"{bands['end_state']['band']:9.2g}")
        for kernel in args.kernels:
            env = {**os.environ, "OPENBLAS_CORETYPE": kernel, "COSIM_FORMATION_CACHE_DIR": "off"}
            done = subprocess.run([sys.executable, __file__, "--child", "--fmu-dir",
                                   str(fmu_dir)], env=env, capture_output=True, text=True,
                                  check=False)
            if done.returncode != 0:
                print(f"{kernel:18} failed: {done.stderr.strip().splitlines()[-1:]}")
                continue
            r = json.loads(done.stdout.strip().splitlines()[-1])
            print(f"{kernel:18} {','.join(r['kernels']):22} {r['follower_K raw']:9.3g} "
                  f"{r['follower_K']:9.3g} {r['leader_K']:9.3g} {r['positions']:9.3g} "
                  f"{r['end_state']:9.3g}")


if __name__ == "__main__":
    main()
