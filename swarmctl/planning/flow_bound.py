"""The whole-map bound of a covering flow (bound 5 of :mod:`swarmctl.planning.oracle`).

On a static map a reachable cell ``x`` that no start sees is first seen when some UAV makes a
move ``c -> c'`` with ``x`` in ``new(c -> c') = vis(c') \\ vis(c)``: what the UAV saw at ``c``
is known already, and a hold shows nothing new. So the moves the fleet makes, counted with
repetition, cover every such ``x`` by their ``new`` sets, and they form ``n`` walks from the
starts: at every cell the moves out minus the moves in equal the UAVs that start there minus
those that end there. The least number of moves of the linear relaxation of that (a covering
flow: move counts ``y >= 0``, ends ``t >= 0``) is therefore at most the fleet's total moves,
and the longest walk at least ``1/n`` of it.

Where the other bounds see one street or one room at a time, this one prices the whole map:
both lanes of a street seen in one pass, the way into a room and back out, a dead end's
corridor walked twice unless a walk ends in it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linprog
from scipy.sparse import csr_matrix, hstack, identity

from swarmctl.planning.compiled import allowed_moves
from swarmctl.wire.grid import ACTIONS

if TYPE_CHECKING:
    from swarmctl.planning.oracle import SeenFrom

#: maps with more moves than this get no bound from this argument (the LP would take seconds)
MAX_MOVES = 200_000
#: the LP's optimum is taken this much lower before rounding up (solver tolerance)
SLACK = 1e-6


def flow_bound(seen: SeenFrom, n_agents: int) -> int:
    """``ceil(LP / n)`` (see the module docstring), 0 when the LP is too large or fails."""
    cols = seen.cols
    reach = np.flatnonzero(seen.reach.reshape(-1))
    if reach.size == 0 or n_agents <= 0:
        return 0
    tail, head = _moves(seen, reach)
    if tail.size == 0 or tail.size > MAX_MOVES:
        return 0
    node = np.full(seen.blocked.size, -1, dtype=np.int64)
    node[reach] = np.arange(reach.size)
    need = np.flatnonzero(seen.first[reach] > 0)  # rows of reach no start sees
    row = np.full(seen.blocked.size, -1, dtype=np.int64)
    row[reach[need]] = np.arange(need.size)
    cover_rows: list[int] = []
    cover_cols: list[int] = []
    vis = {c: set(v.tolist()) for c, v in seen.vis.items()}
    for e, (u, v) in enumerate(zip(tail.tolist(), head.tolist(), strict=True)):
        for x in vis[v] - vis[u]:
            if row[x] >= 0:
                cover_rows.append(int(row[x]))
                cover_cols.append(e)
    moves, cells = tail.size, reach.size
    cover = csr_matrix(
        (np.ones(len(cover_rows)), (cover_rows, cover_cols)), shape=(need.size, moves)
    )
    # out - in + ends = starts, per reachable cell
    edge = np.arange(moves)
    out_minus_in = csr_matrix(
        (np.r_[np.ones(moves), -np.ones(moves)], (np.r_[node[tail], node[head]], np.r_[edge, edge])),
        shape=(cells, moves),
    )
    starts = np.zeros(cells)
    for r, c in seen.starts:
        starts[node[r * cols + c]] += 1
    result = linprog(
        np.r_[np.ones(moves), np.zeros(cells)],
        A_ub=hstack([-cover, csr_matrix((need.size, cells))]).tocsr(),
        b_ub=-np.ones(need.size),
        A_eq=hstack([out_minus_in, identity(cells)]).tocsr(),
        b_eq=starts,
        bounds=(0, None),
        method="highs",
    )
    if result.status != 0:
        return 0
    return max(0, math.ceil(result.fun / n_agents - SLACK))


def _moves(seen: SeenFrom, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every admissible move between reachable cells: its flat tail and head cells."""
    rows, cols = seen.blocked.shape
    ok = allowed_moves(seen.passable).reshape(rows * cols, 8)
    tails, heads = [], []
    inside = seen.reach.reshape(-1)
    for k, (dr, dc) in enumerate(ACTIONS[1:]):
        u = reach[ok[reach, k]]
        v = u + dr * cols + dc
        keep = inside[v]
        tails.append(u[keep])
        heads.append(v[keep])
    return np.concatenate(tails), np.concatenate(heads)
