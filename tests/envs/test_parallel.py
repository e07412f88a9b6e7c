"""TunnelRescueParallelEnv: PettingZoo's own API and seed tests, and that it is the bench's
mission (same admissible moves, same Eq. 20 rewards, same failures)."""

from __future__ import annotations

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from swarmctl.bench.runs import suite_dir
from swarmctl.envs import TunnelRescueParallelEnv
from swarmctl.planning.reward import RewardParams
from swarmctl.wire.grid import N_ACTIONS, apply_action

MISSIONS = suite_dir()


def test_pettingzoo_parallel_api_test_passes_with_the_default_constructor():
    parallel_api_test(TunnelRescueParallelEnv(), num_cycles=1000)


def test_pettingzoo_parallel_seed_test_passes_with_the_default_constructor():
    parallel_seed_test(TunnelRescueParallelEnv)


def _random_episode(env, seed, steps):
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    yield obs, infos, None
    for _ in range(steps):
        if not env.agents:
            return
        # uniformly among the admissible actions
        actions = {a: int(rng.choice(np.flatnonzero(infos[a]["action_mask"]))) for a in env.agents}
        out = env.step(actions)
        infos = out[4]
        yield out[0], out[4], (actions, *out[1:4])


def test_action_mask_is_the_belief_admissibility_minus_occupied_cells():
    env = TunnelRescueParallelEnv(MISSIONS / "paper" / "road-3.yaml")
    checked = 0
    for _, infos, _ in _random_episode(env, 3, 300):
        engine = env.sim.engine
        for a in env.agents:
            here = engine.positions[a]
            others = {engine.positions[b] for b in engine.live if b != a}
            want = [
                k == 0
                or (
                    engine.belief.move_allowed(here, apply_action(here, k))
                    and apply_action(here, k) not in others
                )
                for k in range(N_ACTIONS)
            ]
            assert infos[a]["action_mask"].tolist() == [int(w) for w in want]
            checked += 1
    assert checked >= 300


def test_observation_is_own_cell_victims_relative_positions_and_the_belief_patch():
    env = TunnelRescueParallelEnv(MISSIONS / "tunnel-fire.yaml", patch_radius=3)
    for obs, _, _ in _random_episode(env, 1, 50):
        engine = env.sim.engine
        state = engine.belief.state
        for a in env.agents:
            o = obs[a]
            assert env.observation_space(a).contains(o)
            r, c = engine.positions[a]
            assert o["cell"].tolist() == [r, c]
            assert o["victims"].tolist() == [len(engine.found_victims), 3]
            others = [b for b in env.possible_agents if b != a]
            for row, b in zip(o["others"], others, strict=True):
                if b in engine.live:
                    br, bc = engine.positions[b]
                    assert row.tolist() == [1, br - r, bc - c]
                else:
                    assert row.tolist() == [0, 0, 0]
            for dr in range(-3, 4):
                for dc in range(-3, 4):
                    rr, cc = r + dr, c + dc
                    inside = 0 <= rr < state.shape[0] and 0 <= cc < state.shape[1]
                    assert o["patch"][dr + 3, dc + 3] == (state[rr, cc] if inside else 2)


def test_rewards_are_eq20_and_a_refused_move_costs_kappa():
    env = TunnelRescueParallelEnv(MISSIONS / "quickstart.yaml", stop_when="victims")
    p = RewardParams()
    allowed = {p.victim, p.victim * 2, -p.failure, -p.occupied, -p.revisit, -p.step}
    seen = set()
    for _, _, step in _random_episode(env, 0, 3000):
        if step is not None:
            seen |= set(step[1].values())
    assert seen <= allowed and {-p.step, p.victim} <= seen
    # a move into the other UAV's cell is refused: -kappa, and it holds
    env.reset()
    engine = env.sim.engine
    engine.positions["uav2"] = (2, 1)  # north of uav1 at (1, 1), both known free
    env.sim._sync()
    _, rewards, *_ = env.step({"uav1": 1, "uav2": 0})
    assert rewards["uav1"] == -p.occupied and engine.positions["uav1"] == (1, 1)


def test_a_uav_caught_by_the_fire_is_terminated_with_minus_rd_and_leaves_agents():
    env = TunnelRescueParallelEnv(MISSIONS / "tunnel-fire.yaml")
    env.reset()
    world = env.sim.mission.world
    seat = (2, 45)
    engine = env.sim.engine
    # fly uav1 next to the fire's seat by hand (the truth is free there at t=0)
    engine.positions["uav1"] = (2, 44)
    env.sim._sync()
    dt = env.sim.mission.step_duration_s
    while not world.blocked_at(engine.step * dt)[seat[0], seat[1] - 1] and env.agents:
        _, rewards, terms, truncs, infos = env.step({})
    assert "uav1" not in env.agents
    assert terms["uav1"] and infos["uav1"]["left"] == "hazard"
    assert rewards["uav1"] == -RewardParams().step - RewardParams().failure


def test_the_episode_ends_for_everyone_and_step_after_the_end_is_empty():
    env = TunnelRescueParallelEnv(MISSIONS / "quickstart.yaml", stop_when="victims")
    last = None
    for _, _, step in _random_episode(env, 0, 2000):
        last = step or last
    assert env.agents == []
    assert all(last[2].values()) and not any(last[3].values())
    assert len(env.sim.engine.found_victims) == 2
    assert env.step({}) == ({}, {}, {}, {}, {})


def test_bad_actions_are_rejected_with_the_agent_named():
    env = TunnelRescueParallelEnv()
    env.reset()
    with pytest.raises(ValueError, match="uav1"):
        env.step({"uav1": 9})
    with pytest.raises(ValueError, match="uav2"):
        env.step({"uav2": "north"})


def test_options_mission_switches_the_world_and_the_agents():
    env = TunnelRescueParallelEnv()
    obs, _ = env.reset(options={"mission": MISSIONS / "tunnel-fire.yaml"})
    assert env.possible_agents == ["uav1", "uav2", "uav3"] == sorted(obs)
    assert env.observation_space("uav3")["others"].shape == (2, 3)


def test_render_modes():
    env = TunnelRescueParallelEnv(render_mode="rgb_array")
    env.reset()
    image = env.render()
    rows, cols = env.sim.config.shape
    assert image.shape == (rows * 8, cols * 8, 3) and image.dtype == np.uint8
    text = TunnelRescueParallelEnv(render_mode="ansi")
    text.reset()
    lines = text.render().splitlines()
    assert len(lines) == rows + 1 and lines[-1].startswith("step 0")
    assert lines[rows - 1 - 1][1] == "1"  # uav1 at (1, 1), north up
    with pytest.raises(ValueError):
        TunnelRescueParallelEnv(render_mode="human")
