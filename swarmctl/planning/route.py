"""Each UAV's clusters ordered as a route, the fleet's longest route kept short (min-max).

TARE (Cao et al. 2021) plans one global tour through the exploration sub-spaces so that a
robot does not leave a pocket behind for a long way back; with several UAVs the clusters are
split between them and the longest route (the fleet's makespan, since the map is explored
when the last UAV is done) is what to keep short. Exact min-max routing is NP-hard, so the
routes are built greedily as the multi-vehicle routing literature does: each UAV's first
cluster by the optimal one-to-one assignment (Hungarian) of start costs, then the other
clusters one at a time by min-max cheapest insertion (the cluster and the place in a route
that give the shortest resulting route), then 2-opt on every route (reversing a stretch when
that shortens it). Routes are open paths: a UAV does not come back.

Pure numpy over cost matrices, deterministic (ties to the lowest index).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.optimize import linear_sum_assignment

#: larger than any route
UNREACHABLE = 1e9


def plan_routes(
    start: np.ndarray,
    between: np.ndarray,
    service: np.ndarray,
    first: Sequence[int] = (),
) -> list[list[int]]:
    """Cluster indices in visiting order per agent.

    ``start[a, k]``: steps from agent ``a`` to cluster ``k``; ``between[k, l]``: steps between
    clusters (symmetric); ``service[k]``: steps spent at cluster ``k``; ``first[a]``: a cluster
    the agent is committed to visit first, or -1 (hysteresis: it keeps its target). Costs of
    ``UNREACHABLE`` or more mark what cannot be reached; such a cluster is left out of every
    route. Clusters are not shared: an agent gets none when there are fewer clusters than
    agents and the others are nearer (the caller assigns it to help).
    """
    n_agents, n_clusters = start.shape
    routes: list[list[int]] = [[] for _ in range(n_agents)]
    length = np.zeros(n_agents)
    free = np.ones(n_clusters, dtype=bool)
    fixed = [False] * n_agents  # the first stop is the committed one: nothing goes before it
    for a, k in enumerate(first):
        if k >= 0 and free[k] and start[a, k] < UNREACHABLE:
            fixed[a] = True
            routes[a].append(k)
            length[a] = start[a, k] + service[k]
            free[k] = False
    seeds = [a for a in range(n_agents) if not routes[a]]
    open_k = np.flatnonzero(free)
    if seeds and open_k.size:
        rows, cols = linear_sum_assignment(start[np.ix_(seeds, open_k)])
        for r, c in zip(rows.tolist(), cols.tolist(), strict=True):
            a, k = seeds[r], int(open_k[c])
            if start[a, k] < UNREACHABLE:
                routes[a].append(k)
                length[a] = start[a, k] + service[k]
                free[k] = False
    # per agent: the cheapest insertion of every cluster (added length, position)
    added = np.full((n_agents, n_clusters), np.inf)
    where = np.zeros((n_agents, n_clusters), dtype=np.int64)
    for a in range(n_agents):
        added[a], where[a] = _insertions(start[a], between, routes[a], fixed[a])
    reach = (start < UNREACHABLE).any(axis=0)
    free &= reach
    while free.any():
        # the insertion that leaves the receiving route shortest, before the time spent at
        # the cluster itself (which every route would spend)
        total = np.where(free[None, :], length[:, None] + added, np.inf)
        a, k = np.unravel_index(int(np.argmin(total)), total.shape)
        if not np.isfinite(total[a, k]) or added[a, k] >= UNREACHABLE:
            break  # what is left is reachable by no route (not connected in ``between``)
        a, k = int(a), int(k)
        routes[a].insert(int(where[a, k]), k)
        length[a] = total[a, k] + service[k]
        free[k] = False
        added[a], where[a] = _insertions(start[a], between, routes[a], fixed[a])
    for a in range(n_agents):
        routes[a] = two_opt(start[a], between, routes[a], fixed[a])
    return routes


def _insertions(
    start: np.ndarray, between: np.ndarray, route: list[int], fixed: bool
) -> tuple[np.ndarray, np.ndarray]:
    """For every cluster, the least travel added by inserting it into ``route`` and where
    (index in the route); not before the first cluster when that one is ``fixed``."""
    if not route:
        return start.copy(), np.zeros(start.size, dtype=np.int64)
    stops = np.asarray(route)
    # position i = between stop i-1 (the start for i = 0) and stop i; len(route) = the end
    prev = np.vstack([start[None, :], between[stops]])  # (m+1, K): from the stop before
    nxt = np.vstack([between[stops], np.zeros((1, start.size))])  # to the stop after
    old = np.concatenate([[start[stops[0]]], between[stops[:-1], stops[1:]], [0.0]])
    cost = prev + nxt - old[:, None]
    if fixed:
        cost[0] = np.inf
    where = np.argmin(cost, axis=0)
    return cost[where, np.arange(start.size)], where


def two_opt(start: np.ndarray, between: np.ndarray, route: list[int], fixed: bool) -> list[int]:
    """``route`` with the stretch whose reversal shortens it most reversed, again while one
    does (at most the route's length squared times); the first stop stays when ``fixed``."""
    m = len(route)
    if m < 2:
        return list(route)
    order = np.asarray(route)
    lo = 2 if fixed else 1
    i, j = np.triu_indices(m + 1, 1)  # reverse positions i..j (stops are 1..m, 0 the start)
    keep = i >= lo
    i, j = i[keep], j[keep]
    for _ in range(m * m):
        # node distances: 0 = the agent, 1..m = the stops in order, m+1 = the open end
        dist = np.zeros((m + 2, m + 2))
        dist[0, 1 : m + 1] = start[order]
        dist[1 : m + 1, 0] = start[order]
        dist[1 : m + 1, 1 : m + 1] = between[np.ix_(order, order)]
        gain = dist[i - 1, i] + dist[j, j + 1] - dist[i - 1, j] - dist[i, j + 1]
        if gain.size == 0 or gain.max() <= 1e-9:
            break
        best = int(np.argmax(gain))
        a, b = int(i[best]) - 1, int(j[best])  # stops a..b-1 as indices into ``order``
        order = np.concatenate([order[:a], order[a:b][::-1], order[b:]])
    return order.tolist()
