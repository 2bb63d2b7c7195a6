"""The committed reference results, how they are computed and the bands they are held to.

- ``paper_gains.json``: the leader gain K_L (default method, leader 2 kg) and the follower
  gain K (LQR-PI, follower 0.64 kg) of the paper's design, g = 9.81;
- ``table1_end_state.json``: every recorded signal of ``scenarios/paper-table1.toml`` at
  t = 100 s;
- ``table1_positions.csv``: the three vehicles' positions x, y, z (m) every 1 s;
- ``bands.json``: how far a result may move before it is a change (:func:`derive_bands`);
- ``made_with.json``: the Python, library versions, BLAS builds and BLAS kernels that
  made the files (:func:`made_with`); nothing reads it but people.

Floats are written with 17 significant digits, so that a comparison within a band of a
few units in the last place means what it says. ``python tests/reference/refresh.py``
rewrites the five files (only when a change of result is intended: say why in the commit).

The bands (docs/reproducibility.md gives the figures):

- a gain is compared as a whole matrix, in the infinity norm (largest absolute row sum,
  :func:`gain_norm`), never entry by entry: most entries are exact zeros. Its band is
  ``GAIN_SAFETY * max(kappa, 1) * eps * ||K||_inf``, kappa the condition estimate of
  :func:`condition_estimate` (how far relative changes of one eps in every datum of the
  design move the gain, in units of eps ``||K||_inf``; the 1 covers K's own rounding);
- a trajectory is compared by its largest absolute difference (m for the positions, the
  signal's unit for the end state): its band is the largest change that gains moved by
  their bands make over 100 s of Table 1 (:func:`derive_bands` flies the directions of
  :data:`DIRECTIONS` and takes the largest).
"""

from __future__ import annotations

import csv
import ctypes
import json
import os
import platform
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace
from importlib import metadata
from pathlib import Path
from typing import Any
from unittest import mock

import numpy as np

from cosim_formation.control import design_follower, design_leader, linear_model
from cosim_formation.control.models import LinearModel
from cosim_formation.control.paper import (
    PAPER_FOLLOWER_MASS,
    PAPER_G,
    PAPER_LEADER_AXIS_POLES,
    PAPER_LEADER_MASS,
    PAPER_Q,
    PAPER_R,
)
from cosim_formation.scenario import builder
from cosim_formation.scenario.flying import fly
from cosim_formation.scenario.loader import load_scenario

HERE = Path(__file__).resolve().parent
SCENARIO = HERE.parents[1] / "scenarios" / "paper-table1.toml"
GAINS = HERE / "paper_gains.json"
END_STATE = HERE / "table1_end_state.json"
POSITIONS = HERE / "table1_positions.csv"
BANDS = HERE / "bands.json"
MADE_WITH = HERE / "made_with.json"
VEHICLES = ("leader", "follower1", "follower2")
GAIN_KEYS = ("leader_K", "follower_K")
#: Rows of the positions file: every POSITION_EVERY-th step (0.01 s steps: every 1 s).
POSITION_EVERY = 100
EPS = float(np.finfo(float).eps)
#: Random relative perturbations of one eps of the design data behind the condition
#: estimate; the largest response is taken.
CONDITION_SAMPLES = 20
#: Factor between the condition estimate and the gain band: the largest response to
#: random directions falls short of the worst direction by a small factor (2-3 for a
#: linear map of this size), and a real change should stand out, not the rounding.
GAIN_SAFETY = 10.0
#: How the gains are moved, by their bands in the infinity norm, for the trajectory
#: bands: all entries scaled (``scale``), each entry by its own size with a random sign
#: (``signs``), every entry, zeros included, by the same amount with a random sign
#: (``dense``, which couples the axes).
DIRECTIONS = ("scale", "signs", "dense")
#: Labels of the design data :func:`condition_estimate` perturbs.
DESIGN_DATA = ("leader A, B, poles", "follower A, B", "Q", "R")


def paper_gains(*, leader_model: LinearModel | None = None,
                follower_model: LinearModel | None = None, poles: Any = None,
                Q: Any = PAPER_Q, R: Any = PAPER_R) -> dict[str, Any]:
    """K_L, shape (4, 12), and the follower's K, shape (4, 27), as nested lists.

    The arguments (default: the paper's) let :func:`condition_estimate` move the data.
    """
    leader_model = leader_model or linear_model(mass=PAPER_LEADER_MASS, g=PAPER_G)
    follower_model = follower_model or linear_model(mass=PAPER_FOLLOWER_MASS, g=PAPER_G)
    leader = design_leader(leader_model, poles=poles)
    follower = design_follower(follower_model, leader, Q=Q, R=R)
    return {"leader_method": leader.method,
            "leader_K": leader.K.tolist(), "follower_K": follower.K.tolist()}


