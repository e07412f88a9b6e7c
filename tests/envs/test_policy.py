"""A planner acting in the environment reproduces ``swarmctl bench``: same seeds, same steps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from swarmctl.bench.runs import BenchConfig, run_bench, suite_dir
from swarmctl.bench.simulate import run_mission
from swarmctl.envs import PlannerPolicy, TunnelRescueParallelEnv
from swarmctl.planning.qtable import load_tables

MISSIONS = (suite_dir() / "quickstart.yaml", suite_dir() / "tunnel-fire.yaml")
ALGORITHMS = ("gwo-iql", "random", "cme", "iql")


def _episode(path, algorithm, seed):
    env = TunnelRescueParallelEnv(path)
    mission = env.sim.mission
    params = mission.planner.params if algorithm == mission.planner.algorithm else {}
    policy = PlannerPolicy(algorithm, params, seed)
    obs, _ = policy.reset(env, seed=seed)
    returns = dict.fromkeys(env.possible_agents, 0.0)
    while env.agents:
        obs, rewards, *_ = env.step(policy(obs))
        for a, r in rewards.items():
            returns[a] += r
    engine = env.sim.engine
    all_found = len(engine.found_victims) == env.sim.n_victims
    steps_all = max(s for _, s in engine.found_victims.values()) if all_found else None
    return engine, steps_all, returns


@pytest.fixture(scope="module")
def bench():
    config = BenchConfig(missions=MISSIONS, algorithms=ALGORITHMS, runs=1, seed=7, jobs=1)
    return run_bench(config)


@pytest.mark.parametrize("m", range(len(MISSIONS)), ids=lambda m: MISSIONS[m].stem)
def test_env_plus_planner_reproduces_bench_step_counts(bench, m):
    scenario = bench.scenarios[m]
    compared = 0
    for record in scenario.records:
        engine, steps_all, _ = _episode(MISSIONS[m], record.algorithm, record.seed)
        got = (engine.step, steps_all, engine.collisions, engine.revisits, engine.done_reason)
        want = (
            record.steps,
            record.steps_to_all_victims,
            record.collisions,
            record.revisits,
            record.done_reason,
        )
        assert got == want, (record.algorithm, record.seed)
        compared += 1
    assert compared == len(ALGORITHMS)


def test_the_wrapped_learner_ends_with_the_q_tables_bench_ends_with(tmp_path):
    env = TunnelRescueParallelEnv(MISSIONS[1])
    policy = PlannerPolicy("gwo-iql", seed=3)
    obs, _ = policy.reset(env)
    while env.agents:
        obs, *_ = env.step(policy(obs))
    mission = env.sim.mission.with_planner("gwo-iql", 3, {})
    out = tmp_path / "q.npz"
    run_mission(
        dataclasses.replace(mission, planner=dataclasses.replace(mission.planner, qtable_out=out))
    )
    qs, steps = load_tables(out)
    learnt = policy.planner.tables
    assert set(qs) == set(learnt) == {"uav1", "uav2", "uav3"}
    for agent, q in qs.items():
        assert np.array_equal(q, learnt[agent].q)
        assert steps[agent] == policy.planner.steps[agent]
    assert any((q != policy.planner.q_init).any() for q in qs.values())
