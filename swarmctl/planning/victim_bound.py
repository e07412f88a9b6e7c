"""The exact optimum of the victim-search relaxation (:mod:`swarmctl.planning.oracle`).

UAVs know the map, start at their start cells, ignore each other, and find victim ``v`` by
standing on any cell of its set ``S(v)``. For UAV ``a`` and victim subset ``T``,
``cost_a(T)`` is its shortest walk from its start that stands on a cell of every ``S(v)``,
``v`` in ``T`` (an open path: the mission ends at the last find), computed by dynamic
programming over (subset, last cell) with BFS distances between the candidate cells (a walk
through ``S(w)`` on the way is the same length as stopping there, so the order search covers
it). The fleet's optimum is ``min`` over splits of the victims among the UAVs of
``max_a cost_a(T_a)``, another dynamic program over subsets.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.wire.grid import Cell

#: exact up to this many victims (2^k subsets, 3^k for the split over UAVs)
EXACT_VICTIMS = 8


def victim_relaxation(
    passable: np.ndarray, starts: Sequence[Cell], sets: Sequence[list[Cell]]
) -> int:
    """Steps of the relaxation's optimum; ``sets[v]`` = cells victim ``v`` is seen from."""
    k = len(sets)
    cells = sorted({c for s in sets for c in s})
    index = {c: i for i, c in enumerate(cells)}
    big = np.iinfo(np.int64).max // 4
    dist = np.empty((len(cells), len(cells)), dtype=np.int64)
    for i, c in enumerate(cells):
        field = distance_field(passable, [c])
        row = np.array([field[x] for x in cells], dtype=np.int64)
        dist[i] = np.where(row == UNREACHABLE, big, row)
    members = [np.array([index[c] for c in s]) for s in sets]
    full = 1 << k
    per_agent = []
    for start in starts:
        field = distance_field(passable, [start])
        from_start = np.array([field[x] for x in cells], dtype=np.int64)
        from_start = np.where(from_start == UNREACHABLE, big, from_start)
        per_agent.append(_walk_costs(from_start, dist, members, full, big))
    return int(_split(per_agent, full))


def _walk_costs(
    from_start: np.ndarray, dist: np.ndarray, members: list[np.ndarray], full: int, big: int
) -> np.ndarray:
    """``cost[T]``: shortest walk from the start standing on a cell of every ``S(v)``, v in T."""
    n = dist.shape[0]
    k = len(members)
    best = np.full((full, n), big, dtype=np.int64)  # best[T, c]: walk covering T, ending at c
    for v in range(k):
        best[1 << v, members[v]] = from_start[members[v]]
    cost = np.full(full, big, dtype=np.int64)
    cost[0] = 0
    for mask in range(1, full):
        row = best[mask]
        if row.min() >= big:
            continue
        cost[mask] = row.min()
        reach = (row[:, None] + dist).min(axis=0)  # shortest walk covering mask, then to c
        for v in range(k):
            if mask & (1 << v):
                continue
            nxt = mask | (1 << v)
            m = members[v]
            best[nxt, m] = np.minimum(best[nxt, m], reach[m])
    # a walk covering T covers every subset of T: cost is monotone (fills unreachable masks)
    for v in range(k):
        bit = 1 << v
        for mask in range(full):
            if mask & bit:
                cost[mask ^ bit] = min(cost[mask ^ bit], cost[mask])
    return cost


def _split(per_agent: list[np.ndarray], full: int) -> int:
    """``min`` over splits of all victims among the agents of the longest agent's cost."""
    best = per_agent[0].copy()  # best[T]: fleet so far covers T, longest walk
    for cost in per_agent[1:]:
        nxt = best.copy()
        for mask in range(full):
            sub = mask
            while sub:
                value = max(best[mask ^ sub], cost[sub])
                if value < nxt[mask]:
                    nxt[mask] = value
                sub = (sub - 1) & mask
        best = nxt
    return int(best[full - 1])
