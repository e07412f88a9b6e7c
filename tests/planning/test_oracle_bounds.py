"""The oracle's bounds against brute-force optima on small maps (relaxation: UAVs ignore each
other, the map is known)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from swarmctl.planning.bridge_bound import bridge_bound
from swarmctl.planning.flow_bound import flow_bound
from swarmctl.planning.oracle import (
    SeenFrom,
    full_map_bound,
    lower_bounds,
    reveal_bound,
    tree_bound,
)
from swarmctl.wire.grid import ACTIONS, move_allowed
from swarmctl.wire.sensor import visible_free_cells
from swarmctl.world import World, generate

from .conftest import SENSOR, parse

SMALL = [
    [
        "#########",
        "#...#..V#",
        "#.#...#.#",
        "#V#.#...#",
        "#########",
    ],
    [
        "########",
        "#V....##",
        "###.#.##",
        "#...#..#",
        "#.###V.#",
        "########",
    ],
    [
        "#######",
        "#..V..#",
        "#.###.#",
        "#V#.#.#",
        "#...#V#",
        "#######",
    ],
]


def _vis(blocked, cells):
    return {
        c: frozenset(map(tuple, visible_free_cells(blocked, c, SENSOR).tolist())) for c in cells
    }


def _brute(blocked, starts, goal_done):
    """Fewest joint steps until ``goal_done(seen cells)``: BFS over (cells, seen set)."""
    free = [tuple(int(x) for x in c) for c in np.argwhere(~blocked)]
    vis = _vis(blocked, free)
    start = (tuple(starts), frozenset().union(*(vis[c] for c in starts)))
    frontier, seen_states, step = [start], {start}, 0
    while frontier:
        if any(goal_done(s) for _, s in frontier):
            return step
        nxt = []
        for cells, seen in frontier:
            options = [
                [b for dr, dc in ACTIONS if move_allowed(blocked, a, b := (a[0] + dr, a[1] + dc))]
                for a in cells
            ]
            for move in itertools.product(*options):
                state = (move, seen.union(*(vis[c] for c in move)))
                if state not in seen_states:
                    seen_states.add(state)
                    nxt.append(state)
        frontier, step = nxt, step + 1
        assert step < 60
    raise AssertionError("goal never reached")


@pytest.mark.parametrize("rows", SMALL)
@pytest.mark.parametrize("starts", [[(1, 1)], [(1, 1), (1, 2)]])
def test_victim_bound_is_the_brute_force_optimum_of_the_relaxation(rows, starts):
    blocked, victims = parse(rows)
    world = World(blocked, victims)
    want = set(victims)
    exact = _brute(blocked, starts, lambda seen: want <= seen)
    assert lower_bounds(world, starts, SENSOR).steps_to_all_victims == exact


@pytest.mark.parametrize("rows", SMALL)
@pytest.mark.parametrize("starts", [[(1, 1)], [(1, 1), (1, 2)]])
def test_every_whole_map_bound_is_at_most_the_brute_force_optimum(rows, starts):
    blocked, victims = parse(rows)
    free = {tuple(int(x) for x in c) for c in np.argwhere(~blocked)}
    exact = _brute(blocked, starts, lambda seen: free <= seen)
    seen = SeenFrom(blocked, starts, SENSOR)
    parts = (
        reveal_bound(seen, len(starts)),
        tree_bound(seen, len(starts)),
        bridge_bound(blocked, seen.reach, seen.starts, seen.seen_from),
        flow_bound(seen, len(starts)),
    )
    assert all(0 <= p <= exact for p in parts) and max(parts) > 0, (parts, exact)
    bound = full_map_bound(seen, len(starts))
    assert bound == lower_bounds(World(blocked, victims), starts, SENSOR).steps_to_full_map
    assert bound <= exact
    assert bound >= exact / 2  # tight on these maps


def test_tree_bound_counts_the_way_back_out_of_dead_ends():
    # a start in the middle of a corridor with two long arms: one arm must be walked twice
    blocked, _ = parse(["#" * 23, "#" + "." * 21 + "#", "#" * 23])
    seen = SeenFrom(blocked, [(1, 11)], SENSOR)
    # each arm's far end is seen from 9 cells away: the MST (root to both ends) is 18, the
    # bridges bound 9 there and back + 9 = 27, which is the optimum
    assert tree_bound(seen, 1) == 18
    assert bridge_bound(blocked, seen.reach, seen.starts, seen.seen_from) == 27
    assert full_map_bound(seen, 1) == 27 == _brute(blocked, [(1, 11)], lambda s: len(s) == 21)


LADDER = ["#########", "#.......#", "#.#.#.#.#", "#.......#", "#########"]
RING = [
    "##########",
    "#........#",
    "#.######.#",
    "#.#....#.#",
    "#.#.##.#.#",
    "#...##...#",
    "##########",
]


@pytest.mark.parametrize(("rows", "exact"), [(LADDER, 13), (RING, 23)])
def test_flow_bound_prices_the_whole_map_where_the_others_see_one_part(rows, exact):
    # the ladder's two rails and rungs, the ring and the room inside it: every other bound
    # sees the farthest cell or one corridor; the covering flow walks all of them
    blocked, _ = parse(rows)
    free = {tuple(int(x) for x in c) for c in np.argwhere(~blocked)}
    assert _brute(blocked, [(1, 1)], lambda s: free <= s) == exact
    seen = SeenFrom(blocked, [(1, 1)], SENSOR)
    others = (
        int(seen.first[np.flatnonzero(seen.reach.reshape(-1))].max()),
        reveal_bound(seen, 1),
        tree_bound(seen, 1),
        bridge_bound(blocked, seen.reach, seen.starts, seen.seen_from),
    )
    flow = flow_bound(seen, 1)
    assert max(others) <= exact * 0.6 < exact - 1 <= flow <= exact
    assert full_map_bound(seen, 1) == flow


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bounds_on_generated_small_mazes_against_brute_force(seed):
    blocked = generate("maze", seed, rows=9, cols=9, loop_fraction=0.1)
    free = [tuple(int(x) for x in c) for c in np.argwhere(~blocked)]
    starts = [free[0]]
    victims = [free[-1], free[len(free) // 2]]
    world = World(blocked, victims)
    bounds = lower_bounds(world, starts, SENSOR)
    cells = set(free)
    assert bounds.steps_to_all_victims == _brute(blocked, starts, lambda s: set(victims) <= s)
    exact = _brute(blocked, starts, lambda s: cells <= s)
    assert exact / 2 <= bounds.steps_to_full_map <= exact
