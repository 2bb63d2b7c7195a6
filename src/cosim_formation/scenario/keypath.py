"""Key paths: address one value of a scenario's TOML structure, and set it.

A key path is the scenario's keys joined by dots, with list elements (and table keys, if
wanted) in brackets -- the way scenario errors name keys:

- ``simulation.stop_time``, ``formation.separation.follower1[1]``;
- ``vehicles[2].mass`` (by index), ``vehicles[follower1].mass`` (by ``name``);
- ``links[leader->follower1].delay_states`` (a link by ``sender->receiver``);
- ``disturbances.input[0].value[3]``;
- ``links[*].loss``: every element of the list (the same value is set in each).

Keys missing from the data are added when a value is set (``design.follower_mass``
adds the table ``design`` when the scenario has none); list elements must exist.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any

from cosim_formation.errors import ScenarioError

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_BRACKET = re.compile(r"\[([^\[\]]+)\]")
ALL = "*"


@dataclass(frozen=True)
class Part:
    """One step of a key path: a table key (``key``) or a list selector (``item``)."""

    text: str
    item: bool

    def __str__(self) -> str:
        return f"[{self.text}]" if self.item else self.text


def parse(path: str) -> tuple[Part, ...]:
    """Split a key path into its parts.

    Raises
    ------
    ScenarioError
        When the text is not a key path (the message shows where it goes wrong).

    """
    parts: list[Part] = []
    pos = 0
    while pos < len(path):
        if path[pos] == "[":
            match = _BRACKET.match(path, pos)
            if match is None:
                raise ScenarioError(f"key path {path!r}: unclosed or empty '[' at character "
                                    f"{pos + 1}")
            parts.append(Part(match.group(1).strip(), item=True))
            pos = match.end()
            continue
        if parts:
            if path[pos] != ".":
                raise ScenarioError(f"key path {path!r}: expected '.' or '[' at character "
                                    f"{pos + 1}, found {path[pos]!r}")
            pos += 1
        match = _NAME.match(path, pos)
        if match is None:
            raise ScenarioError(f"key path {path!r}: expected a key (letters, digits, '_') at "
                                f"character {pos + 1}")
        parts.append(Part(match.group(0), item=False))
        pos = match.end()
    if not parts:
        raise ScenarioError("key path '': expected a key such as 'vehicles[follower1].mass'")
    return tuple(parts)


def _label(element: Any) -> str | None:
    if not isinstance(element, dict):
        return None
    if isinstance(element.get("name"), str):
        return element["name"]
    if isinstance(element.get("sender"), str) and isinstance(element.get("receiver"), str):
        return f"{element['sender']}->{element['receiver']}"
    return None


def _select(container: list[Any], part: Part, where: str) -> list[int]:
    """Indices of a list that a selector picks."""
    if part.text == ALL:
        return list(range(len(container)))
    if part.text.isdigit():
        index = int(part.text)
        if index >= len(container):
            raise ScenarioError(f"{where}{part}: index out of range (the list has "
                                f"{len(container)} elements)")
        return [index]
    hits = [i for i, e in enumerate(container) if _label(e) == part.text]
    if len(hits) != 1:
        labels = [lb for lb in map(_label, container) if lb is not None]
        problem = "no element" if not hits else f"{len(hits)} elements"
        raise ScenarioError(f"{where}{part}: {problem} called {part.text!r} (allowed: an "
                            f"index 0..{len(container) - 1}, '*', or one of {labels})")
    return hits


def locate(data: Any, path: str, *, create: bool = False
           ) -> list[tuple[Any, Any, tuple[Any, ...]]]:
    """Find the places a key path names.

    Parameters
    ----------
    data : dict
        Parsed TOML of a scenario.
    path : str
        Key path.
    create : bool
        Add missing tables on the way (``design.follower_mass`` adds ``design``).

    Returns
    -------
    list of (container, key, location)
        ``container[key]`` is each addressed value (one place, or several with ``[*]``);
        the last key may be missing from its table. ``location`` is the first key of the
        path missing from the data (keys and indices from the top; ``()`` when only the
        value is new or nothing is).

    Raises
    ------
    ScenarioError
        Naming the part of the path that does not exist and what does.

    """
    parts = parse(path)
    current: list[tuple[Any, tuple[Any, ...], tuple[Any, ...]]] = [(data, (), ())]
    where = ""
    for n, part in enumerate(parts):
        last = n == len(parts) - 1
        places: list[tuple[Any, Any, tuple[Any, ...], tuple[Any, ...]]] = []
        for node, loc, new in current:
            if isinstance(node, list) and part.item:
                places += [(node, i, (*loc, i), new) for i in _select(node, part, where)]
            elif isinstance(node, dict):
                missing = part.text not in node
                if missing and not last and not (create and not parts[n + 1].item):
                    raise ScenarioError(f"{where or 'the scenario'}: no key {part.text!r} "
                                        f"(keys here: {sorted(node)})")
                first_new = (*loc, part.text) if missing and not new else new
                if missing and not last:
                    node[part.text] = {}
                places.append((node, part.text, (*loc, part.text), first_new))
            else:
                kind = "a list" if isinstance(node, list) else f"a value {node!r}"
                expected = "[index], [name] or [*]" if isinstance(node, list) else "nothing"
                raise ScenarioError(f"{where}{'.' if where and not part.item else ''}{part}: "
                                    f"{where or 'the scenario'} is {kind}; after it comes "
                                    f"{expected}")
        where = f"{where}{'.' if where and not part.item else ''}{part}"
        if last:
            return [(container, key, new) for container, key, _, new in places]
        current = [(container[key], loc, new) for container, key, loc, new in places]
    raise AssertionError("unreachable")


def assign(data: Any, path: str, value: Any) -> int:
    """Set the value(s) a key path names, in place (missing tables on the way are added).

    Returns
    -------
    int
        How many places were set.

    """
    places = locate(data, path, create=True)
    for container, key, _ in places:
        container[key] = copy.deepcopy(value)
    return len(places)


#: the unit of a scenario key (SI, as the schema says; "-" for a number without one)
KEY_UNITS = {
    "mass": "kg", "leader_mass": "kg", "follower_mass": "kg", "g": "m/s^2",
    "position": "m", "separation": "m", "sigma": "m", "bias": "m",
    "stop_time": "s", "step": "s", "settle_time": "s", "wall_time": "s", "time": "s",
    "start": "s", "stop": "s", "end": "s", "duration": "s", "times": "s",
    "delay_states": "s", "delay_outputs": "s", "rate": "Hz", "loss": "-",
    "omega": "rad/s", "phase": "rad", "slope": "m/s", "amplitude": "m", "bias_m": "m",
    "points": "m", "speed": "m/s", "attitude": "rad", "seed": "-", "record_every": "-",
    "tolerance": "-", "relay": "-", "compensation": "-", "method": "-",
    "leader_method": "-", "algorithm": "-", "plant": "-", "Q": "-", "R": "-",
}


def unit(path: str) -> str | None:
    """The unit of the value a key path names (None when the keys do not tell).

    The last table key of the path that has a unit in :data:`KEY_UNITS` decides
    (``links[*].delay_states``: s; ``formation.separation.follower1[1]``: m).
    """
    for part in reversed(parse(path)):
        if not part.item and part.text in KEY_UNITS:
            return KEY_UNITS[part.text]
    return None
