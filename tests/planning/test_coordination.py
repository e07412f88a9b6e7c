from __future__ import annotations

import itertools

import numpy as np
import pytest

from swarmctl.errors import UserError
from swarmctl.planning.coordination import assign_clusters
from swarmctl.planning.registry import make_planner
from swarmctl.world import World

from .conftest import SENSOR, drive, parse


@pytest.mark.parametrize("shape", [(3, 3), (2, 4), (3, 5)])
def test_one_to_one_assignment_is_the_brute_force_optimum(shape):
    rng = np.random.default_rng(shape[1])
    for _ in range(20):
        cost = rng.integers(0, 30, size=shape).astype(float)
        picks = assign_clusters(cost, share_penalty=0.0)
        assert len(set(picks)) == shape[0]
        best = min(
            sum(cost[i, k] for i, k in enumerate(p))
            for p in itertools.permutations(range(shape[1]), shape[0])
        )
        assert sum(cost[i, k] for i, k in enumerate(picks)) == best


def test_agents_left_over_share_the_cheapest_clusters_penalised_by_load():
    cost = np.array([[1.0, 50.0], [2.0, 3.0], [1.0, 4.0], [1.0, 40.0]])
    picks = assign_clusters(cost, share_penalty=10.0)
    # round 1 (one to one): agents 0 and 1 take clusters 0 and 1 (1 + 3, the optimum);
    # round 2, each cluster 10 dearer: agent 2 -> 1 (14) and agent 3 -> 0 (11) = 25 < 11 + 50
    assert picks == [0, 1, 1, 0]


CORRIDOR = [
    "###########",
    "#....V....#",
    "#####.#####",
    "#####.#####",
    "#####V#####",
    "###########",
]


def test_two_uavs_at_a_fork_take_different_branches():
    blocked, victims = parse(CORRIDOR)
    world = World(blocked, victims)
    starts = {"a": (3, 5), "b": (4, 5)}
    engine = drive(world, starts, "coordinated", max_steps=200)
    assert engine.done_reason == "explored"
    ends = {a: {b[1] for _, x, _, b in engine.trace if x == a and b[0] == 1} for a in starts}
    west = [a for a in starts if 1 in ends[a]]
    east = [a for a in starts if 9 in ends[a]]
    assert len(west) == len(east) == 1 and west != east, ends


def test_coordinated_is_deterministic_and_seed_free(rooms):
    starts = {"a": (1, 1), "b": (7, 1)}
    t0 = drive(rooms, starts, "coordinated", 0).trace
    assert t0 == drive(rooms, starts, "coordinated", 7).trace


def test_gwo_iql_guide_parameter():
    assert make_planner("gwo-iql").params.guide == "gwo"  # the paper's method by default
    with pytest.raises(UserError, match=r"planner\.params\.guide"):
        make_planner("gwo-iql", {"guide": "oracle"})
    with pytest.raises(UserError, match=r"planner\.params\.w_pocket"):
        make_planner("coordinated", {"w_pocket": -1})


def test_gwo_iql_with_the_coordinated_guide_explores_every_cell(rooms):
    starts = {"a": (1, 1), "b": (7, 1)}
    engine = drive(rooms, starts, "gwo-iql", 2, params={"guide": "coordinated"})
    assert engine.done_reason == "explored"
    assert engine.explored_cells == int(rooms.reachable(list(starts.values())).sum())
    plain = drive(rooms, starts, "gwo-iql", 2)
    assert plain.trace != engine.trace


def test_a_lost_uav_gives_its_cluster_back_and_a_rejoined_one_gets_a_target(rooms):
    from swarmctl.planning.engine import EngineConfig, MissionEngine

    starts = {"a": (1, 1), "b": (7, 1)}
    config = EngineConfig(
        shape=rooms.shape,
        agents=("a", "b"),
        starts=starts,
        sensor=SENSOR,
        n_victims=len(rooms.victims),
        max_steps=500,
    )
    engine = MissionEngine(config, make_planner("coordinated"))
    engine.start({a: rooms.observe(c, 0.0, SENSOR) for a, c in starts.items()})
    moves = engine.decide()
    engine.advance({a: rooms.observe(c, 0.0, SENSOR) for a, c in moves.items()})
    engine.lose("b")
    assert engine.target_of("b") is None
    moves = engine.decide()
    assert set(moves) == {"a"}
    engine.advance({"a": rooms.observe(moves["a"], 0.0, SENSOR)})
    engine.rejoin("b", rooms.observe((7, 2), 0.0, SENSOR))
    engine.decide()
    assert engine.target_of("b") is not None and engine.target_of("b") != engine.target_of("a")


def test_routes_handed_to_the_navigator_are_the_ones_its_own_search_takes(maze, monkeypatch):
    """The assignment gives each UAV with a new target the route read from the tree it
    already searched, so the navigator need not search again: that route must be the one the
    navigator's own search would take to the same target."""
    from swarmctl.planning.coordination import Coordinator

    assign = Coordinator.assign
    checked = []

    def checking(self, view, nav):
        before = dict(nav.routes)
        targets = assign(self, view, nav)
        for a, route in nav.routes.items():
            if before.get(a) is route:
                continue  # kept, not handed over
            result = nav.search(view, a, 0)
            goal = next(g for g in result.goals if g[0] == route.target)
            assert route.path == result.path_to(goal[2])
            checked.append(a)
        return targets

    monkeypatch.setattr(Coordinator, "assign", checking)
    engine = drive(maze, {"a": (1, 1), "b": (1, 2), "c": (2, 1)}, "coordinated")
    assert engine.done_reason == "explored"
    assert len(checked) > 20
