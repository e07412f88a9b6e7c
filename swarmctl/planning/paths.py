"""Shortest paths on the 8-connected grid without corner cutting (Dijkstra of Eq. 1 with unit
step costs, i.e. breadth-first search, since every move is one step of the mission clock).

:func:`search` is the breadth-first search in plain Python over flat cell indices, with early
termination: the planners ask "which frontiers are nearest" dozens of times per mission and
usually find them within a few cells. :mod:`swarmctl.planning.compiled` builds the same trees
in compiled code, which wins once a search walks a large part of the map (a far frontier).
:class:`PathFinder` is the one entry point the planners use: it runs :func:`search` while it
stays small and switches to the compiled tree otherwise, caching trees until the map changes.
:func:`distance_field` (the truth, hazards, oracle bounds) is the compiled whole-grid form.
"""

from __future__ import annotations

from collections.abc import Container, Hashable, Mapping, Sequence, Set
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from swarmctl.planning.compiled import CompiledGrid, Tree, nearest_goals
from swarmctl.wire.grid import ACTIONS, Cell

UNREACHABLE = -1
#: steps of a goal field where no goal is reachable (more than any path of a map)
_FAR = 1 << 30


def distance_field(passable: np.ndarray, sources: list[Cell] | tuple[Cell, ...]) -> np.ndarray:
    """Steps from the nearest source to every cell (``UNREACHABLE`` where none reaches).

    ``passable`` is a bool array; a diagonal step needs both side cells passable. Sources on
    impassable cells are ignored.
    """
    passable = np.asarray(passable, dtype=bool)
    shape = (int(passable.shape[0]), int(passable.shape[1]))
    grid = compiled_grid(shape)
    grid.load(passable)
    cols = shape[1]
    starts = [int(r) * cols + int(c) for r, c in sources if passable[r, c]]
    dist = np.full(passable.size, UNREACHABLE, dtype=np.int32)
    tree = grid.tree(starts)
    dist[tree.order] = tree.distances(np.arange(tree.order.size))
    return dist.reshape(shape)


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


@lru_cache(maxsize=4)
def compiled_grid(shape: tuple[int, int]) -> CompiledGrid:
    """A scratch compiled grid per shape for :func:`distance_field` (reloaded on every call)."""
    return CompiledGrid(shape)


class SearchResult:
    """The goals a search met, in the order met, and the BFS parents for their paths.

    ``parent`` maps a reached cell to the cell it was reached from; sources map to ``root``.
    """

    __slots__ = ("goals", "parent", "root")

    def __init__(
        self, goals: list[tuple[int, int, int]], parent: Mapping[int, int] | Tree, root: int
    ) -> None:
        self.goals = goals  # (goal, distance, reached-from cell)
        self.parent = parent
        self.root = root

    def path_to(self, cell: int) -> list[int]:
        """Cells from the first step after the source to ``cell`` (empty for a source)."""
        if isinstance(self.parent, Tree):
            return self.parent.path_to(cell)
        out: list[int] = []
        parent = self.parent
        while parent[cell] != self.root:
            out.append(cell)
            cell = parent[cell]
        out.reverse()
        return out


#: per flat cell, the cells its allowed moves lead to (``grid.ACTIONS`` order), None = not known
Adjacency = list["tuple[int, ...] | None"]


def allowed_from(
    moves: tuple[tuple[int, int, int], ...], passable: bytearray | bytes, free_value: int
) -> tuple[int, ...]:
    """The cells of ``moves`` (one cell's ``GridGraph.moves``) a move may enter: free, and for
    a diagonal both side cells free (no corner cut)."""
    return tuple(
        v
        for v, a, b in moves
        if passable[v] == free_value
        and (a < 0 or (passable[a] == free_value and passable[b] == free_value))
    )


