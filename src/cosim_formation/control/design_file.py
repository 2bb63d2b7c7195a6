"""Read the ``[design]`` table of a TOML file (a stop-gap until the scenario schema).

Allowed keys, all optional (the paper's values otherwise):

- ``leader_method``: ``"per-axis"`` (default), ``"appendix"`` or ``"tits-yang"``
  (:func:`~cosim_formation.control.leader.design_leader`);
- ``leader_poles``: 12 poles, each a number or a ``[re, im]`` pair, rad/s;
- ``Q``: 27 diagonal entries or a 27x27 matrix; ``R``: 4 entries or a 4x4 matrix;
- ``leader_mass``, ``follower_mass``: kg; ``g``: m/s^2.

Other top-level tables are ignored; an unknown key inside ``[design]`` is an error.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from cosim_formation.control.leader import LEADER_METHODS
from cosim_formation.errors import ScenarioError

#: Keys accepted in [design], with what each must be.
DESIGN_KEYS: dict[str, str] = {
    "leader_method": "one of 'per-axis', 'appendix', 'tits-yang'",
    "leader_poles": "a list of 12 poles, each a number or a [re, im] pair",
    "Q": "a list of 27 numbers or a 27x27 list of lists",
    "R": "a list of 4 numbers or a 4x4 list of lists",
    "leader_mass": "a positive number (kg)",
    "follower_mass": "a positive number (kg)",
    "g": "a number (m/s^2)",
}


def load_design(path: str | Path) -> dict[str, Any]:
    """Read the keyword arguments for :func:`~cosim_formation.control.analysis.analyze`.

    Parameters
    ----------
    path : str or pathlib.Path
        A TOML file; a missing ``[design]`` table means the paper's design.

    Returns
    -------
    dict
        Keyword arguments for ``analyze`` (only the keys the file sets).

    Raises
    ------
    ScenarioError
        If the file cannot be read or parsed, or ``[design]`` has an unknown key or a
        value of the wrong type. The message names the file and the key.

    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read the file ({exc.strerror})") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not a UTF-8 text file ({exc.reason} at byte "
                            f"{exc.start})") from exc
    except (tomllib.TOMLDecodeError, RecursionError, ValueError) as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from exc
    design = data.get("design", {})
    if not isinstance(design, dict):
        raise ScenarioError(f"{path}: [design] must be a table")
    unknown = sorted(set(design) - set(DESIGN_KEYS))
    if unknown:
        raise ScenarioError(
            f"{path}: unknown key design.{unknown[0]}; allowed: {', '.join(DESIGN_KEYS)}")
    kwargs: dict[str, Any] = {}
    for key, value in design.items():
        kwargs[key] = _convert(path, key, value)
    return kwargs


def _convert(path: Path, key: str, value: Any) -> Any:
    def fail() -> ScenarioError:
        return ScenarioError(f"{path}: design.{key}: expected {DESIGN_KEYS[key]}, "
                             f"found {value!r}")

    if key == "leader_method":
        if value not in LEADER_METHODS:
            raise fail()
        return value
    if key in ("leader_mass", "follower_mass", "g"):
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise fail()
        if key != "g" and value <= 0:
            raise fail()
        return float(value)
    if not isinstance(value, list):
        raise fail()
    if key == "leader_poles":
        return [_pole(item, fail) for item in value]
    if all(_is_number(v) for v in value):
        return [float(v) for v in value]
    if all(isinstance(row, list) and all(_is_number(v) for v in row) for row in value):
        return [[float(v) for v in row] for row in value]
    raise fail()


def _pole(item: Any, fail: Any) -> complex:
    if _is_number(item):
        return complex(item)
    if isinstance(item, list) and len(item) == 2 and all(_is_number(v) for v in item):
        return complex(item[0], item[1])
    raise fail()


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)
