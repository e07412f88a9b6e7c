"""``TunnelRescueEnv``: the whole fleet as one Gymnasium agent with a joint action.

For single-agent learners (and one-UAV missions, where it is simply that UAV). Action:
``MultiDiscrete([9] * n_uavs)``, one ``grid.ACTIONS`` index per UAV in fleet order (a UAV that
left ignores its entry). Observation: ``cells`` ``(n, 2)``, ``live`` ``(n,)``, ``victims`` (found,
in the mission) and ``patches`` ``(n, 2r+1, 2r+1)`` as in the parallel environment. Reward: the
fleet's Eq. 20 rewards summed. ``info["action_mask"]`` is ``(n, 9)``. Terminated at the
mission's end, truncated at ``limits.max_steps``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from swarmctl.envs import render
from swarmctl.envs.core import DEFAULT_PATCH_RADIUS, RescueSim
from swarmctl.envs.parallel import RENDER_MODES, checked_render_mode
from swarmctl.mission import Mission


class TunnelRescueEnv(gym.Env):
    """The mission's fleet as one agent on the bench's engine, world and reward.

    Args: as :class:`~swarmctl.envs.parallel.TunnelRescueParallelEnv`.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 4}

    def __init__(
        self,
        mission: Mission | str | Path | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        stop_when: str = "explored",
        patch_radius: int = DEFAULT_PATCH_RADIUS,
    ) -> None:
        self.render_mode = checked_render_mode(render_mode)
        self.sim = RescueSim(mission, stop_when, patch_radius)
        n = len(self.sim.agents_all)
        rows, cols = self.sim.config.shape
        side = 2 * self.sim.patch_radius + 1
        high = np.tile(np.array([rows - 1, cols - 1], dtype=np.int64), (n, 1))
        self.observation_space = spaces.Dict(
            {
                "cells": spaces.Box(np.zeros_like(high), high, dtype=np.int64),
                "live": spaces.MultiBinary(n),
                "victims": spaces.Box(0, self.sim.n_victims, shape=(2,), dtype=np.int64),
                "patches": spaces.Box(0, 2, shape=(n, side, side), dtype=np.uint8),
            }
        )
        self.action_space = spaces.MultiDiscrete([9] * n)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start the mission again (deterministic: ``seed`` only seeds ``np_random``)."""
        super().reset(seed=seed)
        self.sim.reset()
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        sim = self.sim
        action = np.asarray(action)
        if action.shape != (len(sim.agents_all),):
            raise ValueError(f"action must have shape ({len(sim.agents_all)},), got {action.shape}")
        if not self.action_space.contains(action.astype(np.int64)):
            raise ValueError(f"action {action.tolist()} is outside {self.action_space}")
        live = sim.live
        outcome = sim.step({a: int(action[i]) for i, a in enumerate(sim.agents_all) if a in live})
        obs, info = self._observe()
        info["left"] = dict(outcome.left)
        reward = float(sum(outcome.rewards.values()))
        terminated = outcome.done and not outcome.truncated
        return obs, reward, terminated, outcome.truncated, info

    def _observe(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        sim = self.sim
        patches = sim.patches()
        obs = {
            "cells": sim.positions(),
            "live": sim.live_mask().astype(np.int8),
            "victims": np.array([sim.found_victims(), sim.n_victims], dtype=np.int64),
            "patches": patches,
        }
        return obs, {"action_mask": sim.action_masks()}

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return render.rgb_array(self.sim)
        if self.render_mode == "ansi":
            return render.ansi(self.sim)
        return None


ENV_ID = "swarmctl/TunnelRescue-v0"
if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="swarmctl.envs.single:TunnelRescueEnv")
