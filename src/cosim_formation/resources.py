"""Where the Modelica package and the shipped scenarios are, in a clone or installed.

In a clone they are the top-level ``modelica/`` and ``scenarios/`` folders; an installed
wheel carries copies of both in ``cosim_formation/data/`` (``setup.py`` puts them there
when the wheel is built). The functions below look in this order: the current folder's
``modelica/`` (Modelica only: a package of your own), the source tree the package runs
from, the copy in the installed package.

Shipped scenarios have names: the file name without ``.toml`` (``paper-table1``), with
``campaigns/`` before the campaigns (``campaigns/delay-loss-limit``).
"""

from __future__ import annotations

import contextlib
import difflib
import os
import shutil
import tomllib
from collections.abc import Iterable
from pathlib import Path

from cosim_formation.errors import ScenarioError

_PACKAGE = Path(__file__).resolve().parent
#: the repository root when the package runs from a clone (src/cosim_formation/..)
SOURCE_TREE = _PACKAGE.parents[1]
#: the copies an installed wheel carries
PACKAGED = _PACKAGE / "data"


def _first(candidates: list[Path]) -> Path:
    """The first of ``candidates`` that is a folder, else the last one."""
    return next((c for c in candidates if c.is_dir()), candidates[-1])


def modelica_dir() -> Path:
    """``./modelica`` when it exists, else the source tree's, else the installed copy."""
    return _first([Path.cwd() / "modelica", SOURCE_TREE / "modelica", PACKAGED / "modelica"])


def scenarios_dir() -> Path:
    """The shipped scenarios: the source tree's ``scenarios/``, else the installed copy."""
    return _first([SOURCE_TREE / "scenarios", PACKAGED / "scenarios"])


def default_fmu_dirs() -> list[Path]:
    """The FMU folders searched by file name: ``./fmus``, and a clone's ``fmus/``."""
    clone = SOURCE_TREE / "fmus"
    in_clone = (SOURCE_TREE / "pyproject.toml").is_file() and clone.is_dir()
    return [Path.cwd() / "fmus", *([clone] if in_clone else [])]


def fmu_candidates(given: str | os.PathLike[str], *, folder: Path | None = None,
                   fmu_dirs: Iterable[str | os.PathLike[str]] | None = None) -> list[Path]:
    """Where an FMU named ``given`` is looked for, in order (every command the same).

    An absolute path is itself. A relative one is looked for in ``folder`` (the
    scenario's folder, when there is one), then in the working folder; a bare file name
    (``LinearHover.fmu``, no folder part) then also in each of ``fmu_dirs``
    (:func:`default_fmu_dirs` when None).
    """
    path = Path(given)
    if path.is_absolute():
        return [path]
    places = [] if folder is None else [Path(folder) / path]
    places.append(Path.cwd() / path)
    if len(path.parts) == 1:
        dirs = default_fmu_dirs() if fmu_dirs is None else list(fmu_dirs)
        places += [Path(d) / path for d in dirs]
    return list(dict.fromkeys(Path(os.path.abspath(p)) for p in places))


def find_fmu(given: str | os.PathLike[str], *, folder: Path | None = None,
             fmu_dirs: Iterable[str | os.PathLike[str]] | None = None) -> Path | None:
    """The first of :func:`fmu_candidates` that is a file, resolved; None when none is."""
    for candidate in fmu_candidates(given, folder=folder, fmu_dirs=fmu_dirs):
        with contextlib.suppress(OSError):
            if candidate.is_file():
                return candidate.resolve()
    return None


def missing_fmu(given: str | os.PathLike[str], *, folder: Path | None = None,
                fmu_dirs: Iterable[str | os.PathLike[str]] | None = None,
                what: str = "") -> str:
    """The message of an FMU not found: what, the places searched, how to build ours."""
    places = ", ".join(str(p) for p in fmu_candidates(given, folder=folder,
                                                        fmu_dirs=fmu_dirs))
    return (f"{what + ': ' if what else ''}no FMU file {os.fspath(given)!r} (looked for "
            f"{places}; build ours with 'cosim-formation build-fmus --out fmus')")


def shipped_scenarios() -> dict[str, Path]:
    """Name -> file of every shipped scenario and campaign, sorted by name."""
    root = scenarios_dir()
    files = sorted(root.rglob("*.toml")) if root.is_dir() else []
    return {p.relative_to(root).with_suffix("").as_posix(): p for p in files}


def suggest(word: str, choices: Iterable[str], *, cutoff: float = 0.6) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices`` to a misspelt ``word``.

    Empty when none is close (:func:`difflib.get_close_matches`, ``cutoff`` 0 to 1).
    """
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=cutoff)
    return f" (did you mean {close[0]!r}?)" if close else ""


#: what a TOML file is, by its top-level keys
SCENARIO, CAMPAIGN = "scenario", "campaign"


def file_kind(data: object) -> str | None:
    """``"scenario"`` (``[[vehicles]]``), ``"campaign"`` (``base``), or None for neither."""
    if not isinstance(data, dict):
        return None
    if "vehicles" in data:
        return SCENARIO
    if "base" in data and ("parameters" in data or "runs" in data or "set" in data):
        return CAMPAIGN
    return None


def resolve_scenario(value: str | os.PathLike[str]) -> Path:
    """A scenario or campaign file given as a path, or as the name of a shipped one.

    The one way every command and the Python API name a scenario or a campaign: a file
    (relative to the working folder), else a name of :func:`shipped_scenarios`
    (``.toml`` optional: ``paper-table1``, ``campaigns/delay-loss-limit``).

    Parameters
    ----------
    value : str or path-like
        The file or the name.

    Returns
    -------
    Path

    Raises
    ------
    ScenarioError
        Neither a file nor a shipped name; the message names both places searched, the
        closest shipped name and the way to list them.

    """
    path = Path(value)
    if path.is_file():
        return path
    name = path.as_posix().removesuffix(".toml")
    shipped = shipped_scenarios()
    if name in shipped:
        return shipped[name]
    where = Path.cwd() / path if not path.is_absolute() else path
    what = "a folder, not a file" if path.is_dir() else "no such file"
    raise ScenarioError(f"{os.fspath(value)}: {what} (looked for {where}), and no shipped "
                        f"scenario or campaign of that name in {scenarios_dir()}"
                        f"{suggest(name, shipped)} ('cosim-formation scenarios' lists them)")


def copy_scenario(name: str, folder: Path) -> list[Path]:
    """Copy a shipped scenario (a campaign with its base scenario) into ``folder``.

    The layout below ``scenarios/`` is kept, so a campaign's relative ``base`` still
    points at its scenario. Existing files are not replaced.

    Returns
    -------
    list of Path
        The files written.

    Raises
    ------
    ScenarioError
        Unknown name, or a file of that name already in ``folder``.

    """
    source = resolve_scenario(name)
    root = scenarios_dir()
    if not source.is_relative_to(root):
        raise ScenarioError(f"{name}: not a shipped scenario (see 'cosim-formation "
                            "scenarios')")
    wanted = [source]
    with source.open("rb") as handle:  # a campaign: its base scenario too
        base = tomllib.load(handle).get("base")
    if isinstance(base, str) and (source.parent / base).resolve().is_relative_to(root):
        wanted.append((source.parent / base).resolve())
    targets = [folder / p.relative_to(root) for p in wanted]
    existing = [str(t) for t in targets if t.exists()]
    if existing:
        raise ScenarioError(f"{', '.join(existing)}: already there; nothing copied")
    for src, dst in zip(wanted, targets, strict=True):
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
    return targets
