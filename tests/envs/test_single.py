"""TunnelRescueEnv: Gymnasium's own environment checker, and the joint action."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from swarmctl.bench.runs import suite_dir
from swarmctl.envs import TunnelRescueEnv, TunnelRescueParallelEnv
from swarmctl.envs.single import ENV_ID


def test_gymnasium_check_env_passes_with_the_default_constructor():
    check_env(TunnelRescueEnv())


@pytest.mark.filterwarnings("error")
def test_check_env_passes_through_gymnasium_make_with_both_render_modes():
    check_env(gym.make(ENV_ID, render_mode="ansi").unwrapped, skip_render_check=False)
    check_env(gym.make(ENV_ID, render_mode="rgb_array").unwrapped, skip_render_check=False)


def test_joint_action_steps_like_the_parallel_env_and_sums_the_rewards():
    mission = suite_dir() / "paper" / "road-3.yaml"
    single, parallel = TunnelRescueEnv(mission), TunnelRescueParallelEnv(mission)
    obs, info = single.reset(seed=0)
    pobs, pinfo = parallel.reset(seed=0)
    rng = np.random.default_rng(5)
    for _ in range(200):
        action = np.array([rng.choice(np.flatnonzero(m)) for m in info["action_mask"]])
        obs, reward, terminated, truncated, info = single.step(action)
        pobs, prew, pterm, ptrunc, pinfo = parallel.step(
            {a: int(action[i]) for i, a in enumerate(parallel.possible_agents)}
        )
        assert reward == sum(prew.values())
        for i, a in enumerate(parallel.possible_agents):
            assert obs["cells"][i].tolist() == pobs[a]["cell"].tolist()
            assert (obs["patches"][i] == pobs[a]["patch"]).all()
            assert info["action_mask"][i].tolist() == pinfo[a]["action_mask"].tolist()
        if terminated or truncated:
            break


def test_bad_joint_action_is_a_value_error():
    env = TunnelRescueEnv()
    env.reset()
    with pytest.raises(ValueError, match="shape"):
        env.step(np.array([0, 0, 0]))
    with pytest.raises(ValueError, match="outside"):
        env.step(np.array([0, 9]))