def gain_norm(K: Any) -> float:
    """``||K||_inf``: the largest absolute row sum of a gain matrix, shape (m, n)."""
    return float(np.abs(np.asarray(K, dtype=float)).sum(axis=1).max())


# --- the bands ---------------------------------------------------------------------
def _jitter(M: Any, rng: np.random.Generator) -> np.ndarray:
    """M with every entry moved by one eps of itself, with a random sign."""
    M = np.asarray(M)
    return M * (1 + EPS * rng.choice([-1.0, 1.0], size=M.shape))


def _jitter_poles(poles: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Poles moved like :func:`_jitter`, each pair kept conjugate (pairs are adjacent)."""
    moved = _jitter(poles.real, rng) + 1j * _jitter(poles.imag, rng)
    for i in np.flatnonzero(poles.imag < 0):
        if i == 0 or poles[i - 1] != np.conj(poles[i]):
            raise ValueError(f"pole {i}: expected its conjugate just before it")
        moved[i] = np.conj(moved[i - 1])
    return moved


def condition_estimate(samples: int = CONDITION_SAMPLES, seed: int = 0) -> dict[str, float]:
    """How far round-off of the design's data moves the gains, in units of eps ``||K||_inf``.

    Each sample moves every entry of the leader's model (A, B) and poles, of the
    follower's model (A, B), of Q and of R by one eps of itself with a random sign, designs
    both gains again and takes ``||K' - K||_inf / (eps ||K||_inf)``.

    Returns
    -------
    dict of str to float
        The largest response per gain, keys :data:`GAIN_KEYS`.

    """
    rng = np.random.default_rng(seed)
    leader_model = linear_model(mass=PAPER_LEADER_MASS, g=PAPER_G)
    follower_model = linear_model(mass=PAPER_FOLLOWER_MASS, g=PAPER_G)
    base = paper_gains()
    worst = dict.fromkeys(GAIN_KEYS, 0.0)
    for _ in range(samples):
        moved = paper_gains(
            leader_model=LinearModel(A=_jitter(leader_model.A, rng),
                                     B=_jitter(leader_model.B, rng), C=leader_model.C),
            follower_model=LinearModel(A=_jitter(follower_model.A, rng),
                                       B=_jitter(follower_model.B, rng), C=follower_model.C),
            poles=_jitter_poles(PAPER_LEADER_AXIS_POLES, rng),
            Q=_jitter(PAPER_Q, rng), R=_jitter(PAPER_R, rng))
        for key in GAIN_KEYS:
            change = gain_norm(np.subtract(moved[key], base[key]))
            worst[key] = max(worst[key], change / (EPS * gain_norm(base[key])))
    return worst


def gain_band(K: Any, condition: float) -> float:
    """The band of a gain: ``GAIN_SAFETY * max(condition, 1) * eps * ||K||_inf``."""
    return GAIN_SAFETY * max(condition, 1.0) * EPS * gain_norm(K)


def perturbation(K: Any, direction: str, size: float, seed: int = 1) -> np.ndarray:
    """A change of the gain K of infinity norm ``size`` (see :data:`DIRECTIONS`).

    Returns
    -------
    numpy.ndarray
        Same shape as K.

    """
    K = np.asarray(K, dtype=float)
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=K.shape)
    if direction == "scale":
        shape = K
    elif direction == "signs":
        shape = signs * np.abs(K)
    elif direction == "dense":
        shape = signs
    else:
        raise ValueError(f"direction: expected one of {DIRECTIONS}, found {direction!r}")
    return shape * (size / gain_norm(shape))


def derive_bands(fmu_dir: Path, gains: dict[str, Any], positions: np.ndarray,
                 end: dict[str, float]) -> dict[str, Any]:
    """The bands of the reference: gains from the condition estimate, flights from gains.

    Parameters
    ----------
    fmu_dir : Path
        Folder of the plant FMUs.
    gains : dict
        :func:`paper_gains`.
    positions, end : numpy.ndarray, dict of str to float
        The unperturbed flight, as :func:`fly_table1` returns it.

    Returns
    -------
    dict
        What ``bands.json`` holds: per gain the condition estimate, the band and the
        norm; per trajectory quantity the band, the direction that reached it and the
        change in each direction.

    """
    condition = condition_estimate()
    out: dict[str, Any] = {
        "eps": EPS, "gain_norm": "infinity norm: largest absolute row sum",
        "gain_safety": GAIN_SAFETY, "condition_samples": CONDITION_SAMPLES,
        "condition_data": list(DESIGN_DATA)}
    for key in GAIN_KEYS:
        out[key] = {"condition": condition[key], "norm": gain_norm(gains[key]),
                    "band": gain_band(gains[key], condition[key])}
    changes: dict[str, dict[str, float]] = {"positions": {}, "end_state": {}}
    for direction in DIRECTIONS:
        moved_end, moved = fly_table1(fmu_dir, **moved_gains(gains, out, direction, 1.0))
        changes["positions"][direction] = float(np.abs(moved - positions).max())
        changes["end_state"][direction] = max(abs(moved_end[n] - end[n]) for n in end)
    for quantity, by_direction in changes.items():
        worst = max(by_direction, key=lambda d: by_direction[d])
        out[quantity] = {"band": by_direction[worst], "direction": worst,
                         "changes": by_direction}
    return out


def moved_gains(gains: dict[str, Any], bands: dict[str, Any], direction: str,
                factor: float) -> dict[str, np.ndarray]:
    """Both gains moved by ``factor`` times their bands in a direction of :data:`DIRECTIONS`.

    Returns
    -------
    dict
        ``{"leader_gain": ..., "follower_gain": ...}``, the keyword arguments of
        :func:`fly_table1`.

    """
    return {f"{key.split('_')[0]}_gain":
            np.asarray(gains[key]) + perturbation(gains[key], direction,
                                                  factor * bands[key]["band"])
            for key in GAIN_KEYS}


def read_bands() -> dict[str, Any]:
    """The committed bands (``bands.json``)."""
    bands: dict[str, Any] = json.loads(BANDS.read_text(encoding="utf-8"))
    return bands


# --- the comparisons ---------------------------------------------------------------
def compare_gain(name: str, actual: Any, committed: Any, band: float) -> float:
    """``||actual - committed||_inf``; raises AssertionError when it exceeds ``band``."""
    actual, committed = np.asarray(actual, dtype=float), np.asarray(committed, dtype=float)
    if actual.shape != committed.shape:
        raise AssertionError(f"{name}: shape {actual.shape}, committed {committed.shape}")
    change = gain_norm(actual - committed)
    if not change <= band:
        raise AssertionError(f"{name}: ||K - K_committed||_inf = {change:.3g}, above its band "
                             f"{band:.3g} ({band / gain_norm(committed):.3g} ||K||_inf)")
    return change


def compare_trajectory(name: str, actual: Any, committed: Any, band: float) -> float:
    """Largest absolute difference; raises AssertionError when it exceeds ``band``."""
    actual, committed = np.asarray(actual, dtype=float), np.asarray(committed, dtype=float)
    if actual.shape != committed.shape:
        raise AssertionError(f"{name}: shape {actual.shape}, committed {committed.shape}")
    change = float(np.abs(actual - committed).max())
    if not change <= band:
        where = np.unravel_index(np.abs(actual - committed).argmax(), actual.shape)
        raise AssertionError(f"{name}: largest difference {change:.3g} at {where}, above "
                             f"its band {band:.3g}")
    return change


# --- the flight --------------------------------------------------------------------
@contextmanager
def _gains_flown(leader_gain: Any, follower_gain: Any) -> Iterator[None]:
    """Scenario builds inside fly these gains instead of the designed ones."""
    if leader_gain is None and follower_gain is None:
        yield
        return
    designed = builder.design

    def design(loaded: Any) -> Any:
        leader, followers = designed(loaded)
        if leader_gain is not None:
            leader = replace(leader, K=np.array(leader_gain, dtype=float))
        if follower_gain is not None:
            followers = {name: replace(f, K=np.array(follower_gain, dtype=float))
                         for name, f in followers.items()}
        return leader, followers

    with mock.patch.object(builder, "design", design):
        yield


def fly_table1(fmu_dir: Path, *, leader_gain: Any = None, follower_gain: Any = None
               ) -> tuple[dict[str, float], np.ndarray]:
    """Fly Table 1 with the plant FMUs of ``fmu_dir``.

    Parameters
    ----------
    fmu_dir : Path
        Folder of the plant FMUs.
    leader_gain, follower_gain : array_like, optional
        Gains to fly instead of the designed ones, shapes (4, 12) and (4, 27) (the
        designs' closed loops are otherwise kept): for the trajectory bands.

    Returns
    -------
    end_state : dict of str to float
        Every recorded signal at the last step.
    positions : numpy.ndarray
        Shape (101, 10): time (s), then x, y, z (m) of each vehicle, every 1 s.

    """
    with _gains_flown(leader_gain, follower_gain):
        record, _, _, error = fly(load_scenario(SCENARIO, fmu_dirs=[fmu_dir]))
    if error is not None:
        raise RuntimeError(f"Table 1 did not fly to the end: {error}")
    end = {name: float(values[-1]) for name, values in sorted(record.signals.items())}
    columns = [record.time] + [record.signals[f"{v}.{a}"] for v in VEHICLES for a in "xyz"]
    return end, np.column_stack(columns)[::POSITION_EVERY]


def position_header() -> list[str]:
    """Column names of the positions file."""
    return ["time"] + [f"{v}.{a}" for v in VEHICLES for a in "xyz"]


def read_positions() -> np.ndarray:
    """The committed positions, shape (101, 10)."""
    with POSITIONS.open(encoding="utf-8") as stream:
        rows = list(csv.reader(stream))
    if rows[0] != position_header():
        raise ValueError(f"{POSITIONS}: unexpected header {rows[0]}")
    return np.array(rows[1:], dtype=float)


# --- what made the files -----------------------------------------------------------
def _openblas_libraries() -> list[str]:
    """Paths of the OpenBLAS libraries loaded in this process (Linux; else none)."""
    maps = Path("/proc/self/maps")
    if not maps.is_file():
        return []
    found: list[str] = []
    for line in maps.read_text(encoding="utf-8", errors="replace").splitlines():
        path = line.split()[-1] if len(line.split()) >= 6 else ""
        if "openblas" in Path(path).name.lower() and path not in found:
            found.append(path)
    return found


def blas_runtime() -> list[dict[str, Any]]:
    """The kernel and threads of each loaded OpenBLAS, as it reports them.

    Returns
    -------
    list of dict
        Per library: its file name, ``corename`` (the kernel OpenBLAS chose for this CPU,
        or the one ``OPENBLAS_CORETYPE`` forced), ``threads`` and ``config``.

    """
    import scipy.linalg  # noqa: F401  (loads scipy's OpenBLAS next to numpy's)

    out = []
    for path in _openblas_libraries():
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        entry: dict[str, Any] = {"library": Path(path).name}
        for field, symbol, restype in (("corename", "get_corename", ctypes.c_char_p),
                                       ("config", "get_config", ctypes.c_char_p),
                                       ("threads", "get_num_threads", ctypes.c_int)):
            for prefix, suffix in (("scipy_openblas_", ""), ("scipy_openblas_", "64_"),
                                   ("openblas_", "")):
                function = getattr(lib, prefix + symbol + suffix, None)
                if function is not None:
                    function.restype = restype
                    value = function()
                    entry[field] = value.decode() if isinstance(value, bytes) else value
                    break
        out.append(entry)
    return out


def _blas_build(config: Any) -> dict[str, Any]:
    """Name, version and configuration of a show_config's BLAS (no build paths)."""
    blas = (config or {}).get("Build Dependencies", {}).get("blas", {})
    return {k: blas[k] for k in ("name", "version", "openblas configuration") if k in blas}


def _cpu() -> str:
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text(encoding="utf-8", errors="replace").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def made_with() -> dict[str, Any]:
    """The Python, libraries, BLAS builds and BLAS kernels of this process.

    Returns
    -------
    dict
        What ``made_with.json`` holds.

    """
    import scipy

    versions = {}
    for name in ("cosim-formation", "numpy", "scipy", "control"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    return {
        "python": f"{platform.python_version()} ({platform.python_implementation()})",
        "platform": f"{platform.system()} {platform.machine()}",
        "cpu": _cpu(),
        "libraries": versions,
        "blas_build": {"numpy": _blas_build(np.show_config(mode="dicts")),
                       "scipy": _blas_build(scipy.show_config(mode="dicts"))},
        "blas_runtime": blas_runtime(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
    }


def write_all(fmu_dir: Path) -> list[Path]:
    """Recompute and write the five reference files; returns their paths."""
    gains = paper_gains()
    end, positions = fly_table1(fmu_dir)
    bands = derive_bands(fmu_dir, gains, positions, end)
    GAINS.write_text(json.dumps(gains, indent=1) + "\n", encoding="utf-8")
    END_STATE.write_text(json.dumps(end, indent=1) + "\n", encoding="utf-8")
    with POSITIONS.open("w", encoding="utf-8", newline="") as stream:
        writer = csv.writer(stream, lineterminator="\n")
        writer.writerow(position_header())
        writer.writerows([[repr(float(v)) for v in row] for row in positions])
    BANDS.write_text(json.dumps(bands, indent=1) + "\n", encoding="utf-8")
    MADE_WITH.write_text(json.dumps(made_with(), indent=1) + "\n", encoding="utf-8")
    return [GAINS, END_STATE, POSITIONS, BANDS, MADE_WITH]
