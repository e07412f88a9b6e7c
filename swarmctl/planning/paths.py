"""Shortest paths on the 8-connected grid without corner cutting (Dijkstra of Eq. 1 with unit
step costs, i.e. breadth-first search, since every move is one step of the mission clock).

Two forms: :func:`distance_field` (whole-grid, for the truth and the oracle bounds) and
:class:`GridGraph` + :func:`search` (flat cell indices, early termination, plain Python: the
planners ask "which frontiers are nearest" dozens of times per mission and usually find them
within a few cells, where a whole-grid field would waste milliseconds).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Container, Sequence
from functools import lru_cache

import numpy as np

from swarmctl.grid import ACTIONS, Cell

UNREACHABLE = -1


def distance_field(passable: np.ndarray, sources: list[Cell] | tuple[Cell, ...]) -> np.ndarray:
    """Steps from the nearest source to every cell (``UNREACHABLE`` where none reaches).

    ``passable`` is a bool array; a diagonal step needs both side cells passable.
    """
    graph = grid_graph((int(passable.shape[0]), int(passable.shape[1])))
    ok = bytearray(np.ascontiguousarray(passable, dtype=np.uint8).tobytes())
    starts = [graph.index(c) for c in sources if passable[c]]
    dist = np.full(passable.size, UNREACHABLE, dtype=np.int32)
    tree = search(graph, ok, 1, starts)
    for cell, d in tree.dist.items():
        dist[cell] = d
    return dist.reshape(passable.shape)


class GridGraph:
    """Neighbour tables of a grid in flat indices ``row * cols + col``.

    ``moves[i]`` lists ``(j, side_a, side_b)`` for the in-map 8-neighbours ``j`` of ``i``; for
    a diagonal the two side cells must be passable too (``-1`` for straight moves). ``faces[i]``
    lists the 4 edge-adjacent neighbours (what "bordering" means for frontiers).
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        rows, cols = shape
        self.shape = shape
        self.size = rows * cols
        self.moves: list[tuple[tuple[int, int, int], ...]] = []
        self.faces: list[tuple[int, ...]] = []
        for r in range(rows):
            for c in range(cols):
                moves = []
                faces = []
                for dr, dc in ACTIONS[1:]:
                    nr, nc = r + dr, c + dc
                    if not (0 <= nr < rows and 0 <= nc < cols):
                        continue
                    j = nr * cols + nc
                    if dr and dc:
                        moves.append((j, (r + dr) * cols + c, r * cols + c + dc))
                    else:
                        moves.append((j, -1, -1))
                        faces.append(j)
                self.moves.append(tuple(moves))
                self.faces.append(tuple(faces))

    def index(self, cell: Cell) -> int:
        return int(cell[0]) * self.shape[1] + int(cell[1])

    def cell(self, index: int) -> Cell:
        return divmod(index, self.shape[1])


@lru_cache(maxsize=16)
def grid_graph(shape: tuple[int, int]) -> GridGraph:
    """The (immutable) neighbour tables of a grid shape, built once per shape."""
    return GridGraph(shape)


class SearchResult:
    """BFS tree of :func:`search`: distances, parents and the goals met, in order of distance."""

    __slots__ = ("dist", "parent", "goals")

    def __init__(self) -> None:
        self.dist: dict[int, int] = {}
        self.parent: dict[int, int] = {}
        self.goals: list[tuple[int, int, int]] = []  # (goal, distance, reached-from cell)

    def path_to(self, cell: int) -> list[int]:
        """Cells from the first step after the source to ``cell`` (empty for a source)."""
        out: list[int] = []
        while self.parent[cell] >= 0:
            out.append(cell)
            cell = self.parent[cell]
        out.reverse()
        return out


def search(
    graph: GridGraph,
    passable: bytearray | bytes,
    free_value: int,
    sources: Sequence[int],
    goals: Container[int] = (),
    max_goals: int = 0,
    avoid: Container[int] = (),
    excluded: Container[int] = (),
    max_dist: int = -1,
    slack: int = -1,
) -> SearchResult:
    """Breadth-first search over cells whose ``passable`` byte equals ``free_value``.

    Every expanded cell ``u`` offers its edge neighbours that are in ``goals`` and not in
    ``excluded`` (frontier cells observed from ``u``); the first time a goal is offered it is
    recorded with ``dist[u]`` and ``u`` (so goals come out in non-decreasing distance), and the
    search stops once ``max_goals`` distinct goals are found (0 = no limit). Cells in ``avoid``
    are never entered (sources excepted). With ``max_dist >= 0`` no cell farther is expanded;
    with ``slack >= 0`` none farther than ``slack`` steps beyond the first goal found.
    """
    result = SearchResult()
    dist = result.dist
    parent = result.parent
    queue: deque[int] = deque()
    for s in sources:
        if s not in dist:
            dist[s] = 0
            parent[s] = -1
            queue.append(s)
    seen_goals: set[int] = set()
    found = result.goals
    moves = graph.moves
    faces = graph.faces
    while queue:
        u = queue.popleft()
        du = dist[u]
        if du == max_dist + 1 and max_dist >= 0:
            break
        if goals:
            for g in faces[u]:
                if g in goals and g not in excluded and g not in seen_goals:
                    seen_goals.add(g)
                    found.append((g, du, u))
                    if len(found) == max_goals:
                        return result
                    if slack >= 0 and len(found) == 1:
                        bound = du + slack
                        max_dist = bound if max_dist < 0 else min(max_dist, bound)
        dv = du + 1
        for v, a, b in moves[u]:
            if v in dist or passable[v] != free_value or v in avoid:
                continue
            if a >= 0 and (passable[a] != free_value or passable[b] != free_value):
                continue
            dist[v] = dv
            parent[v] = u
            queue.append(v)
    return result
