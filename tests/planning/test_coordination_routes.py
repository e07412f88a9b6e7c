"""The min-max routes of ``coordinated`` (``planner.params.route_fleet``): their order and
split on hand-made cost matrices, the cluster distances on a real belief, and a run."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from swarmctl.planning.belief import FREE
from swarmctl.planning.compiled import face_table
from swarmctl.planning.coordination import (
    CoordinationParams,
    cluster_distances,
    cluster_side,
)
from swarmctl.planning.paths import distance_field
from swarmctl.planning.route import plan_routes, two_opt
from swarmctl.world import World

from .conftest import drive, parse
from .test_coordination import CORRIDOR


def line(agents: list[float], clusters: list[float]) -> tuple[np.ndarray, np.ndarray]:
    """Start and between costs of agents and clusters on a line (steps = distance)."""
    a = np.asarray(agents, dtype=float)[:, None]
    c = np.asarray(clusters, dtype=float)
    return np.abs(a - c[None, :]), np.abs(c[:, None] - c[None, :])


def open_length(start: np.ndarray, between: np.ndarray, route: list[int]) -> float:
    legs = sum(between[x, y] for x, y in itertools.pairwise(route))
    return float(start[route[0]] + legs) if route else 0.0


def test_two_uavs_with_clusters_on_both_sides_each_go_their_own_way():
    clusters = [2, 15, 4, 17, 6, 19]  # left: indices 0, 2, 4; right: 1, 3, 5
    start, between = line([10, 11], clusters)
    routes = plan_routes(start, between, np.zeros(6))
    assert routes == [[4, 2, 0], [1, 3, 5]]  # each side in order, from near to far


def test_a_three_cluster_corridor_is_visited_in_order_not_zigzag():
    start, between = line([0], [6, 2, 4])
    assert plan_routes(start, between, np.zeros(3)) == [[1, 2, 0]]  # 2, 4, 6


def test_the_short_side_first_when_the_nearest_cluster_is_on_the_long_side():
    # from 5: clusters at 3 and 0 on one side, 8 on the other; nearest first (3, 0, 8) is
    # 2 + 3 + 8 = 13 steps, the short side first (8, 3, 0) 3 + 5 + 3 = 11
    start, between = line([5], [3, 8, 0])
    routes = plan_routes(start, between, np.zeros(3))
    assert routes == [[1, 0, 2]]
    assert open_length(start[0], between, routes[0]) == 11


@pytest.mark.parametrize("seed", range(10))
def test_one_uav_route_is_the_brute_force_optimum_on_a_line(seed):
    rng = np.random.default_rng(seed)
    clusters = rng.choice(40, size=5, replace=False).tolist()
    start, between = line([int(rng.integers(40))], clusters)
    (route,) = plan_routes(start, between, np.zeros(5))
    assert sorted(route) == list(range(5))
    best = min(open_length(start[0], between, list(p)) for p in itertools.permutations(range(5)))
    assert open_length(start[0], between, route) == best


def test_the_longest_route_is_no_longer_than_one_uav_doing_everything():
    rng = np.random.default_rng(3)
    points = rng.integers(0, 30, size=(8, 2)).astype(float)
    uavs = np.array([[0.0, 0.0], [29.0, 29.0]])
    start = np.abs(uavs[:, None, :] - points[None, :, :]).max(axis=2)  # Chebyshev steps
    between = np.abs(points[:, None, :] - points[None, :, :]).max(axis=2)
    routes = plan_routes(start, between, np.zeros(8))
    assert sorted(k for r in routes for k in r) == list(range(8))  # every cluster once
    longest = max(open_length(start[a], between, r) for a, r in enumerate(routes))
    (alone,) = plan_routes(start[:1], between, np.zeros(8))
    assert longest < open_length(start[0], between, alone)


def test_two_opt_uncrosses_a_route_and_keeps_a_committed_first_stop():
    start, between = line([0], [1, 2, 3, 4])
    assert two_opt(start[0], between, [3, 2, 1, 0], fixed=False) == [0, 1, 2, 3]
    # from 0: 2, 1, 3, 4 (2 + 1 + 2 + 1) beats 2, 4, 3, 1 (2 + 2 + 1 + 2 = 7), 2 kept first
    assert two_opt(start[0], between, [1, 3, 2, 0], fixed=True) == [1, 0, 2, 3]


def test_a_committed_cluster_stays_first():
    start, between = line([0], [6, 2, 4])
    assert plan_routes(start, between, np.zeros(3), first=[0])[0][0] == 0


def test_unreachable_clusters_are_left_out():
    start, between = line([0, 1], [2, 3, 4])
    start[:, 2] = 1e9
    between[2, :] = between[:, 2] = 1e9
    between[2, 2] = 0
    routes = plan_routes(start, between, np.zeros(3))
    assert 2 not in {k for r in routes for k in r}


def test_cluster_distances_are_lengths_of_real_paths(rooms):
    starts = {"a": (1, 1), "b": (7, 1)}
    engine = drive(rooms, starts, "coordinated", max_steps=12)
    belief = engine.belief
    front = np.sort(np.array(sorted(belief.frontier.cells - belief.blacklist)))
    side = cluster_side(CoordinationParams(), belief)
    cols = belief.shape[1]
    r, c = np.divmod(front, cols)
    _, label = np.unique((r // side) * (-(-cols // side)) + c // side, return_inverse=True)
    n = int(label.max()) + 1
    between = cluster_distances(belief, front, label, n)
    assert np.array_equal(between, between.T)
    free = belief.state == FREE
    faces = face_table(belief.shape)
    approach = [
        [int(x) for x in faces[front[label == k]].ravel() if x < free.size and belief.cells[x]]
        for k in range(n)
    ]
    for k in range(n):
        field = distance_field(free, [divmod(x, cols) for x in approach[k]]).ravel()
        for m in range(n):
            near = [field[x] for x in approach[m] if belief.cells[x] == FREE and field[x] >= 0]
            if near:  # connected: never shorter than the shortest path between the two
                assert min(near) <= between[k, m] < 1e9


def test_coordinated_with_routes_splits_at_a_fork_and_explores_everything():
    blocked, victims = parse(CORRIDOR)
    world = World(blocked, victims)
    starts = {"a": (3, 5), "b": (4, 5)}
    params = {"route_fleet": 8}
    engine = drive(world, starts, "coordinated", max_steps=200, params=params)
    assert engine.done_reason == "explored"
    ends = {a: {b[1] for _, x, _, b in engine.trace if x == a and b[0] == 1} for a in starts}
    assert {1 in ends["a"], 1 in ends["b"]} == {True, False}, ends  # one of them goes west
    assert {9 in ends["a"], 9 in ends["b"]} == {True, False}, ends  # the other east
    assert drive(world, starts, "coordinated", 5, 200, params).trace == engine.trace
