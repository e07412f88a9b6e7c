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

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import breadth_first_order

from swarmctl.wire.grid import ACTIONS

#: the four edge directions in ``GridGraph.faces`` order (N, E, S, W) and their opposites
_FACES = tuple(d for d in ACTIONS[1:] if not (d[0] and d[1]))
_OPPOSITE = np.array([_FACES.index((-dr, -dc)) for dr, dc in _FACES], dtype=np.int32)
# position of a cell no BFS reached; 4 x it + a face still fits the int32 of positions
_UNREACHED = np.iinfo(np.int32).max // 8
#: from this many positions on, Tree.distances gathers from a depth table instead of searching
_GATHER_FROM = 64


@dataclass(frozen=True)
class _Layout:
    """Per shape, flat ``(N, 8)`` tables of every cell's moves: the target cell (the cell
    itself where the move leaves the map, with ``inside`` False) and the two side cells of a
    diagonal (the target again for a straight move); ``faces`` are the ``(N, 4)`` edge
    neighbours (``N`` where off the map)."""

    target: np.ndarray
    inside: np.ndarray
    side_a: np.ndarray
    side_b: np.ndarray
    faces: np.ndarray
    offsets: np.ndarray


@lru_cache(maxsize=16)
def _layout(shape: tuple[int, int]) -> _Layout:
    rows, cols = shape
    n = rows * cols
    r, c = np.divmod(np.arange(n, dtype=np.int64), cols)
    target = np.empty((n, 8), dtype=np.int64)
    inside = np.empty((n, 8), dtype=bool)
    side_a = np.empty((n, 8), dtype=np.int64)
    side_b = np.empty((n, 8), dtype=np.int64)
    for k, (dr, dc) in enumerate(ACTIONS[1:]):
        inside[:, k] = (0 <= r + dr) & (r + dr < rows) & (0 <= c + dc) & (c + dc < cols)
        target[:, k] = np.where(inside[:, k], (r + dr) * cols + c + dc, r * cols + c)
        diagonal = inside[:, k] & bool(dr and dc)
        side_a[:, k] = np.where(diagonal, (r + dr) * cols + c, target[:, k])
        side_b[:, k] = np.where(diagonal, r * cols + c + dc, target[:, k])
    faces = np.full((n, 4), n, dtype=np.int64)
    for j, (dr, dc) in enumerate(_FACES):
        k = ACTIONS.index((dr, dc)) - 1
        faces[inside[:, k], j] = target[inside[:, k], k]
    offsets = np.array([dr * cols + dc for dr, dc in ACTIONS[1:]], dtype=np.int32)
    layout = _Layout(target, inside, side_a, side_b, faces, offsets)
    for a in (target, inside, side_a, side_b, faces, offsets):
        a.setflags(write=False)
    return layout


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
        self._layout = _layout(self.shape)
        self.faces = self._layout.faces
        self._cells = np.arange(self.size, dtype=np.int32).reshape(self.size, 1)
        self._slots = np.empty(0, dtype=np.int32)
        self._matrix = self._new_matrix(source_slots)

    def _new_matrix(self, source_slots: int) -> csr_matrix:
        n = self.size
        indptr = np.arange(0, 8 * (n + 1) + 1, 8, dtype=np.int32)
        indptr[-1] = 8 * n + source_slots
        indices = np.full(8 * n + source_slots, n, dtype=np.int32)
        if self._slots.size:
            indices[: 8 * n] = self._slots[: 8 * n]
        else:
            indices[: 8 * n] = np.repeat(self._cells.reshape(-1), 8)
        matrix = csr_matrix((np.ones(indices.size), indices, indptr), shape=(n + 1, n + 1))
        self._slots = matrix.indices  # the matrix's own array: written in place
        return matrix

    def load(self, passable: np.ndarray) -> None:
        """Rewrite every cell's slots for the ``(rows, cols)`` bool map ``passable``."""
        ok = allowed_moves(passable).reshape(self.size, 8)
        slots = self._slots[: 8 * self.size].reshape(self.size, 8)
        np.multiply(ok, self._layout.offsets, out=slots)
        slots += self._cells

    def update(self, passable: np.ndarray, cells: np.ndarray) -> None:
        """Rewrite the slots that a change of ``cells`` can affect (their moves and their
        neighbours' moves) for the flat bool map ``passable``."""
        lay = self._layout
        near = lay.target[cells]
        u = np.unique(np.concatenate([cells, near.reshape(-1)]))
        ok = passable[lay.target[u]] & passable[lay.side_a[u]] & passable[lay.side_b[u]]
        ok &= lay.inside[u]
        slots = self._slots[: 8 * self.size].reshape(self.size, 8)
        slots[u] = np.where(ok, lay.target[u], u[:, None])

    def tree(self, sources: Sequence[int] | np.ndarray, avoid: Iterable[int] = ()) -> Tree:
        """BFS from ``sources`` (in order) that never enters a cell of ``avoid``."""
        n = self.size
        if len(sources) > self._slots.size - 8 * n:
            self._matrix = self._new_matrix(2 * len(sources))
        slots = self._slots
        tail = slots[8 * n :]
        tail[:] = n
        tail[: len(sources)] = sources
        undo = self._cut(avoid)
        try:
            order, pred = breadth_first_order(self._matrix, n, True, True)
        finally:
            for slot, cell in undo:
                slots[slot] = cell
        return Tree(order[1:], pred, n)

    def _cut(self, avoid: Iterable[int]) -> list[tuple[int, int]]:
        """Turn every move into a cell of ``avoid`` into a self loop; returns what to undo."""
        undo = []
        slots = self._slots
        rows, cols = self.shape
        for x in avoid:
            r, c = divmod(int(x), cols)
            for k, (dr, dc) in enumerate(ACTIONS[1:]):
                ur, uc = r - dr, c - dc
                if 0 <= ur < rows and 0 <= uc < cols:
                    u = ur * cols + uc
                    if slots[8 * u + k] == x:
                        undo.append((8 * u + k, int(x)))
                        slots[8 * u + k] = u
        return undo


