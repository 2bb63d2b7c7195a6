"""Array evaluation of many stateless blocks of one kind: banks, chosen by the schedule.

A formation of N vehicles has N motor mixers, N input and N output disturbances, each a
Python call of a few numpy operations per step. A block class that can be evaluated for
many instances at once offers

- ``bank_key`` (instance attribute): equal keys may share a bank (None: never);
- ``make_bank(members)`` (class method): a callable ``f(t)`` doing every member's
  :meth:`~cosim_formation.master.block.Block.output` at once, with exactly the values
  each member would write, or None when it cannot (e.g. ports not equally spaced).

:func:`fuse_banks` is the master's hook on its per-residue output lists. For each set of
due members of one key (at least :data:`MIN_BANK`, none of them stateful) it finds a place
in the feedthrough order where the bank may run: after every block that writes an input of
a member in this phase, and before every block that reads a member's output through a
feedthrough input (readers in the update phase see the phase's final values anyway). If
there is such a place, the members' calls are replaced by the bank's there; otherwise they
stay as they are. The values written are the same, so every result is unchanged.
``COSIM_FORMATION_BANKS=off`` keeps every block's own call.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import Any

from cosim_formation.master.diagram import Wiring

#: fewest due members for a bank to replace their calls
MIN_BANK = 6  # measured: 3 mixers cost more as a bank than alone, 10 less
#: environment variable: "off" keeps every block's own call (the tested reference)
ENV = "COSIM_FORMATION_BANKS"


def enabled() -> bool:
    """False when ``COSIM_FORMATION_BANKS=off`` (or ``0``)."""
    return os.environ.get(ENV, "").strip().lower() not in ("off", "0")


class Bank:
    """The owner of a bank call in the master's lists (for error messages)."""

    def __init__(self, call: Callable[[float], None], members: Sequence[Any]) -> None:
        self.output = call
        self.members = list(members)
        self.name = self.members[0].name


def _key(block: Any) -> object:
    if block.stateful:
        return None
    return getattr(block, "bank_key", None)


def _fuse_one(calls: list, owners: list, members: list, wiring: Wiring,
              make: Callable[[list], Bank | None]) -> bool:
    """Replace ``members``' calls in place by their bank's; False when there is no place."""
    names = {m.name for m in members}
    by_name = {b.name: b for b in wiring.blocks}
    where: dict[str, int] = {}
    for i, owner in enumerate(owners):
        for member in getattr(owner, "members", [owner]):
            where[member.name] = i
    after = -1  # the bank must come after this index
    before = len(calls)  # ... and at or before this one
    for dst, src in wiring.sources.items():
        if dst.block in names:
            if src.block in names:
                return False  # a member reads another: not one array operation
            after = max(after, where.get(src.block, -1))
        elif (src.block in names and dst.block in where
              and dst.port in by_name[dst.block].feedthrough):  # the reader, not its bank
            before = min(before, where[dst.block])
    slot = after + 1
    if slot > before:
        return False
    bank = make(members)
    if bank is None:
        return False
    member_slots = {where[n] for n in names}
    keep = [(c, o) for i, (c, o) in enumerate(zip(calls, owners, strict=True))
            if i not in member_slots]
    slot -= sum(1 for i in member_slots if i < slot)  # the place without the members
    keep.insert(slot, (bank.output, bank))
    calls[:] = [c for c, _ in keep]
    owners[:] = [o for _, o in keep]
    return True


def fuse_banks(outs: list[list], out_owner: list[list], wiring: Wiring
               ) -> tuple[list[list], list[list]]:
    """Replace the due members' output calls of each residue by bank calls.

    Parameters
    ----------
    outs, out_owner : list of list
        Per residue: the output calls in feedthrough order and their blocks.
    wiring : Wiring
        The checked diagram (the source of every input).

    Returns
    -------
    outs, out_owner
        New lists (the given ones are not changed); the same when banks are off.

    """
    if not enabled():
        return outs, out_owner
    made: dict[tuple[int, ...], Bank | None] = {}

    def make(members: list) -> Bank | None:
        ident = tuple(id(m) for m in members)
        if ident not in made:  # the same members at another residue: the same bank
            call = type(members[0]).make_bank(members)
            made[ident] = None if call is None else Bank(call, members)
        return made[ident]

    new_outs, new_owners = [], []
    for calls, owners in zip(outs, out_owner, strict=True):
        calls, owners = list(calls), list(owners)
        groups: dict[object, list[Any]] = {}
        for owner in owners:
            key = _key(owner)
            if key is not None:
                groups.setdefault(key, []).append(owner)
        for members in groups.values():
            if len(members) >= MIN_BANK:
                _fuse_one(calls, owners, members, wiring, make)
        new_outs.append(calls)
        new_owners.append(owners)
    return new_outs, new_owners