def search(
    graph: GridGraph,
    passable: bytearray | bytes,
    free_value: int,
    sources: Sequence[int],
    goals: Set[int] = frozenset(),
    max_goals: int = 0,
    avoid: Container[int] = (),
    excluded: Container[int] = (),
    max_dist: int = -1,
    slack: int = -1,
    budget: int = -1,
    adjacency: Adjacency | None = None,
    ahead: Sequence[int] | None = None,
    within: int = -1,
) -> SearchResult | None:
    """Breadth-first search over cells whose ``passable`` byte equals ``free_value``.

    Every expanded cell ``u`` offers its edge neighbours that are in ``goals`` and not in
    ``excluded`` (frontier cells observed from ``u``); the first time a goal is offered it is
    recorded with its distance ``dist[u]`` and ``u`` (so goals come out in non-decreasing
    distance), and the search stops once ``max_goals`` distinct goals are found (0 = no limit).
    Cells in ``avoid`` are never entered (sources excepted). With ``max_dist >= 0`` no cell
    farther is expanded; with ``slack >= 0`` none farther than ``slack`` steps beyond the first
    goal found. With ``budget >= 0`` the search gives up (None) before expanding more cells.
    ``adjacency`` caches the allowed moves of expanded cells across calls (the caller resets
    the entries of cells whose moves a map change may have altered); it is filled as needed.
    With ``ahead`` (per cell, the steps from it to the nearest cell offering a goal: see
    :meth:`PathFinder.search`) a cell at distance ``d`` is entered only if ``d + ahead[cell]
    <= within``: the cells on no shortest path to a goal within ``within`` are skipped. They
    are never the parent of a cell kept (a parent on a shortest path to a kept cell is on a
    shortest path to its goal too), so the goals within ``within``, their order and their
    paths are unchanged.

    The loop is the planners' hottest: a layer is cut to what the budget allows up front,
    and a cell's edge neighbours are tested against ``goals`` in one ``isdisjoint`` call
    (most cells border no goal).
    """
    if adjacency is None:
        adjacency = [None] * graph.size
    parent: dict[int, int] = {}
    found: list[tuple[int, int, int]] = []
    result = SearchResult(found, parent, -1)
    layer: list[int] = []
    for s in sources:
        if s not in parent:
            parent[s] = -1
            layer.append(s)
    seen_goals: set[int] = set()
    moves = graph.moves
    faces = graph.faces
    no_goal = goals.isdisjoint
    du = 0
    while layer and not 0 <= max_dist < du:
        nxt: list[int] = []
        out_of_budget = 0 <= budget < len(layer)
        if out_of_budget:
            layer = layer[:budget]
        budget -= len(layer)
        for u in layer:
            if not no_goal(faces[u]):
                for g in faces[u]:
                    if g in goals and g not in excluded and g not in seen_goals:
                        seen_goals.add(g)
                        found.append((g, du, u))
                        if len(found) == max_goals:
                            return result
                        if slack >= 0 and len(found) == 1:
                            bound = du + slack
                            max_dist = bound if max_dist < 0 else min(max_dist, bound)
            near = adjacency[u]
            if near is None:
                near = adjacency[u] = allowed_from(moves[u], passable, free_value)
            for v in near:
                if v not in parent and v not in avoid:
                    parent[v] = u
                    nxt.append(v)
        if out_of_budget:
            return None
        if ahead is not None:
            limit = within - du - 1
            nxt = [v for v in nxt if ahead[v] <= limit]
        layer = nxt
        du += 1
    return result


def descend(
    graph: GridGraph,
    passable: bytearray | bytes,
    free_value: int,
    adjacency: Adjacency,
    ahead: Sequence[int],
    start: int,
    first: int,
    goals: Set[int],
    excluded: Container[int],
) -> SearchResult:
    """The first goal :func:`search` from ``start`` alone finds, in ``first`` steps, and its
    path, walked down ``ahead`` (the steps from each cell to the nearest cell offering a goal).

    A BFS orders a layer by the order of the cells' parents, then by action: the first cell of
    a layer is the one whose shortest path has the smallest action sequence. So the first goal
    offered is offered from the end of the smallest sequence leading to a cell offering one in
    ``first`` steps, and that sequence takes at each cell the first allowed move down ``ahead``:
    ``first`` steps of eight moves instead of a search of everything nearer. ``adjacency`` is
    :func:`search`'s cache of allowed moves."""
    parent = {start: -1}
    moves = graph.moves
    u, need = start, first
    while need > 0:
        need -= 1
        near = adjacency[u]
        if near is None:
            near = adjacency[u] = allowed_from(moves[u], passable, free_value)
        for v in near:
            if ahead[v] == need:
                break
        parent[v] = u
        u = v
    g = next(g for g in graph.faces[u] if g in goals and g not in excluded)
    return SearchResult([(g, first, u)], parent, -1)


