"""Q-tables carried over missions through ``planner.qtable_out`` / ``qtable_in`` really transfer
what was learnt: the next mission starts from the saved values and acts on them."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from swarmctl.bench.simulate import run_mission
from swarmctl.mission import Mission, load_mission
from swarmctl.planning.paths import grid_graph
from swarmctl.planning.qtable import load_tables
from swarmctl.planning.registry import make_planner
from swarmctl.wire.grid import action_between

MAZE_1 = Path(__file__).resolve().parents[2] / "missions" / "paper" / "maze-1.yaml"
GREEDY = {"epsilon_start": 0.0, "epsilon_end": 0.0}


def _tables(mission: Mission, q_in: Path | None, q_out: Path | None) -> Mission:
    spec = dataclasses.replace(mission.planner, qtable_in=q_in, qtable_out=q_out)
    return dataclasses.replace(mission, planner=spec)


def test_a_carried_table_starts_where_the_last_mission_ended_and_steers(tmp_path):
    mission = load_mission(MAZE_1).with_planner("gwo-iql", 0)
    saved_path = tmp_path / "q.npz"
    run_mission(_tables(mission, None, saved_path), stop_when="victims")
    saved = load_tables(saved_path)[0]["uav1"]
    q_init = make_planner("gwo-iql").q_init
    assert np.count_nonzero(saved > q_init) > 0  # the victim's reward was learnt

    # what run_mission does with qtable_in: load, then the engine's reset
    planner = make_planner("gwo-iql", {}, 1)
    planner.load(saved_path)
    planner.reset(mission.world.shape, ("uav1",), len(mission.world.victims))
    np.testing.assert_array_equal(planner.tables["uav1"].q, saved)
    fresh_planner = make_planner("gwo-iql", {}, 1)
    fresh_planner.reset(mission.world.shape, ("uav1",), len(mission.world.victims))
    assert not np.array_equal(fresh_planner.tables["uav1"].q, saved)

    # with no exploration, a fresh and a loaded table act alike until a learnt value decides
    greedy = mission.with_planner(seed=1, params=GREEDY)
    loaded = run_mission(_tables(greedy, saved_path, None), stop_when="victims", keep_trace=True)
    fresh = run_mission(greedy, stop_when="victims", keep_trace=True)
    assert loaded.trace != fresh.trace
    pairs = zip(loaded.trace, fresh.trace, strict=False)
    k = next(i for i, (x, y) in enumerate(pairs) if x != y)
    _, _, here, there = loaded.trace[k]
    state = grid_graph(mission.world.shape).index(here) * (len(mission.world.victims) + 1)
    assert saved[state, action_between(here, there)] > q_init  # the learnt value chose it
    assert loaded.steps_to_all_victims < fresh.steps_to_all_victims
