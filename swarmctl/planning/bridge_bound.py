"""The whole-map bound that counts the way back out of dead ends (bound 4 of
:mod:`swarmctl.planning.oracle`).

A *bridge* of the move graph (cells, allowed moves) is a move whose removal disconnects the
map: in a one-cell corridor every move is one. A bridge is *required* when, on its side with no
start cell, some reachable cell ``x`` has its whole ``S(x)`` (the cells it is seen from): some
UAV must cross it, and cross back unless its path ends beyond it. Moves along different edges
are different moves, so with ``B`` required bridges and ``D`` the most required bridges
between a cell and the starts, the fleet's paths total at least ``2 B - n D`` moves (each UAV
ends beyond at most ``D`` of them) and the longest is at least ``ceil((2 B - n D) / n)``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix

from swarmctl.wire.grid import ACTIONS, move_allowed


def bridge_bound(
    blocked: np.ndarray,
    reach: np.ndarray,
    starts: list[tuple[int, int]],
    seen_from: dict[int, list[int]],
) -> int:
    """``ceil((2 B - n D) / n)`` (0 when negative); ``seen_from[x]`` = flat cells of ``S(x)``."""
    rows, cols = blocked.shape
    cells = np.flatnonzero(reach.reshape(-1))
    if cells.size == 0:
        return 0
    pre, size, bridges = _bridges(blocked, reach, starts[0])
    if len(pre) != cells.size:  # starts in several components: no bound from this argument
        return 0
    # incidence of S(x) in preorder positions, one row per reachable cell x
    xs = [x for x in cells.tolist() if seen_from.get(x)]
    indptr, indices = [0], []
    for x in xs:
        indices.extend(pre[c] for c in seen_from[x])
        indptr.append(len(indices))
    incidence = csr_matrix(
        (np.ones(len(indices)), np.array(indices), np.array(indptr)), shape=(len(xs), cells.size)
    )
    set_sizes = np.diff(np.array(indptr))
    start_pre = np.array([pre[s[0] * cols + s[1]] for s in starts])
    depth = np.zeros(cells.size + 1, dtype=np.int64)  # difference array over preorder
    required = 0
    for child in bridges:
        a, b = pre[child], pre[child] + size[child]
        inside = np.zeros(cells.size)
        inside[a:b] = 1.0
        counts = incidence @ inside
        if ((start_pre >= a) & (start_pre < b)).any():  # the far side is the rest of the map
            if not (counts == 0).any():
                continue
            depth[0] += 1
            depth[a] -= 1
            depth[b] += 1
        else:
            if not (counts == set_sizes).any():
                continue
            depth[a] += 1
            depth[b] -= 1
        required += 1
    deepest = int(np.cumsum(depth)[:-1].max())
    n = len(starts)
    return max(0, math.ceil((2 * required - n * deepest) / n))


def _bridges(
    blocked: np.ndarray, reach: np.ndarray, root: tuple[int, int]
) -> tuple[dict[int, int], dict[int, int], list[int]]:
    """Iterative Tarjan over the move graph from ``root``: preorder position and subtree size of
    every reachable flat cell, and the child end of every bridge of the DFS tree."""
    rows, cols = blocked.shape

    def neighbours(u: int) -> list[int]:
        r, c = divmod(u, cols)
        out = []
        for dr, dc in ACTIONS[1:]:
            b = (r + dr, c + dc)
            if move_allowed(blocked, (r, c), b):
                out.append(b[0] * cols + b[1])
        return out

    start = root[0] * cols + root[1]
    pre: dict[int, int] = {start: 0}
    low: dict[int, int] = {start: 0}
    size: dict[int, int] = {}
    parent: dict[int, int] = {start: -1}
    bridges: list[int] = []
    stack = [(start, iter(neighbours(start)))]
    while stack:
        u, it = stack[-1]
        advanced = False
        for v in it:
            if v not in pre:
                pre[v] = low[v] = len(pre)
                parent[v] = u
                stack.append((v, iter(neighbours(v))))
                advanced = True
                break
            if v != parent[u]:
                low[u] = min(low[u], pre[v])
        if advanced:
            continue
        stack.pop()
        size[u] = len(pre) - pre[u]  # preorder is contiguous over a finished subtree
        p = parent[u]
        if p >= 0:
            low[p] = min(low[p], low[u])
            if low[u] > pre[p]:
                bridges.append(u)
    return pre, size, bridges
