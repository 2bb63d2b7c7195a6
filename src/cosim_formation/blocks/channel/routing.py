"""Least-delay routing for the ``"shortest"`` relay policy.

For each tracked origin, the path of least total delay (in base steps) over the links
that are up: Dijkstra from the origin, ties to the direct link. A receiver takes an
origin's samples only from its predecessor on that path, and a node forwards them only
to the nodes it is the predecessor of.
"""

from __future__ import annotations

import heapq
import math

import numpy as np


def least_delay_predecessors(n: int, origin: int, senders: np.ndarray,
                             receivers: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """Dijkstra from ``origin``: each node's previous hop on a least-delay path.

    Parameters
    ----------
    n : int
        Number of nodes.
    origin : int
        The source node.
    senders, receivers, steps : ndarray, shape (n_links,)
        The links that are up and their delays (base steps, >= 1).

    Returns
    -------
    ndarray, shape (n,)
        The predecessor of each node (-1 for the origin and for nodes it cannot reach).
        Ties go to the direct link from the origin, then to the relay found first.

    """
    out: list[list[tuple[int, int]]] = [[] for _ in range(n)]
    for s, r, d in zip(senders.tolist(), receivers.tolist(), steps.tolist(), strict=True):
        out[s].append((r, d))
    dist = [math.inf] * n
    pred = [-1] * n
    dist[origin] = 0
    heap = [(0, origin)]
    done = [False] * n
    while heap:
        d_u, u = heapq.heappop(heap)
        if done[u]:
            continue
        done[u] = True
        for v, d in out[u]:
            nd = d_u + d
            if v != origin and (nd < dist[v] or (nd == dist[v] and u == origin
                                                 and pred[v] != origin)):
                dist[v] = nd
                pred[v] = u
                heapq.heappush(heap, (nd, v))
    return np.asarray(pred, dtype=np.int64)


def accept_from(out: np.ndarray, tracked: np.ndarray, *, senders: np.ndarray,
                receivers: np.ndarray, steps: np.ndarray) -> None:
    """Write each node's predecessor towards every tracked origin into ``out``.

    Parameters
    ----------
    out : ndarray, shape (n_nodes, n_tracked), int64
        Overwritten: ``out[node, o]`` is the node ``node`` takes origin ``tracked[o]``'s
        samples from (-1: none).
    tracked : ndarray, shape (n_tracked,)
        The tracked origins' node indices.
    senders, receivers, steps : ndarray, shape (n_up,)
        The links that are up and their delays for the streams routed (base steps).

    """
    out.fill(-1)
    for o, origin in enumerate(tracked.tolist()):
        out[:, o] = least_delay_predecessors(out.shape[0], origin, senders, receivers, steps)
