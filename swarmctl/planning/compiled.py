"""Breadth-first trees in compiled code (``scipy.sparse.csgraph``), equal to :func:`paths.search`.

``breadth_first_order`` visits a node's CSR entries in their stored order and marks a node when
it is first pushed, like :func:`paths.search`; with each cell's eight move slots stored in
``grid.ACTIONS`` order it yields the same order and the same parents, ties included, so the
planners' decisions do not depend on which of the two ran.

Layout (fixed, so a map change only rewrites slots): cell ``u`` owns slots ``8u .. 8u+7``; a
slot holds the neighbour of that action when the move is allowed (neighbour passable, both side
cells passable for a diagonal, as :func:`grid.move_allowed`) and ``u`` itself otherwise (a self
loop, which a BFS skips). Node ``N = rows * cols`` is a super-source whose slots hold a query's
sources, so a multi-source search is one single-source BFS.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Sequence
from functools import lru_cache

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order

from swarmctl.grid import ACTIONS

#: the four edge directions in ``GridGraph.faces`` order (N, E, S, W) and their opposites
_FACES = tuple(d for d in ACTIONS[1:] if not (d[0] and d[1]))
_UNREACHED = np.iinfo(np.int64).max // 8
_OPPOSITE = np.array([_FACES.index((-dr, -dc)) for dr, dc in _FACES], dtype=np.int64)


@lru_cache(maxsize=16)
def _layout(shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per shape: the slot targets of every move ``(rows, cols, 8)``, whether it stays in the
    map, and the ``(N, 4)`` face neighbours (``N`` where off the map)."""
    rows, cols = shape
    flat = np.arange(rows * cols, dtype=np.int64).reshape(rows, cols)
    r, c = np.divmod(flat, cols)
    target = np.empty((rows, cols, 8), dtype=np.int64)
    inside = np.empty((rows, cols, 8), dtype=bool)
    for k, (dr, dc) in enumerate(ACTIONS[1:]):
        inside[:, :, k] = (0 <= r + dr) & (r + dr < rows) & (0 <= c + dc) & (c + dc < cols)
        target[:, :, k] = np.where(inside[:, :, k], flat + dr * cols + dc, flat)
    faces = np.full((rows * cols, 4), rows * cols, dtype=np.int64)
    for j, (dr, dc) in enumerate(_FACES):
        k = ACTIONS.index((dr, dc)) - 1
        ok = inside[:, :, k].reshape(-1)
        faces[ok, j] = target[:, :, k].reshape(-1)[ok]
    for a in (target, inside, faces):
        a.setflags(write=False)
    return target, inside, faces


def allowed_moves(passable: np.ndarray) -> np.ndarray:
    """``(rows, cols, 8)`` bool: the move of each action (1..8) from each cell is allowed on
    ``passable`` (target passable, no cut corner), whatever the cell itself is."""
    rows, cols = passable.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = passable
    ok = np.empty((rows, cols, 8), dtype=bool)
    for k, (dr, dc) in enumerate(ACTIONS[1:]):
        m = pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
        if dr and dc:
            m = m & pad[1 + dr : 1 + dr + rows, 1 : 1 + cols]
            m = m & pad[1 : 1 + rows, 1 + dc : 1 + dc + cols]
        ok[:, :, k] = m
    return ok


