"""The term layout of a source core, and the values that put time functions in it.

A source core's (and its FMU's) time function ``f`` (one per output it computes from
terms) has a fixed *layout*: the kinds of its terms, in order, and for waypoints the number of knots
(:class:`TermSlot`). A :class:`~cosim_formation.blocks.sources.timefunctions.TimeFunction` fits
a layout when its terms are, in order, a subsequence of the slots of the same kinds, each
waypoints term with at most the slot's knots. The slots it leaves empty get terms that
add exactly nothing (a step, ramp or sine that starts at +inf; waypoints that are zero
everywhere), and a waypoints term with fewer knots is continued by knots that hold its
last point, so the FMU's sum is the Python sum, the same double.

Parameter names: ``{f}__{j}__{field}`` with ``j`` the 1-based slot, ``field`` one of the
kind's :data:`TERM_FIELDS`, or ``times[i]`` / ``points[i]`` for waypoints.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from cosim_formation.blocks.sources.timefunctions import (
    Ramp,
    Sine,
    Step,
    Term,
    TimeFunction,
    Waypoints,
)
from cosim_formation.errors import ExportError

#: The parameters of each term kind, in the order of the FMU's variables (waypoints: the
#: knots' times, then their points).
TERM_FIELDS: dict[str, tuple[str, ...]] = {
    "step": ("value", "start", "duration"),
    "ramp": ("slope", "start", "stop"),
    "sine": ("amplitude", "omega", "phase", "bias", "start"),
    "waypoints": ("times", "points"),
}
#: The fields that are times: +inf means never (Python's None for duration and stop).
TIME_FIELDS = frozenset({"start", "duration", "stop"})
#: Term kind codes of ``timefn_core.h``.
KIND_CODES = {"step": 1, "ramp": 2, "sine": 3, "waypoints": 4}
_UNUSED = {"step": (0.0, math.inf, math.inf), "ramp": (0.0, math.inf, math.inf),
           "sine": (0.0, 0.0, 0.0, 0.0, math.inf)}


@dataclass(frozen=True)
class TermSlot:
    """One term of a function's layout.

    Parameters
    ----------
    kind : {"step", "ramp", "sine", "waypoints"}
        The term's kind.
    knots : int
        Waypoints: the number of knots (>= 1); 0 for the other kinds.

    Raises
    ------
    ExportError
        An unknown kind, or knots that do not suit the kind.

    """

    kind: str
    knots: int = 0

    def __post_init__(self) -> None:
        if self.kind not in TERM_FIELDS:
            raise ExportError(f"source FMU: term kind {self.kind!r}; allowed "
                              f"{sorted(TERM_FIELDS)}")
        if (self.kind == "waypoints") != (self.knots >= 1) or self.knots < 0:
            raise ExportError(f"source FMU: a {self.kind} slot with knots={self.knots} "
                              "(waypoints need knots >= 1, other kinds knots = 0)")

    @property
    def fields(self) -> tuple[str, ...]:
        """The names of the slot's parameters after ``{f}__{j}__``, in variable order."""
        if self.kind == "waypoints":
            return (*(f"times[{i + 1}]" for i in range(self.knots)),
                    *(f"points[{i + 1}]" for i in range(self.knots)))
        return TERM_FIELDS[self.kind]

    def holds(self, term: Term) -> bool:
        """Whether ``term`` can be put in this slot."""
        slot = slot_of(term)
        return slot.kind == self.kind and slot.knots <= self.knots


#: A function's layout: its slots, in the order their terms are added.
FunctionLayout = tuple[TermSlot, ...]


def slot_of(term: Term) -> TermSlot:
    """The slot that holds exactly ``term``."""
    if isinstance(term, Waypoints):
        return TermSlot("waypoints", len(term.times))
    kinds = {Step: "step", Ramp: "ramp", Sine: "sine"}
    if type(term) not in kinds:
        raise ExportError(f"source FMU: {term!r} is not a step, ramp, sine or waypoints term")
    return TermSlot(kinds[type(term)])


def function_layout(function: TimeFunction) -> FunctionLayout:
    """The exact layout of ``function``: one slot per term, in order."""
    return tuple(slot_of(term) for term in function.terms)


