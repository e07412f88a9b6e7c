"""The goal field of paths.PathFinder (a frontier search past its budget walks down the steps
to the nearest goal, or the cells on shortest paths within a small slack, instead of building
a tree) answers exactly what the plain-Python reference paths.search answers: goals, order,
distances, approach cells and paths, ties included, and so do the searches beside it."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.planning.paths import PathFinder, SearchResult, grid_graph, search
from swarmctl.world import generate

UNKNOWN, FREE, BLOCKED = 0, 1, 2


def _same(a: SearchResult, b: SearchResult) -> None:
    assert a.goals == b.goals
    for _, _, u in a.goals:
        assert a.path_to(u) == b.path_to(u)


def _explored_maze(seed: int, size: int, rng: np.random.Generator) -> bytearray:
    """A generated map partly seen: its far third and a few holes unknown, so the frontier
    is wherever a known free cell meets an unknown one, near and far."""
    blocked = generate("roadmap" if seed % 2 else "maze", seed, rows=size, cols=size)
    state = np.where(blocked, BLOCKED, FREE).astype(np.uint8)
    state[:, 2 * size // 3 :] = UNKNOWN  # the far side unseen
    state[rng.random(state.shape) < 0.04] = UNKNOWN  # and a few holes
    return bytearray(state.reshape(-1).tolist())


def _frontier(cells: bytearray, graph) -> set[int]:
    return {
        i
        for i, v in enumerate(cells)
        if v == UNKNOWN and any(cells[j] == FREE for j in graph.faces[i])
    }


@pytest.mark.parametrize("cone_budget", [5, 256])  # past it a tree answers
@pytest.mark.parametrize("budget", [0, 8])
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_field_searches_equal_reference_searches(seed, budget, cone_budget):
    rng = np.random.default_rng(seed)
    size = 41
    graph = grid_graph((size, size))
    cells = _explored_maze(seed, size, rng)
    goals = _frontier(cells, graph)
    excluded = set(int(x) for x in rng.choice(sorted(goals), 5, replace=False))
    starts = [int(x) for x in rng.choice(graph.size, 40, replace=False)]  # some not free
    finder = PathFinder(graph, cells, FREE, budget=budget)
    finder.cone_budget = cone_budget
    key = ("map", len(excluded))
    cut_offs = [(1, -1, -1), (1, 3, -1), (1, -1, 6), (0, 2, -1), (16, 8, -1), (3, 0, 40)]
    for start in starts:
        for max_goals, slack, max_dist in cut_offs:
            q = dict(max_goals=max_goals, excluded=excluded, max_dist=max_dist, slack=slack)
            ref = search(graph, cells, FREE, [start], goals, **q)
            _same(finder.search([start], goals, goals_key=key, **q), ref)
    assert finder._field is not None and finder._field[0] == key


def test_field_follows_the_key_and_map_changes():
    """A new key (the frontier or blacklist changed) or a map change builds a new field: the
    answers stay those of the reference search on the current map."""
    rng = np.random.default_rng(5)
    size = 33
    graph = grid_graph((size, size))
    cells = _explored_maze(6, size, rng)
    finder = PathFinder(graph, cells, FREE, budget=0)
    free = [i for i, v in enumerate(cells) if v == FREE]
    for version in range(6):
        goals = _frontier(cells, graph)
        start = int(rng.choice(free))
        other = int(rng.choice(free))
        for s, k, slack in [(start, 16, 8), (other, 16, 8), (start, 1, -1), (other, 0, 2)]:
            ref = search(graph, cells, FREE, [s], goals, k, slack=slack)
            _same(finder.search([s], goals, k, slack=slack, goals_key=version), ref)
        opened = [i for i in rng.choice(graph.size, 40) if cells[i] == UNKNOWN]
        for i in opened:
            cells[i] = FREE
        finder.changed(opened)
