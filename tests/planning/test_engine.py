from __future__ import annotations

import numpy as np
import pytest

from swarmctl.errors import UserError
from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.oracle import lower_bounds
from swarmctl.planning.registry import ALGORITHMS, make_planner
from swarmctl.wire.grid import move_allowed

from .conftest import SENSOR, drive

STOCHASTIC = ("random", "gwo", "iql", "gwo-iql")


def test_registry_order_and_param_errors():
    assert ALGORITHMS == (
        "random",
        "gwo",
        "uce",
        "cme",
        "nearest-frontier",
        "minpos",
        "iql",
        "gwo-iql",
        "coordinated",
    )
    with pytest.raises(UserError, match=r"planner\.params\.bogus.*valid: .*alpha"):
        make_planner("gwo-iql", {"bogus": 1})
    with pytest.raises(UserError, match=r"planner\.params\.alpha"):
        make_planner("iql", {"alpha": 2.0})
    with pytest.raises(UserError, match=r"planner\.params\.mode"):
        make_planner("random", {"mode": "teleport"})
    with pytest.raises(UserError, match=r"planner\.algorithm"):
        make_planner("astar")


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("n_agents", [1, 3])
def test_every_algorithm_explores_every_reachable_cell(maze, algorithm, n_agents):
    free = [tuple(int(x) for x in c) for c in np.argwhere(~maze.blocked)][: n_agents * 3 : 3]
    starts = {f"u{i}": free[i] for i in range(n_agents)}
    engine = drive(maze, starts, algorithm, seed=3)
    assert engine.done_reason == "explored"
    assert engine.explored_cells == int(maze.reachable(list(starts.values())).sum())
    assert len(engine.found_victims) == len(maze.victims)
    bounds = lower_bounds(maze, starts, SENSOR)
    assert engine.step >= bounds.steps_to_full_map
    assert max(s for _, s in engine.found_victims.values()) >= bounds.steps_to_all_victims


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_decisions_are_admissible_and_reserved(rooms, algorithm):
    starts = {"a": (1, 1), "b": (1, 2), "c": (1, 3)}
    engine = drive(rooms, starts, algorithm, seed=1)
    by_step: dict[int, list] = {}
    for step, agent, a, b in engine.trace:
        by_step.setdefault(step, []).append((agent, a, b))
        assert move_allowed(rooms.blocked, a, b)
    for moves in by_step.values():
        ends = [b for _, _, b in moves]
        assert len(set(ends)) == len(ends)
        for _, a, b in moves:
            assert (b, a) not in {(x, y) for _, x, y in moves if (x, y) != (a, b)} or a == b


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_same_seed_same_trace(rooms, algorithm):
    starts = {"a": (1, 1), "b": (7, 1)}
    assert drive(rooms, starts, algorithm, 5).trace == drive(rooms, starts, algorithm, 5).trace


@pytest.mark.parametrize("algorithm", STOCHASTIC)
def test_different_seed_different_trace(maze, algorithm):
    starts = {"a": (1, 1)}
    traces = {tuple(drive(maze, starts, algorithm, s).trace) for s in range(4)}
    assert len(traces) > 1


def _engine(world, starts, algorithm="cme"):
    config = EngineConfig(
        shape=world.shape,
        agents=tuple(starts),
        starts=starts,
        sensor=SENSOR,
        n_victims=len(world.victims),
        max_steps=500,
    )
    engine = MissionEngine(config, make_planner(algorithm, {}, 0))
    engine.start({a: world.observe(c, 0.0, SENSOR) for a, c in starts.items()})
    return engine


def test_fail_lose_rejoin(rooms):
    engine = _engine(rooms, {"a": (1, 1), "b": (7, 1)}, "gwo-iql")
    moves = engine.decide()
    engine.advance({a: rooms.observe(c, 0.0, SENSOR) for a, c in moves.items()})
    engine.lose("b")
    assert engine.live == ("a",) and engine.target_of("b") is None
    moves = engine.decide()
    assert set(moves) == {"a"}
    engine.advance({"a": rooms.observe(moves["a"], 0.0, SENSOR)})
    engine.rejoin("b", rooms.observe((7, 2), 0.0, SENSOR))
    assert engine.live == ("a", "b") and engine.positions["b"] == (7, 2)
    q = engine.planner.tables["a"].q
    before = q.copy()
    engine.fail("a", "motor")
    assert engine.live == ("b",) and engine.failed == {"a": "motor"}
    assert (q < before).sum() == 1  # the -r_d terminal update of a's last action
    engine.fail("b", "battery")
    assert engine.done and engine.done_reason == "fleet_lost"