def placement(function: TimeFunction, layout: FunctionLayout, *, where: str) -> list[int]:
    """The slot of each term of ``function`` in ``layout`` (the earliest that holds it).

    Raises
    ------
    ExportError
        When the terms do not fit; names ``where`` (the function's scenario key).

    """
    slots: list[int] = []
    j = 0
    for term in function.terms:
        while j < len(layout) and not layout[j].holds(term):
            j += 1
        if j == len(layout):
            raise ExportError(
                f"{where}: the terms {_kinds(function_layout(function))} do not fit the "
                f"FMU's layout {_kinds(layout)} (each term needs a later slot of its kind, "
                "waypoints with at least its knots)")
        slots.append(j)
        j += 1
    return slots


def _kinds(layout: Sequence[TermSlot]) -> list[str]:
    return [s.kind if s.kind != "waypoints" else f"waypoints({s.knots})" for s in layout]


def term_values(term: Term | None, slot: TermSlot) -> tuple[float, ...]:
    """The slot's parameter values for ``term`` (None: the unused slot, adding nothing)."""
    if term is None:
        if slot.kind == "waypoints":
            return (*(float(i) for i in range(slot.knots)), *([0.0] * slot.knots))
        return _UNUSED[slot.kind]
    if not isinstance(term, Waypoints):  # None (duration, stop): never, +inf
        return tuple(math.inf if (value := getattr(term, field_)) is None else value
                     for field_ in TERM_FIELDS[slot.kind])
    times, points = list(term.times), list(term.points)
    last = times[-1]
    for i in range(1, slot.knots - len(term.times) + 1):  # hold the last point
        times.append(last + i * max(1.0, abs(last)))
        points.append(points[-1])
    return (*times, *points)


def function_parameters(function: TimeFunction, layout: FunctionLayout, *, name: str,
                        where: str) -> dict[str, float]:
    """The parameter values that make function ``name`` of an FMU equal to ``function``.

    Parameters
    ----------
    function : TimeFunction
        The terms.
    layout : FunctionLayout
        The FMU's layout of that function.
    name : str
        The function's name in the FMU (``x``, ``u1``, ...).
    where : str
        The scenario key of the function, for messages.

    Returns
    -------
    dict of str to float
        ``{name}__{j}__{field}`` -> value for every slot of the layout.

    Raises
    ------
    ExportError
        When the terms do not fit the layout, or a value is out of the FMU's range.

    """
    slots = placement(function, layout, where=where)
    terms: list[Term | None] = [None] * len(layout)
    for i, (term, j) in enumerate(zip(function.terms, slots, strict=True)):
        _check_term(term, where=f"{where}[{i}]")
        terms[j] = term
    values: dict[str, float] = {}
    for j, (slot, held) in enumerate(zip(layout, terms, strict=True)):
        for field_, value in zip(slot.fields, term_values(held, slot), strict=True):
            values[f"{name}__{j + 1}__{field_}"] = float(value)
    return values


def _check_term(term: Term, *, where: str) -> None:
    """The ranges the FMU checks, refused here first with the scenario key."""
    if isinstance(term, Waypoints):
        for key in ("times", "points"):
            if not all(math.isfinite(v) for v in getattr(term, key)):
                raise ExportError(f"{where}.{key}: must be finite, got {getattr(term, key)}")
        return
    for field_ in TERM_FIELDS[slot_of(term).kind]:
        raw = getattr(term, field_)
        if raw is None:
            continue
        value = float(raw)
        if field_ in TIME_FIELDS:
            ok = not math.isnan(value) and value != -math.inf
        else:
            ok = math.isfinite(value)
        if field_ in ("duration", "omega"):
            ok = ok and value >= 0.0
        if isinstance(term, Ramp) and field_ == "stop":
            ok = ok and value >= term.start
        if not ok:
            raise ExportError(f"{where}.{field_}: {value!r} is outside what the FMU carries "
                              f"({_RANGES.get(field_, 'finite')})")


_RANGES = {"start": "a time: finite or +inf", "duration": ">= 0, or +inf",
           "stop": ">= start, or +inf", "omega": "finite and >= 0"}