class _Query(NamedTuple):
    """One search's goals and cut-offs, in :func:`search`'s argument order."""

    goals: Set[int]
    max_goals: int
    avoid: Set[int]
    excluded: Set[int]
    max_dist: int
    slack: int


class PathFinder:
    """Nearest-goal searches on a byte map that changes over time (the belief).

    Same results as :func:`search` on the map's current bytes. A search first runs in plain
    Python with at most ``budget`` expanded cells (cheap when the goals are near; a search with
    no cut-off at all, which walks the whole reachable map, skips it); past that,
    the compiled BFS of the whole reachable map answers, and its tree is kept for later
    searches from the same sources until :meth:`changed` is called (the other planners' and
    UAVs' searches of one joint step reuse it), at most ``max_trees`` of them (oldest dropped).

    A search for the nearest goal alone from one source that names its goals by a
    ``goals_key`` (nearest-frontier's and iql's frontier searches) instead takes, past the
    budget, the goals' distance field: one compiled BFS from every cell offering a goal,
    shared by every such search until the key or the map changes, down which
    :func:`descend` walks in as many steps as the goal is far. When several UAVs retarget to
    far frontiers in one joint step they share that one BFS instead of a tree each.

    A search for several goals within a small slack (random's 2, up to ``field_slack``)
    takes the field too when its goals were near by Chebyshev distance but walls made it run
    out of budget: it then walks only the cells within the slack of a shortest path to them,
    few in corridors. In the open, shortest paths on the 8-connected grid are many and that
    walk can cost more than a tree: there (far goals), with a larger slack, and for the rest
    of a key under which such a walk ran out of ``cone_budget``, trees answer.
    """

    max_trees = 16
    #: a goal this many steps away is searched in compiled code at once, once a Python search
    #: of the same goals ran out of budget (see _chebyshev)
    FAR_STEPS = 16
    #: the largest slack of a search for several goals that may walk down the goal field
    field_slack = 2
    #: cells such a walk may expand before a tree answers instead
    cone_budget = 256

    def __init__(
        self, graph: GridGraph, cells: bytearray, free_value: int, budget: int = 128
    ) -> None:
        self.graph = graph
        self.cells = cells
        self.free_value = free_value
        self.budget = budget
        self._grid: CompiledGrid | None = None  # built on the first compiled search
        self._stale: list[int] | None = None  # cells changed since written (None: rewrite all)
        self._trees: dict[tuple[tuple[int, ...], frozenset[int]], Tree] = {}
        self._adjacency: Adjacency = [None] * graph.size
        self._field: tuple[Hashable, memoryview] | None = None  # (goals_key, steps to a goal)
        self._exhausted: Hashable = None  # goals_key of the last search out of budget
        self._wide: Hashable = None  # goals_key under which a walk ran out of cone_budget
        self._goal_cells: tuple[Hashable, np.ndarray] = (None, np.zeros(0, dtype=np.int64))
        self._box: tuple[Hashable, int, int, int, int] = (None, 0, 0, 0, 0)  # goals' rows, cols

    def changed(self, cells: Sequence[int]) -> None:
        """The bytes of ``cells`` changed: cached trees, fields and those cells' moves are
        stale."""
        self._trees.clear()
        self._field = None
        adjacency = self._adjacency
        moves = self.graph.moves
        for x in cells:  # the moves into x, or past x as a side cell, start at x or next to it
            adjacency[x] = None
            for u, _, _ in moves[x]:
                adjacency[u] = None
        if self._stale is not None:
            self._stale.extend(cells)
            # past a 64th of the map, rewriting every slot is cheaper than updating these
            # (timed: 128x128 rewrite 162 us, update of 256 cells 132, of 512 cells 284 us)
            if len(self._stale) > self.graph.size // 64:
                self._stale = None

    def search(
        self,
        sources: Sequence[int],
        goals: Set[int] = frozenset(),
        max_goals: int = 0,
        avoid: Set[int] = frozenset(),
        excluded: Set[int] = frozenset(),
        max_dist: int = -1,
        slack: int = -1,
        goals_key: Hashable = None,
    ) -> SearchResult:
        """:func:`search` with these arguments on the current map (see the class docstring).

        ``goals_key``, when given, must change whenever ``goals - excluded`` or the map may
        have (the belief's :attr:`~swarmctl.planning.belief.BeliefMap.frontier_key`)."""
        key = (tuple(sources), frozenset(avoid))
        tree = self._trees.get(key)
        walks_all = max_goals <= 0 and max_dist < 0 and slack < 0  # no cut-off: the whole map
        if tree is None and walks_all:
            tree = self._tree(key)
        if tree is None:
            query = _Query(goals, max_goals, avoid, excluded, max_dist, slack)
            result = self._without_tree(goals_key, sources, query)
            if result is not None:
                return result
            tree = self._tree(key)
        wanted = self._wanted(goals_key, goals, excluded)
        found = nearest_goals(tree, self._grid.faces, wanted, max_goals, max_dist, slack)
        return SearchResult(found, tree, -1)

    def _without_tree(
        self, goals_key: Hashable, sources: Sequence[int], query: _Query
    ) -> SearchResult | None:
        """The answer of the Python search, or of one down the goal field, or None (a tree
        answers): which of them runs is the class docstring's."""
        goals, max_goals, avoid, excluded, _, slack = query
        single = goals_key is not None and len(sources) == 1 and not avoid
        nearest = single and max_goals == 1
        several = single and not nearest and 0 <= slack <= self.field_slack
        if (nearest or several and self._wide != goals_key) and self._field_of(goals_key):
            return self._down_field(sources[0], query)
        # the first test spares most searches a call: no search of this key ran out yet
        if (
            goals_key != self._exhausted
            or self._chebyshev(goals_key, sources, goals, excluded) < self.FAR_STEPS
        ):
            result = search(
                self.graph,
                self.cells,
                self.free_value,
                sources,
                *query,
                budget=self.budget,
                adjacency=self._adjacency,
            )
            if result is not None:
                return result
            if goals_key is not None:
                self._exhausted = goals_key
        if nearest or (
            several
            and self._wide != goals_key
            and self._chebyshev(goals_key, sources, goals, excluded) < self.FAR_STEPS
        ):
            self._field = (goals_key, self._goal_field(goals_key, goals, excluded))
            return self._down_field(sources[0], query)
        return None

    def _field_of(self, goals_key: Hashable) -> bool:
        return self._field is not None and self._field[0] == goals_key

    def _wanted(self, goals_key: Hashable, goals: Set[int], excluded: Set[int]) -> np.ndarray:
        """``goals - excluded`` as an array, kept per ``goals_key`` (the UAVs of a joint step
        search the same frontier)."""
        if goals_key is not None and self._goal_cells[0] == goals_key:
            return self._goal_cells[1]
        wanted = np.fromiter(goals - excluded if excluded else goals, dtype=np.int64)
        if goals_key is not None:
            self._goal_cells = (goals_key, wanted)
        return wanted

    def _chebyshev(
        self, goals_key: Hashable, sources: Sequence[int], goals: Set[int], excluded: Set[int]
    ) -> int:
        """A lower bound on the steps from the one source to every goal, the Chebyshev distance
        to the goals' bounding box less one (a goal is offered from a cell next to it; the box,
        once per key, costs a search nothing, where the nearest goal's own distance cost 10 us
        over a large frontier), once a Python search of these goals ran out of budget (0
        otherwise: not worth computing). From ``FAR_STEPS`` on the
        Python search is skipped, as it would most likely run out too: counted over the
        searches for several goals of random, cme, minpos and uce on both bench_decision maps
        (1400 joint steps), of the Python searches whose nearest goal was that far by
        Chebyshev distance 271 of 373 ran out on the maze, 318 of 331 on the roadmap (the box
        is never farther, so it skips some of those). Below it, a search that ran out met
        walls, not distance. The answers are the same either way, only their cost differs."""
        if goals_key is None or goals_key != self._exhausted or len(sources) != 1:
            return 0
        if self._box[0] != goals_key:
            wanted = self._wanted(goals_key, goals, excluded)
            if not wanted.size:
                return 0
            gr, gc = np.divmod(wanted, self.graph.shape[1])
            self._box = (goals_key, int(gr.min()), int(gr.max()), int(gc.min()), int(gc.max()))
        _, r0, r1, c0, c1 = self._box
        r, c = divmod(sources[0], self.graph.shape[1])
        return max(r0 - r, r - r1, c0 - c, c - c1) - 1

    def _down_field(self, start: int, query: _Query) -> SearchResult | None:
        """The search from ``start`` down the current goal field: the nearest goal walked
        down it, or several found by a search kept to the shortest paths within the slack,
        which gives up (None) past ``cone_budget`` cells (a tree answers then, and the later
        searches of the key as without a field)."""
        goals, max_goals, avoid, excluded, max_dist, slack = query
        ahead = self._field[1]
        adjacency, cells, free_value = self._adjacency, self.cells, self.free_value
        near = adjacency[start]
        if near is None:
            near = adjacency[start] = allowed_from(self.graph.moves[start], cells, free_value)
        if any(g in goals and g not in excluded for g in self.graph.faces[start]):
            first = 0  # the start offers a goal itself
        else:
            first = 1 + min((ahead[v] for v in near), default=_FAR)
        bound = first if max_goals == 1 else first + slack
        if max_dist >= 0:
            bound = min(bound, max_dist)
        if first >= _FAR or bound < first:
            return SearchResult([], {start: -1}, -1)
        if max_goals == 1:
            return descend(
                self.graph, cells, free_value, adjacency, ahead, start, first, goals, excluded
            )
        found = search(
            self.graph,
            cells,
            free_value,
            [start],
            goals,
            max_goals,
            avoid,
            excluded,
            max_dist,
            slack,
            budget=self.cone_budget,
            adjacency=adjacency,
            ahead=ahead,
            within=bound,
        )
        if found is None:
            self._wide = self._field[0]
        return found

    def _goal_field(
        self, goals_key: Hashable, goals: Set[int], excluded: Set[int]
    ) -> memoryview:
        """Per cell, the steps from it to the nearest free cell bordering a goal (``_FAR``
        where none is reachable): one compiled BFS from all those cells (moves can be undone
        between free cells, so steps to them are steps from them)."""
        grid = self._written_grid()
        n = self.graph.size
        rows, cols = self.graph.shape
        wanted = self._wanted(goals_key, goals, excluded)
        r, c = np.divmod(wanted, cols)  # the goals' edge neighbours, without a table to read
        faces = np.concatenate(
            [wanted[r > 0] - cols, wanted[c < cols - 1] + 1, wanted[r < rows - 1] + cols]
            + [wanted[c > 0] - 1]
        )
        free = np.frombuffer(self.cells, dtype=np.uint8)[faces] == self.free_value
        tree = grid.tree(faces[free])  # a cell bordering two goals is a source twice: harmless
        field = np.full(n, _FAR, dtype=np.int32)
        field[tree.order] = tree.distances(np.arange(tree.order.size))
        return memoryview(field)

    def _written_grid(self) -> CompiledGrid:
        """The compiled grid, its slots rewritten for the map's current bytes."""
        if self._grid is None:
            self._grid = CompiledGrid(self.graph.shape)
        grid = self._grid
        if self._stale != []:  # the map changed since the grid was written
            passable = np.frombuffer(self.cells, dtype=np.uint8) == self.free_value
            if self._stale is None:
                grid.load(passable.reshape(self.graph.shape))
            else:
                grid.update(passable, np.array(self._stale, dtype=np.int64))
            self._stale = []
        return grid

    def _tree(self, key: tuple[tuple[int, ...], frozenset[int]]) -> Tree:
        tree = self._written_grid().tree(key[0], key[1])
        if len(self._trees) >= self.max_trees:  # the map may stay unchanged for long: bound it
            del self._trees[next(iter(self._trees))]
        self._trees[key] = tree
        return tree
