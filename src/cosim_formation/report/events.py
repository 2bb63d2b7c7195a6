"""The events of a flight that the figures mark: switches, links, relays, disturbances.

Most events come from the scenario (geometry switches, link down windows, input and output
disturbances). When the relay takes over is not in the scenario: the flight metrics find
it at every step (:class:`~cosim_formation.metrics.FlightMetrics`). While a follower's
direct link from the leader is down, nothing reaches it on that link (a packet whose
arrival falls in a down window is dropped too), so the first step at which the age of its
leader data grows by less than the time step is the step at which a newer sample came in
through a relay.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from cosim_formation.report.record import FlightRecord

#: event kinds in the order of the legends
KINDS = ("geometry switch", "link down", "relay takes over", "input disturbance",
         "output disturbance")


@dataclass(frozen=True)
class Event:
    """One event of a flight.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    start : float
        When it starts, s.
    end : float or None
        When it ends, s (None: an instant, or a step that lasts to the end of the run).
    label : str
        What happened, e.g. ``"leader->follower1 down"``.
    vehicles : tuple of str
        The vehicles it concerns (empty: all).

    """

    kind: str
    start: float
    end: float | None
    label: str
    vehicles: tuple[str, ...] = ()


def flight_events(sc: Any, record: FlightRecord, relay: Iterable[dict[str, Any]] = ()
                  ) -> list[Event]:
    """Every event of a flight: what the scenario states, and when the relay took over.

    Parameters
    ----------
    sc : cosim_formation.scenario.schema.Scenario
        The scenario (not imported here: the scenario package imports this one): its
        geometry switches, link down windows (one without an end ends at the stop time)
        and disturbances.
    record : FlightRecord
        The run; events after its last recorded time are left out (a run that stopped
        early).
    relay : iterable of dict
        Per down window of a link from the leader: ``follower`` and ``time`` (s, None when
        nothing came through a relay), as summary.json's ``relay_takeover``
        (:class:`~cosim_formation.metrics.FlightMetrics`, from every step): one ``relay
        takes over`` instant per down window in which relayed data arrived.

    Returns
    -------
    list of Event
        Sorted by start time, then by kind in the order of :data:`KINDS`.

    """
    stop = sc.simulation.stop_time
    events = [Event("geometry switch", s.time, None, "geometry switch")
              for s in sc.formation.switches]
    for link in sc.links:
        for w in link.down:
            end = stop if w.end is None else min(w.end, stop)
            events.append(Event("link down", w.start, end,
                                f"{link.sender}->{link.receiver} down",
                                (link.sender, link.receiver)))
    for kind, items, n in (("input disturbance", sc.disturbances.input, 4),
                           ("output disturbance", sc.disturbances.output, 3)):
        for d in items:  # a start and a duration for all n channels, or one per channel
            starts = d.start if isinstance(d.start, list) else [d.start] * n
            durations = d.duration if isinstance(d.duration, list) else [d.duration] * n
            windows = {(s, None if length is None else s + length) for s, length, value
                       in zip(starts, durations, d.value, strict=True) if value != 0.0}
            for start, end in sorted(windows, key=lambda w: (w[0], w[1] or math.inf)):
                events.append(Event(kind, start, end, f"{kind} on {d.vehicle}", (d.vehicle,)))
    events += [Event("relay takes over", float(r["time"]), None,
                     f"{r['follower']}: relayed leader data", (r["follower"],))
               for r in relay if r["time"] is not None]
    last = float(record.time[-1]) if len(record) else -math.inf
    return sorted((e for e in events if e.start <= last + 1e-9),
                  key=lambda e: (e.start, KINDS.index(e.kind)))