class CompiledGrid:
    """The move slots of one map shape and breadth-first trees over the loaded map."""

    def __init__(self, shape: tuple[int, int], source_slots: int = 64) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.size = self.shape[0] * self.shape[1]
        self._target, self._inside, self.faces = _layout(self.shape)
        self._self = np.broadcast_to(
            np.arange(self.size, dtype=np.int64).reshape(*self.shape, 1), self._target.shape
        )
        self._matrix = self._new_matrix(source_slots)

    def _new_matrix(self, source_slots: int) -> csr_matrix:
        n = self.size
        indptr = np.arange(0, 8 * (n + 1) + 1, 8, dtype=np.int64)
        indptr[-1] = 8 * n + source_slots
        indices = np.full(8 * n + source_slots, n, dtype=np.int64)
        indices[: 8 * n] = self._self.reshape(-1)
        old = getattr(self, "_matrix", None)
        if old is not None:
            indices[: 8 * n] = old.indices[: 8 * n]
        data = np.ones(indices.size)
        matrix = csr_matrix((data, indices, indptr), shape=(n + 1, n + 1))
        self._slots = matrix.indices  # the matrix's own array: written in place
        return matrix

    def load(self, passable: np.ndarray) -> None:
        """Rewrite every cell's slots for the ``(rows, cols)`` bool map ``passable``."""
        ok = allowed_moves(passable)
        self._slots[: 8 * self.size] = np.where(ok, self._target, self._self).reshape(-1)

    def tree(self, sources: Sequence[int], avoid: Iterable[int] = ()) -> Tree:
        """BFS from ``sources`` (in order) that never enters a cell of ``avoid``."""
        n = self.size
        if len(sources) > self._slots.size - 8 * n:
            self._matrix = self._new_matrix(2 * len(sources))
        slots = self._slots
        tail = slots[8 * n :]
        tail[:] = n
        tail[: len(sources)] = sources
        blocked_slots = self._cut(avoid)
        try:
            order, pred = breadth_first_order(self._matrix, n, True, True)
        finally:
            for slot, cell in blocked_slots:
                slots[slot] = cell
        return Tree(order[1:].astype(np.int64), pred.astype(np.int64), n)

    def _cut(self, avoid: Iterable[int]) -> list[tuple[int, int]]:
        """Turn every move into a cell of ``avoid`` into a self loop; returns what to undo."""
        undo = []
        slots = self._slots
        cols = self.shape[1]
        for x in avoid:
            r, c = divmod(int(x), cols)
            for k, (dr, dc) in enumerate(ACTIONS[1:]):
                ur, uc = r - dr, c - dc
                if 0 <= ur < self.shape[0] and 0 <= uc < cols:
                    u = ur * cols + uc
                    slot = 8 * u + k
                    if slots[slot] == x:
                        undo.append((slot, int(x)))
                        slots[slot] = u
        return undo


def nearest_goals(
    tree: Tree,
    faces: np.ndarray,
    candidates: np.ndarray,
    max_goals: int = 0,
    max_dist: int = -1,
    slack: int = -1,
) -> list[tuple[int, int, int]]:
    """What :func:`paths.search` reports for the goal cells ``candidates``: ``(goal, distance,
    approach cell)`` in the order the BFS offers them (each goal from its first expanded edge
    neighbour), with the same ``max_goals``, ``max_dist`` and ``slack`` cut-offs."""
    if candidates.size == 0:
        return []
    key = tree.pos[faces[candidates]] * 4 + _OPPOSITE  # offered at (position of u, face of u)
    best = key.min(axis=1)
    reached = best < _UNREACHED * 4
    goals = candidates[reached]
    best = best[reached]
    rank = np.argsort(best)
    goals, best = goals[rank], best[rank]
    at = best // 4
    dist = tree.distances(at)
    limit = max_dist
    if limit >= 0:
        keep = int(np.searchsorted(dist, limit, side="right"))
        goals, at, dist = goals[:keep], at[:keep], dist[:keep]
    if slack >= 0 and dist.size:
        keep = int(np.searchsorted(dist, dist[0] + slack, side="right"))
        goals, at, dist = goals[:keep], at[:keep], dist[:keep]
    if max_goals > 0:
        goals, at, dist = goals[:max_goals], at[:max_goals], dist[:max_goals]
    approach = tree.order[at]
    return list(zip(goals.tolist(), dist.tolist(), approach.tolist(), strict=True))


class Tree:
    """One BFS: cells in visiting order, parents, and the distance layers of that order."""

    __slots__ = ("order", "pred", "pos", "bounds", "_size")

    def __init__(self, order: np.ndarray, pred: np.ndarray, size: int) -> None:
        self._size = size
        self.order = order  # reached cells, BFS order (sources first)
        self.pred = pred  # parent of every node; the super-source N for a source
        pos = np.full(size + 1, _UNREACHED, dtype=np.int64)
        pos[order] = np.arange(order.size)
        # parents' positions never decrease along a BFS order, so layer L + 1 starts at the
        # first cell whose parent lies at or after the start of layer L
        pos[size] = -1
        parent_pos = pos[pred[order]].tolist()
        pos[size] = _UNREACHED
        self.pos = pos  # position of each cell in ``order`` (_UNREACHED when not reached)
        bounds = [0]
        n = len(parent_pos)
        while bounds[-1] < n:
            bounds.append(bisect.bisect_left(parent_pos, bounds[-1], lo=bounds[-1]))
        self.bounds = np.array(bounds, dtype=np.int64)

    def distances(self, positions: np.ndarray) -> np.ndarray:
        """Steps from the nearest source of the cells at ``positions`` of ``order``."""
        return np.searchsorted(self.bounds, positions, side="right") - 1

    def path_to(self, cell: int) -> list[int]:
        """Cells from the first step after the source to ``cell`` (empty for a source)."""
        out: list[int] = []
        pred = self.pred
        while cell != self._size:
            out.append(cell)
            cell = int(pred[cell])
        out.pop()  # the source itself
        out.reverse()
        return out
