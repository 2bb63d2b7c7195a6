"""Controller designs cached on disk by everything they are computed from.

A scenario's design (the leader's pole placement and each follower's LQR-PI gains, see
:func:`cosim_formation.scenario.builder.design`) takes python-control and scipy, about a
second to import, for a result of a few kilobytes. :func:`cached_design` keeps that result
in the user's cache folder and gives it back, array for array the same (float64 stored
exactly), whenever the same design is asked for again.

Key (the SHA-256 of a JSON document of):

- the format version of this module (:data:`FORMAT`);
- the versions of cosim-formation, numpy, scipy and python-control;
- the SHA-256 of the source of every module the design runs (``control/*.py`` and
  ``scenario/design_models.py``), so that a change of the design code is a new key;
- the whole ``[design]`` table (method, poles, Q, R, g, masses and any key added later);
- per vehicle, in order: name, role, design mass (``[design] leader_mass`` /
  ``follower_mass`` when set, else the vehicle's mass) and parameters; with
  ``method = "from-plant"`` also the SHA-256 of its plant FMU file (the linearisation
  depends on its content).

Invalidation: nothing is ever looked up under a stale key, since any change of the inputs,
libraries or design code changes the key. Entries are never read with pickle (``np.load``
with ``allow_pickle=False``); an entry that cannot be read is computed again and replaced.
Delete the folder to reclaim its space. A process reads an entry once (a campaign's
worker, once for all its runs); every call gets arrays of its own.

Folder: ``$COSIM_FORMATION_CACHE_DIR`` when set, else ``$XDG_CACHE_HOME/cosim-formation``,
else ``~/.cache/cosim-formation``; designs go in its ``designs/`` subfolder.
``COSIM_FORMATION_CACHE_DIR=off`` turns the cache off (every design is computed).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import re
import sys
import typing
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cosim_formation.atomic import atomic_open
from cosim_formation.cachedir import cache_dir

#: bump when the stored layout changes
FORMAT = 2
_PACKAGE = Path(__file__).resolve().parents[1]
_SOURCES = ("control/*.py", "scenario/design_models.py")
_LIBRARIES = ("cosim-formation", "numpy", "scipy", "control")

Designs = tuple[Any, dict[str, Any]]


@functools.cache
def _versions() -> dict[str, str]:
    return {name: _version(name) for name in _LIBRARIES}


def _version(name: str) -> str:
    """The installed version of the distribution *name*, as ``importlib.metadata`` gives it.

    Read from the name of its ``NAME-VERSION.dist-info`` folder in the first entry of
    ``sys.path`` that holds one, the entry ``importlib.metadata`` takes it from; where that
    is not one plain folder (an egg, a zip), ``importlib.metadata`` itself answers. The
    folder is read first because ``importlib.metadata`` reads every distribution's metadata
    to find one: four names cost 6 to 8 ms that way and under 2 ms from the folder names, on
    every run (the run of a cached design takes about half a second).

    Parameters
    ----------
    name : str
        Distribution name (``"scipy"``, ``"cosim-formation"``).

    Returns
    -------
    str
        Its version, or ``"absent"`` when it is not installed.

    """
    stem = re.sub(r"[-_.]+", "_", name).lower() + "-"
    for entry in sys.path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        found = [n for n in names if n.lower().startswith(stem) and n.endswith(".dist-info")]
        if len(found) == 1:
            return found[0][len(stem):-len(".dist-info")]
        if found or any(n.lower().startswith(stem) and n.endswith(".egg-info")
                        for n in names):
            break
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "absent"


@functools.cache
def _source_hash() -> str:
    digest = hashlib.sha256()
    for pattern in _SOURCES:
        for path in sorted(_PACKAGE.glob(pattern)):
            digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def design_key(loaded: Any) -> str:
    """The cache key of a loaded scenario's design (hex SHA-256; see the module docstring)."""
    sc = loaded.scenario
    d = sc.design
    from_plant = d.method == "from-plant"
    vehicles = []
    for v in sc.vehicles:
        chosen = d.leader_mass if v.role == "leader" else d.follower_mass
        entry = {"name": v.name, "role": v.role, "mass": chosen or v.mass,
                 "parameters": dict(sorted(v.parameters.items()))}
        if from_plant:
            entry["plant"] = hashlib.sha256(Path(loaded.plants[v.name]).read_bytes()).hexdigest()
        vehicles.append(entry)
    document = {"format": FORMAT, "versions": _versions(), "code": _source_hash(),
                "design": d.model_dump(mode="json"), "vehicles": vehicles}
    text = json.dumps(document, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


# --- plain-array form of the design dataclasses -------------------------------------
def _flatten(obj: Any, prefix: str, out: dict[str, np.ndarray]) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        key = prefix + f.name
        if dataclasses.is_dataclass(value):
            _flatten(value, key + ".", out)
        elif value is None:
            out[key + "#none"] = np.zeros(0)
        elif isinstance(value, np.ndarray):
            out[key] = value
        elif isinstance(value, str):
            out[key + "#text"] = np.array(value, dtype=str)
        elif isinstance(value, tuple) and all(isinstance(x, str) for x in value):
            out[key + "#str"] = np.array(value, dtype=str)
        elif isinstance(value, bool | int | float):
            out[key + "#scalar"] = np.array(value)
        else:
            raise TypeError(f"cannot store {key} of type {type(value).__name__}")


def _rebuild(cls: type, prefix: str, data: Any) -> Any:
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        key = prefix + f.name
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            kwargs[f.name] = _rebuild(typing.cast(type, hint), key + ".", data)
        elif key + "#none" in data:
            kwargs[f.name] = None
        elif key + "#text" in data:
            kwargs[f.name] = str(data[key + "#text"])
        elif key + "#str" in data:
            kwargs[f.name] = tuple(str(x) for x in data[key + "#str"])
        elif key + "#scalar" in data:
            kwargs[f.name] = data[key + "#scalar"].item()
        else:
            kwargs[f.name] = data[key]
    return cls(**kwargs)


def _store(path: Path, designs: Designs) -> None:
    leader, followers = designs
    arrays: dict[str, np.ndarray] = {}
    _flatten(leader, "L.", arrays)
    numbers: dict[int, int] = {}  # a design that followers share is stored once
    for design in followers.values():
        if id(design) not in numbers:
            numbers[id(design)] = len(numbers)
            _flatten(design, f"F{numbers[id(design)]}.", arrays)
    arrays["followers#str"] = np.array(list(followers), dtype=str)
    arrays["follower_index"] = np.array([numbers[id(d)] for d in followers.values()],
                                        dtype=np.int64)
    with atomic_open(path, "wb") as handle:  # its folder made; a reader sees it whole
        np.savez(handle, **arrays)  # type: ignore[arg-type]


#: entries read or written by this process, by file: a campaign's worker reads its
#: design once, not once per run (each call still gets arrays of its own)
_READ: dict[Path, dict[str, np.ndarray]] = {}


def _load(path: Path, leader_cls: type, follower_cls: type) -> Designs:
    known = _READ.get(path)
    if known is None:
        with np.load(path, allow_pickle=False) as data:
            known = {k: data[k] for k in data.files}
        _READ[path] = known
    arrays = {k: v.copy() for k, v in known.items()}
    leader = _rebuild(leader_cls, "L.", arrays)
    names = [str(n) for n in arrays["followers#str"]]
    index = arrays["follower_index"].tolist()
    unique = {i: _rebuild(follower_cls, f"F{i}.", arrays) for i in sorted(set(index))}
    return leader, {name: unique[i] for name, i in zip(names, index, strict=True)}


def cached_design(loaded: Any, compute: Callable[[], Designs], *,
                  leader_cls: type, follower_cls: type) -> Designs:
    """Return the scenario's designs from the cache, or ``compute()`` them and store them.

    Parameters
    ----------
    loaded : LoadedScenario
        The scenario (its ``[design]``, vehicles and plant files make the key).
    compute : callable
        Computes ``(leader design, {follower name: follower design})``; its errors pass.
    leader_cls, follower_cls : type
        The design dataclasses, to rebuild a stored entry.

    Returns
    -------
    tuple
        ``(leader design, {follower name: follower design})``.

    """
    folder = cache_dir()
    if folder is None:
        return compute()
    path = folder / "designs" / f"{design_key(loaded)}.npz"
    if path in _READ or path.is_file():
        # unreadable or of another layout: compute it again and replace it
        with contextlib.suppress(OSError, ValueError, KeyError, TypeError):
            return _load(path, leader_cls, follower_cls)
    designs = compute()
    # a read-only or full cache folder only costs the time of the design
    with contextlib.suppress(OSError, TypeError):
        _store(path, designs)
    return designs