class Tree:
    """One BFS: cells in visiting order, their parents, and (lazily) the distance layers."""

    __slots__ = ("order", "pred", "pos", "_root", "_next", "_bounds", "_depth")

    def __init__(self, order: np.ndarray, pred: np.ndarray, root: int) -> None:
        self.order = order  # reached cells in BFS order, sources first
        self.pred = pred  # parent of each reached cell; ``root`` (the super-source) for sources
        self._root = root
        pos = np.full(root + 1, _UNREACHED, dtype=np.int32)
        pos[order] = np.arange(order.size, dtype=np.int32)
        pos[root] = -1
        # Parents' positions never decrease along a BFS order, so the layer after the one
        # starting at position x starts at _next[x] = the number of cells whose parent lies
        # before x.
        self._next = np.bincount(pos[pred[order]] + 1, minlength=order.size + 1).cumsum()
        pos[root] = _UNREACHED
        self.pos = pos  # position of each cell in ``order`` (_UNREACHED if not reached)
        self._bounds = [0]  # start positions of layers 0, 1, ... (extended on demand)
        self._depth: np.ndarray | None = None  # see _depths

    def _extend(self, layers: int = -1, position: int = -1) -> None:
        """Layer starts up to ``layers`` layers or past ``position`` (one of the two), one
        ``_next`` read per layer: a layer that starts before the end is never empty, so each
        read moves on, and a far search walks a hundred layers of a 128x128 map this way."""
        bounds, after, append = self._bounds, self._next.item, self._bounds.append
        start = bounds[-1]
        if position >= 0:  # a position of ``order``: the layers before it end before the end
            while start <= position:
                start = after(start)
                append(start)
            return
        n = self.order.size
        for _ in range(layers + 1 - len(bounds)):
            if start >= n:
                return
            start = after(start)
            append(start)

    def layer_start(self, layer: int) -> int:
        """Position in ``order`` of the first cell at distance ``layer`` (size if none)."""
        self._extend(layers=layer)
        return self._bounds[layer] if layer < len(self._bounds) else self.order.size

    def distances(self, positions: np.ndarray) -> np.ndarray:
        """Steps from the nearest source of the cells at ``positions`` of ``order``.

        A few positions are looked up in the layer starts; many (a planner reading every
        reachable frontier's distance) are gathered from :meth:`_depths`, several times faster
        than thousands of binary searches."""
        if positions.size:
            self._extend(position=int(positions.max()))
        if positions.size < _GATHER_FROM:
            return np.searchsorted(self._bounds, positions, side="right") - 1
        return self._depths()[positions]

    def _depths(self) -> np.ndarray:
        """The distance of every position before the last layer start found so far (cached
        until the layers are extended)."""
        bounds = self._bounds
        if self._depth is None or self._depth.size != bounds[-1]:
            starts = np.array(bounds)
            self._depth = np.repeat(np.arange(starts.size - 1), np.diff(starts))
        return self._depth

    def path_to(self, cell: int) -> list[int]:
        """Cells from the first step after the source to ``cell`` (empty for a source)."""
        out: list[int] = []
        pred, root = self.pred, self._root
        while cell != root:
            out.append(cell)
            cell = int(pred[cell])
        out.pop()  # the source itself
        out.reverse()
        return out


def face_table(shape: tuple[int, int]) -> np.ndarray:
    """``(N, 4)`` edge neighbours of every cell (N, E, S, W), ``N`` where off the map: what
    "bordering" means for frontiers (a tree's position table is unreached at ``N``)."""
    return _layout((int(shape[0]), int(shape[1]))).faces


def offered(tree: Tree, goal_faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The goals whose edge neighbours are the rows of ``goal_faces`` that ``tree`` reaches, in
    the order its BFS offers them (each goal by its first expanded edge neighbour, as
    :func:`paths.search`): their row numbers and the positions in ``tree.order`` of the cells
    they are offered from."""
    key = tree.pos[goal_faces] * 4 + _OPPOSITE  # offered at (position of u, face of u)
    best = key.min(axis=1)
    reached = np.flatnonzero(best < _UNREACHED * 4)
    rank = reached[np.argsort(best[reached])]  # keys are distinct: one goal per (u, face)
    return rank, best[rank] // 4


def nearest_goals(
    tree: Tree,
    faces: np.ndarray,
    candidates: np.ndarray,
    max_goals: int = 0,
    max_dist: int = -1,
    slack: int = -1,
) -> list[tuple[int, int, int]]:
    """What :func:`paths.search` reports for the goal cells ``candidates``: ``(goal, distance,
    approach cell)`` in the order the BFS offers them (each goal by its first expanded edge
    neighbour), with the same ``max_goals``, ``max_dist`` and ``slack`` cut-offs."""
    if candidates.size == 0:
        return []
    rank, at = offered(tree, faces[candidates])
    goals = candidates[rank]
    if max_dist >= 0:
        keep = int(np.searchsorted(at, tree.layer_start(max_dist + 1)))
        goals, at = goals[:keep], at[:keep]
    if slack >= 0 and at.size:
        first = int(tree.distances(at[:1])[0])
        keep = int(np.searchsorted(at, tree.layer_start(first + slack + 1)))
        goals, at = goals[:keep], at[:keep]
    if max_goals > 0:
        goals, at = goals[:max_goals], at[:max_goals]
    dist = tree.distances(at)
    approach = tree.order[at]
    return list(zip(goals.tolist(), dist.tolist(), approach.tolist(), strict=True))
