"""``TunnelRescueParallelEnv``: the tunnel search as a PettingZoo ``ParallelEnv`` (docs/envs.md).

One agent per UAV of the mission. Observation (Eq. 18, plus a local map): ``cell`` (row, col),
``victims`` (found so far, in the mission), ``others`` (per other UAV in fleet order: present,
d_row, d_col relative to this one; zeros once it left), ``patch`` (the shared belief around the
UAV, ``(2r+1, 2r+1)``, 0 unknown, 1 free, 2 blocked, row 0 = south). Actions: ``Discrete(9)``,
``grid.ACTIONS`` (0 stay, 1..8 N, NE, E, ... clockwise); ``infos[agent]["action_mask"]`` marks
the admissible ones. Rewards: Eq. 20 as the planners get it. A UAV that fails (battery, hazard)
is terminated and leaves ``agents``; the mission's end terminates the rest (or truncates them at
``limits.max_steps``).
"""

from __future__ import annotations

from collections.abc import Mapping
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from swarmctl.envs import render
from swarmctl.envs.core import DEFAULT_PATCH_RADIUS, RescueSim, check_actions
from swarmctl.mission import Mission
from swarmctl.planning.planner import Planner

RENDER_MODES = ("rgb_array", "ansi")


def checked_render_mode(render_mode: str | None) -> str | None:
    """``render_mode`` if both environments can render it (or None), else ValueError."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode must be one of {RENDER_MODES} or None")
    return render_mode


class TunnelRescueParallelEnv(ParallelEnv):
    """The mission's UAVs as PettingZoo agents on the bench's engine, world and reward.

    Args:
        mission: a :class:`~swarmctl.mission.Mission`, a mission file, a Moving AI ``.map``
            file or generator parameters (:func:`~swarmctl.envs.core.as_mission`; default: the
            bundled quickstart tunnel); ``reset(options={"mission": ...})`` switches to another.
        render_mode: ``rgb_array`` or ``ansi`` (or None).
        stop_when: ``explored`` (as bench) or ``victims`` (the episode ends at the last victim).
        patch_radius: half-width of the belief patch.
    """

    metadata = {"render_modes": list(RENDER_MODES), "name": "tunnel_rescue_v0"}

    def __init__(
        self,
        mission: Mission | str | Path | Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        stop_when: str = "explored",
        patch_radius: int = DEFAULT_PATCH_RADIUS,
    ) -> None:
        self.render_mode = checked_render_mode(render_mode)
        self._stop_when = stop_when
        self._patch_radius = patch_radius
        self._load(RescueSim(mission, stop_when, patch_radius))

    def _load(self, sim: RescueSim) -> None:
        self.sim = sim
        self.possible_agents = list(sim.agents_all)
        self.agents: list[str] = []
        n = len(sim.agents_all)
        self._others_index = np.array(
            [[j for j in range(n) if j != i] for i in range(n)], dtype=np.intp
        ).reshape(n, n - 1)
        #: UAV j -> (observing agents, their "others" row) where it appears
        self._seen_by = [np.nonzero(self._others_index == j) for j in range(n)]
        # cell, victims and others of every agent are linear in (cells, found, victims, 1):
        # one matrix product gives them all. "others" of agent i for UAV j: (present,
        # row_j - row_i, col_j - col_i).
        cells = np.zeros((n, 2, 2 * n + 3), dtype=np.int64)
        victims = np.zeros((n, 2, 2 * n + 3), dtype=np.int64)
        others = np.zeros((n, n - 1, 3, 2 * n + 3), dtype=np.int64)
        for i in range(n):
            for axis in (0, 1):
                cells[i, axis, 2 * i + axis] = 1
            victims[i, 0, 2 * n] = victims[i, 1, 2 * n + 1] = 1
            for k, j in enumerate(self._others_index[i]):
                others[i, k, 0, 2 * n + 2] = 1
                for axis in (0, 1):
                    others[i, k, 1 + axis, 2 * j + axis] += 1
                    others[i, k, 1 + axis, 2 * i + axis] -= 1
        self._int_matrix = np.concatenate(
            [m.reshape(-1, 2 * n + 3) for m in (cells, victims, others)]
        )
        self._int_splits = (2 * n, 4 * n)

        # the API wants the same space object per agent, for seeding
        self._observation_spaces = {a: self._observation_space() for a in self.possible_agents}
        self._action_spaces = {a: spaces.Discrete(9) for a in self.possible_agents}

    def observation_space(self, agent: str) -> spaces.Dict:
        return self._observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._action_spaces[agent]

    def _observation_space(self) -> spaces.Dict:
        rows, cols = self.sim.config.shape
        n_others = len(self.sim.agents_all) - 1
        side = 2 * self.sim.patch_radius + 1
        span = max(rows, cols)
        return spaces.Dict(
            {
                "cell": spaces.Box(
                    np.zeros(2, np.int64), np.array([rows - 1, cols - 1]), dtype=np.int64
                ),
                "victims": spaces.Box(0, self.sim.n_victims, shape=(2,), dtype=np.int64),
                "others": spaces.Box(-span, span, shape=(n_others, 3), dtype=np.int64),
                "patch": spaces.Box(0, 2, shape=(side, side), dtype=np.uint8),
            }
        )

    # ----------------------------------------------------------------- API
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, dict[str, np.ndarray]], dict[str, dict[str, Any]]]:
        """Start the mission again. The world and the dynamics are deterministic (the mission
        fixes map, victims and hazards), so ``seed`` only seeds the action spaces' sampling.
        ``options``: ``mission`` (a mission file to switch to), ``planner`` (a planner that
        follows the episode, see :class:`~swarmctl.envs.policy.PlannerPolicy`)."""
        options = options or {}
        if options.get("mission") is not None:
            self._load(RescueSim(options["mission"], self._stop_when, self._patch_radius))
        if seed is not None:
            for i, a in enumerate(self.possible_agents):
                self.action_space(a).seed(seed + i)
        follower: Planner | None = options.get("planner")
        self.sim.reset(follower)
        self.agents = list(self.sim.live)
        return self._observe(self.agents)

    def step(self, actions: dict[str, int]) -> tuple[dict, dict, dict, dict, dict]:
        """One joint step; an agent without an action holds."""
        before = list(self.agents)
        if not before:
            return {}, {}, {}, {}, {}
        outcome = self.sim.step(check_actions(actions, before))
        obs, infos = self._observe(before)
        left = outcome.left
        terminations = {a: a in left for a in before} if left else dict.fromkeys(before, False)
        truncations = dict.fromkeys(before, False)
        if outcome.done:
            for a in before:
                if a not in left:
                    (truncations if outcome.truncated else terminations)[a] = True
        for a, reason in left.items():
            infos[a]["left"] = reason
        self.agents = list(self.sim.live)
        return obs, outcome.rewards, terminations, truncations, infos

    def _observe(self, agents: list[str]) -> tuple[dict, dict]:
        sim = self.sim
        patches = sim.patches()
        masks = sim.action_masks(patches)
        n = len(sim.agents_all)
        given = [*chain.from_iterable(sim.cells()), sim.found_victims(), sim.n_victims, 1]
        ints = self._int_matrix @ np.array(given, dtype=np.int64)
        a, b = self._int_splits
        pos = ints[:a].reshape(n, 2)
        victims = ints[a:b].reshape(n, 2)  # a row per agent, none shared
        # (n, n-1, 3): is each other UAV still in, and where relative to this one
        others = ints[b:].reshape(n, n - 1, 3)
        for j in sim.gone():  # a UAV that left is all zeros in the others' observations
            others[self._seen_by[j]] = 0
        obs: dict[str, dict[str, np.ndarray]] = {}
        infos: dict[str, dict[str, Any]] = {}
        index = sim._index
        for a in agents:
            i = index[a]
            obs[a] = {
                "cell": pos[i],
                "victims": victims[i],
                "others": others[i],
                "patch": patches[i],
            }
            infos[a] = {"action_mask": masks[i]}
        return obs, infos

    def render(self) -> np.ndarray | str | None:
        if self.render_mode == "rgb_array":
            return render.rgb_array(self.sim)
        if self.render_mode == "ansi":
            return render.ansi(self.sim)
        return None

    def state(self) -> np.ndarray:
        """The shared belief map ``(rows, cols)`` (what a centralised critic would see)."""
        return np.array(self.sim._require().belief.state)

    def close(self) -> None:
        """Nothing to release: the environment holds no processes or files."""
