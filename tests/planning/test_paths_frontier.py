from __future__ import annotations

import numpy as np

from swarmctl.planning.belief import FREE, BeliefMap
from swarmctl.planning.frontier_cells import frontier_mask
from swarmctl.planning.paths import UNREACHABLE, distance_field, grid_graph, search
from swarmctl.world import World, generate

from .conftest import SENSOR


def test_distance_field_counts_diagonals_as_one_step_and_never_cuts_corners():
    passable = np.ones((3, 3), bool)
    assert distance_field(passable, [(0, 0)])[2, 2] == 2
    passable[0, 1] = False
    passable[1, 0] = False  # (0,0) walled in: its only diagonal cuts two corners
    d = distance_field(passable, [(0, 0)])
    assert d[1, 1] == UNREACHABLE and d[0, 0] == 0
    passable = np.ones((3, 3), bool)
    passable[1, 0] = False  # one side blocked is enough to forbid the diagonal
    assert distance_field(passable, [(0, 0)])[1, 1] == 2


def test_distance_field_matches_search_tree_and_paths_are_admissible():
    blocked = generate("maze", 1, rows=21, cols=21)
    d = distance_field(~blocked, [(1, 1)])
    graph = grid_graph(blocked.shape)
    ok = bytearray((~blocked).astype(np.uint8).tobytes())
    tree = search(graph, ok, 1, [graph.index((1, 1))])
    far = max(tree.parent, key=lambda i: len(tree.path_to(i)))
    path = tree.path_to(far)
    assert len(path) == d.reshape(-1)[far] == d.max()
    prev = (1, 1)
    for i in path:
        cell = graph.cell(i)
        dr, dc = cell[0] - prev[0], cell[1] - prev[1]
        assert max(abs(dr), abs(dc)) == 1 and not blocked[cell]
        if dr and dc:
            assert not blocked[prev[0] + dr, prev[1]] and not blocked[prev[0], prev[1] + dc]
        prev = cell


def test_search_returns_goals_in_distance_order_and_stops_after_k():
    passable = bytearray([1] * 25)
    graph = grid_graph((5, 5))
    goals = {graph.index((0, 4)), graph.index((4, 4)), graph.index((2, 1))}
    tree = search(graph, passable, 1, [graph.index((2, 0))], goals, 2)
    assert [graph.cell(g) for g, _, _ in tree.goals] == [(2, 1), (0, 4)] or [
        graph.cell(g) for g, _, _ in tree.goals
    ] == [(2, 1), (4, 4)]
    dists = [d for _, d, _ in tree.goals]
    assert dists == sorted(dists) and len(tree.goals) == 2


def test_incremental_frontier_equals_eq23_on_the_whole_grid():
    blocked = generate("maze", 2, rows=21, cols=21)
    world = World(blocked, [])
    belief = BeliefMap(world.shape, SENSOR)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(0)
    for r, c in free[rng.choice(len(free), 60, replace=False)]:
        belief.integrate(world.observe((int(r), int(c)), 0.0, SENSOR))
        expect = {int(i) for i in np.flatnonzero(frontier_mask(belief.state))}
        assert belief.frontier.cells == expect
    assert belief.free_count == int((belief.state == FREE).sum())


def test_frontier_is_unknown_cells_sharing_an_edge_with_known_free():
    state = np.zeros((3, 3), np.uint8)
    state[1, 1] = FREE
    mask = frontier_mask(state)
    assert mask[0, 1] and mask[1, 0] and mask[2, 1] and mask[1, 2]
    assert not mask[0, 0] and not mask[1, 1]
