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

import shutil
from pathlib import Path

from cosim_formation.errors import ScenarioError

_PACKAGE = Path(__file__).resolve().parent
#: the repository root when the package runs from a clone (src/cosim_formation/..)
SOURCE_TREE = _PACKAGE.parents[1]
#: the copies an installed wheel carries
PACKAGED = _PACKAGE / "data"


def _first(candidates: list[Path]) -> Path | None:
    return next((c for c in candidates if c.is_dir()), None)


def modelica_dir() -> Path:
    """``./modelica`` when it exists, else the source tree's, else the installed copy."""
    found = _first([Path.cwd() / "modelica", SOURCE_TREE / "modelica", PACKAGED / "modelica"])
    return found if found is not None else PACKAGED / "modelica"


def scenarios_dir() -> Path:
    """The shipped scenarios: the source tree's ``scenarios/``, else the installed copy."""
    found = _first([SOURCE_TREE / "scenarios", PACKAGED / "scenarios"])
    return found if found is not None else PACKAGED / "scenarios"


def source_fmu_dir() -> list[Path]:
    """The source tree's ``fmus/`` when the package runs from a clone (else nothing)."""
    folder = SOURCE_TREE / "fmus"
    return [folder] if (SOURCE_TREE / "pyproject.toml").is_file() and folder.is_dir() else []


def shipped_scenarios() -> dict[str, Path]:
    """Name -> file of every shipped scenario and campaign, sorted by name."""
    root = scenarios_dir()
    files = sorted(root.rglob("*.toml")) if root.is_dir() else []
    return {p.relative_to(root).with_suffix("").as_posix(): p for p in files}


def resolve_scenario(value: str | Path) -> Path:
    """A scenario file given as a path, or as the name of a shipped scenario.

    Parameters
    ----------
    value : str or Path
        An existing file, or a name of :func:`shipped_scenarios` (``.toml`` optional).

    Returns
    -------
    Path

    Raises
    ------
    ScenarioError
        Neither a file nor a shipped name; the message lists the names.

    """
    path = Path(value)
    if path.is_file():
        return path
    name = path.as_posix().removesuffix(".toml")
    shipped = shipped_scenarios()
    if name in shipped:
        return shipped[name]
    raise ScenarioError(f"{value}: no such file, and no shipped scenario of that name "
                        f"(shipped: {', '.join(shipped) or 'none'}; "
                        "'cosim-formation scenarios' lists them)")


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
    base = _campaign_base(source)
    if base is not None and base.is_relative_to(root):
        wanted.append(base)
    targets = [folder / p.relative_to(root) for p in wanted]
    existing = [str(t) for t in targets if t.exists()]
    if existing:
        raise ScenarioError(f"{', '.join(existing)}: already there; nothing copied")
    for src, dst in zip(wanted, targets, strict=True):
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
    return targets


def _campaign_base(path: Path) -> Path | None:
    import tomllib

    with path.open("rb") as handle:
        data = tomllib.load(handle)
    base = data.get("base") if isinstance(data, dict) else None
    return (path.parent / base).resolve() if isinstance(base, str) else None