def test_battery_fails_an_agent_in_the_engine(rooms):
    starts = {"a": (1, 1)}
    config = EngineConfig(
        shape=rooms.shape,
        agents=("a",),
        starts=starts,
        sensor=SENSOR,
        n_victims=3,
        max_steps=500,
        battery_steps=5,
    )
    engine = MissionEngine(config, make_planner("nearest-frontier", {}, 0))
    engine.start({"a": rooms.observe((1, 1), 0.0, SENSOR)})
    rewards = []
    while not engine.done:
        moves = engine.decide()
        rewards.append(engine.advance({"a": rooms.observe(moves["a"], 0.0, SENSOR)}).rewards["a"])
    assert engine.done_reason == "fleet_lost" and engine.failed == {"a": "battery depleted"}
    assert rewards[-1] == -20 and engine.step == 5


def test_wall_collision_is_counted_when_the_truth_refuses_a_move(rooms):
    engine = _engine(rooms, {"a": (1, 1)}, "nearest-frontier")
    moves = engine.decide()
    report = engine.advance({"a": rooms.observe((1, 1), 0.0, SENSOR)})  # did not move
    assert moves["a"] != (1, 1)
    assert report.wall_collisions == ("a",) and engine.collisions == 1 and report.rewards["a"] == -3


def test_q_tables_save_and_load_carry_learning(rooms, tmp_path):
    starts = {"a": (1, 1)}
    first = drive(rooms, starts, "gwo-iql", 0)
    first.planner.save(tmp_path / "q.npz")
    planner = make_planner("gwo-iql", {}, 0)
    planner.load(tmp_path / "q.npz")
    config = EngineConfig(
        shape=rooms.shape, agents=("a",), starts=starts, sensor=SENSOR, n_victims=3, max_steps=500
    )
    engine = MissionEngine(config, planner)
    engine.start({"a": rooms.observe((1, 1), 0.0, SENSOR)})
    assert np.array_equal(planner.tables["a"].q, first.planner.tables["a"].q)
    assert planner.steps["a"] == first.planner.steps["a"]
    with pytest.raises(UserError, match="qtable_out"):
        make_planner("cme").save(tmp_path / "x.npz")


def test_decisions_since_gives_one_joint_step_and_a_copy(rooms):
    starts = {"a": (1, 1), "b": (7, 1)}
    config = EngineConfig(
        shape=rooms.shape,
        agents=tuple(starts),
        starts=starts,
        sensor=SENSOR,
        n_victims=len(rooms.victims),
        max_steps=50,
    )
    engine = MissionEngine(config, make_planner("gwo", {}, 0))
    engine.start({a: rooms.observe(c, 0.0, SENSOR) for a, c in starts.items()})
    before = engine.decisions_made
    moves = engine.decide()
    step = engine.decisions_since(before)
    assert [(s, a, to) for s, a, _, to in step] == [(0, a, moves[a]) for a in ("a", "b")]
    step.clear()
    assert len(engine.decisions_since(before)) == 2
    engine.advance({a: rooms.observe(c, 0.0, SENSOR) for a, c in moves.items()})
    nxt = engine.decisions_made
    engine.decide()
    assert [s for s, *_ in engine.decisions_since(nxt)] == [1, 1]
    assert engine.trace[:2] == tuple(engine.decisions_since(before)[:2])


def test_cme_utility_is_the_product_of_one_discount_per_assigned_target_in_order():
    """Burgard's discounted utility, all pairs at once, equals multiplying the discounts of the
    assigned targets one after another (bit for bit: the planner's argmax sees equal floats)."""
    from swarmctl.planning.algorithms.cme import discounted_utility

    rng = np.random.default_rng(5)
    for _ in range(300):
        points = rng.integers(0, 30, (int(rng.integers(1, 17)), 2)).astype(float)
        assigned = rng.integers(0, 30, (int(rng.integers(0, 8)), 2)).astype(float)
        radius = float(rng.choice([2.5, 3.0, 5.0]))
        expect = np.ones(points.shape[0])
        for t in assigned:
            near = 1.0 - np.hypot(*(points - t).T) / radius
            expect *= 1.0 - np.maximum(near, 0.0)
        assert discounted_utility(points, assigned, radius).tobytes() == expect.tobytes()
