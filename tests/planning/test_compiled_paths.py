"""The compiled BFS (planning.compiled, behind paths.PathFinder and paths.distance_field) gives
exactly what the plain-Python reference paths.search gives: goals, their order and distances,
approach cells and paths, on random maps and the corner cases."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.planning.paths import (
    UNREACHABLE,
    PathFinder,
    SearchResult,
    distance_field,
    grid_graph,
    search,
)
from swarmctl.world import generate

UNKNOWN, FREE, BLOCKED = 0, 1, 2


def _random_map(rng: np.random.Generator, shape: tuple[int, int]) -> bytearray:
    """Free / blocked / unknown cells in random proportions."""
    p = rng.dirichlet([3.0, 1.0, 1.0])
    return bytearray(rng.choice([FREE, BLOCKED, UNKNOWN], size=shape[0] * shape[1], p=p).tolist())


def _same(a: SearchResult, b: SearchResult) -> None:
    assert a.goals == b.goals
    for _, _, u in a.goals:
        assert a.path_to(u) == b.path_to(u)


def _queries(rng: np.random.Generator, cells: bytearray, n: int) -> list[dict]:
    """Search arguments: 1-3 sources (some not free, some repeated), goals = random unknown
    cells, random avoid / excluded sets and cut-offs."""
    unknown = [i for i, v in enumerate(cells) if v == UNKNOWN]
    free = [i for i, v in enumerate(cells) if v == FREE] or [0]
    out = []
    for _ in range(n):
        k = int(rng.integers(1, 4))
        sources = [int(x) for x in rng.choice(free, k)]
        if rng.random() < 0.2:
            sources.append(int(rng.integers(len(cells))))  # any cell, even blocked
        goals = (
            set(int(x) for x in rng.choice(unknown, min(len(unknown), 40))) if unknown else set()
        )
        out.append(
            dict(
                sources=sources,
                goals=goals,
                max_goals=int(rng.choice([0, 1, 3, 16])),
                avoid=frozenset(int(x) for x in rng.choice(free, int(rng.integers(0, 4)))),
                excluded=frozenset(list(goals)[: int(rng.integers(0, 5))]),
                max_dist=int(rng.choice([-1, -1, 0, 3, 12])),
                slack=int(rng.choice([-1, 0, 2, 8])),
            )
        )
    return out


@pytest.mark.parametrize("shape", [(1, 7), (7, 1), (2, 2), (9, 13), (31, 31)])
def test_compiled_search_equals_reference_search_on_random_maps(shape):
    rng = np.random.default_rng(sum(shape))
    graph = grid_graph(shape)
    for _ in range(6):
        cells = _random_map(rng, shape)
        finder = PathFinder(graph, cells, FREE, budget=0)  # always the compiled tree
        for q in _queries(rng, cells, 12):
            ref = search(graph, cells, FREE, **q)
            _same(finder.search(**q), ref)


def test_compiled_search_equals_reference_on_a_generated_maze_with_far_goals():
    blocked = generate("maze", 4, rows=61, cols=61)
    cells = bytearray(np.where(blocked, BLOCKED, FREE).astype(np.uint8).reshape(-1).tolist())
    graph = grid_graph(blocked.shape)
    free = np.flatnonzero(~blocked.reshape(-1))
    rng = np.random.default_rng(1)
    goals = set(int(x) for x in rng.choice(free, 30, replace=False))
    for g in goals:
        cells[g] = UNKNOWN  # goals deep in the maze, all ties included
    finder = PathFinder(graph, cells, FREE, budget=0)
    for slack, k in [(-1, 0), (-1, 1), (8, 16), (0, 0)]:
        ref = search(graph, cells, FREE, [int(free[0])], goals, k, slack=slack)
        _same(finder.search([int(free[0])], goals, k, slack=slack), ref)


def test_path_finder_budget_only_changes_which_search_runs():
    rng = np.random.default_rng(7)
    shape = (24, 24)
    graph = grid_graph(shape)
    cells = _random_map(rng, shape)
    finders = [PathFinder(graph, cells, FREE, budget=b) for b in (0, 5, 10_000)]
    for q in _queries(rng, cells, 30):
        first, *rest = [f.search(**q) for f in finders]
        for r in rest:
            _same(r, first)


def test_search_gives_up_exactly_when_its_budget_runs_out():
    """A budget cuts the search off, never changes its answer: below some number of expanded
    cells it gives up (None), from that number on it answers as the unbounded search."""
    rng = np.random.default_rng(11)
    shape = (16, 16)
    graph = grid_graph(shape)
    cells = _random_map(rng, shape)
    for q in _queries(rng, cells, 20):
        ref = search(graph, cells, FREE, **q)
        answers = [search(graph, cells, FREE, **q, budget=b) for b in range(graph.size + 2)]
        gave_up = [a is None for a in answers]
        first = gave_up.index(False)
        assert not any(gave_up[first:])
        for a in answers[first:]:
            _same(a, ref)


def test_path_finder_sees_map_changes_after_changed():
    graph = grid_graph((1, 5))
    cells = bytearray([FREE, FREE, FREE, FREE, UNKNOWN])
    finder = PathFinder(graph, cells, FREE, budget=0)
    assert finder.search([0], {4}).goals == [(4, 3, 3)]
    cells[2] = BLOCKED
    finder.changed([2])
    assert finder.search([0], {4}).goals == []


def test_distance_field_equals_reference_bfs_on_random_maps_with_several_sources():
    rng = np.random.default_rng(3)
    for shape in [(1, 1), (1, 9), (8, 3), (30, 30), (40, 17)]:
        graph = grid_graph(shape)
        for _ in range(4):
            passable = rng.random(shape) < rng.uniform(0.4, 0.9)
            cells = rng.integers(0, shape[0] * shape[1], size=int(rng.integers(1, 4)))
            sources = [divmod(int(i), shape[1]) for i in cells]
            ok = bytearray(passable.astype(np.uint8).tobytes())
            starts = [graph.index(c) for c in sources if passable[c]]
            expect = np.full(passable.size, UNREACHABLE)
            tree = search(graph, ok, 1, starts)
            for i in range(passable.size):
                if i in tree.parent:
                    expect[i] = len(tree.path_to(i))
            got = distance_field(passable, sources)
            assert got.dtype == np.int32
            assert np.array_equal(got.reshape(-1), expect)


def test_compiled_map_follows_small_and_large_changes():
    """Few changed cells rewrite only their neighbourhood, many rewrite the whole map: both
    must leave the compiled moves equal to the bytes."""
    rng = np.random.default_rng(11)
    shape = (20, 20)
    graph = grid_graph(shape)
    cells = _random_map(rng, shape)
    finder = PathFinder(graph, cells, FREE, budget=0)
    for step in range(40):
        n = 60 if step % 10 == 9 else int(rng.integers(1, 6))
        changed = [int(x) for x in rng.choice(len(cells), n, replace=False)]
        for i in changed:
            cells[i] = int(rng.choice([FREE, BLOCKED, UNKNOWN]))
        finder.changed(changed)
        for q in _queries(rng, cells, 3):
            _same(finder.search(**q), search(graph, cells, FREE, **q))


def test_path_finder_keeps_at_most_max_trees_while_the_map_is_unchanged():
    graph = grid_graph((6, 6))
    cells = bytearray([FREE] * 35 + [UNKNOWN])
    finder = PathFinder(graph, cells, FREE, budget=0)
    for source in range(30):
        assert finder.search([source], {35}).goals[0][0] == 35
    assert len(finder._trees) == finder.max_trees


def test_tree_distances_of_many_positions_equal_those_asked_one_by_one():
    """Many positions are gathered from the tree's depth table, a few looked up in its layer
    starts: both give every cell's BFS distance, in any order and after the layers grew."""
    blocked = generate("maze", 2, rows=41, cols=41)
    passable = ~blocked
    free = np.flatnonzero(passable.reshape(-1))
    field = distance_field(passable, [divmod(int(free[0]), 41)]).reshape(-1)
    finder = PathFinder(grid_graph(blocked.shape), bytearray(passable.reshape(-1)), 1, budget=0)
    tree = finder.search([int(free[0])]).parent
    rng = np.random.default_rng(3)
    near = np.arange(70)  # the layers of the first 70 positions only, then all of them
    assert tree.distances(near).tolist() == field[tree.order[near]].tolist()
    every = rng.permutation(tree.order.size)
    one_by_one = [int(tree.distances(np.array([p]))[0]) for p in every]
    assert tree.distances(every).tolist() == one_by_one == field[tree.order[every]].tolist()
