"""Environments on a Moving AI map or a generated layout (no mission file)."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.bench.runs import suite_dir
from swarmctl.envs import TunnelRescueParallelEnv
from swarmctl.envs.worlds import world_mission
from swarmctl.world.generate import generate


def test_generated_world_places_the_fleet_at_the_portal_and_victims_on_reachable_cells():
    mission = world_mission(
        {"kind": "maze", "seed": 4, "rows": 33, "cols": 33}, agents=4, victims=3
    )
    blocked = generate("maze", 4, rows=33, cols=33)
    assert np.array_equal(mission.world.blocked, blocked)
    assert list(mission.starts) == ["uav1", "uav2", "uav3", "uav4"]
    assert len(set(mission.starts.values())) == 4 and len(mission.world.victims) == 3
    reach = mission.world.reachable(list(mission.starts.values()))
    assert all(reach[v] for v in mission.world.victims)
    again = world_mission({"kind": "maze", "seed": 4, "rows": 33, "cols": 33}, agents=4, victims=3)
    assert again.world.victims == mission.world.victims


def test_moving_ai_map_is_a_world():
    path = suite_dir() / "maps" / "road-1.map"
    env = TunnelRescueParallelEnv(world_mission(path, agents=3, victims=2, seed=1))
    obs, infos = env.reset()
    assert sorted(obs) == ["uav1", "uav2", "uav3"]
    assert env.sim.mission.name == "road-1"


def test_a_map_too_small_for_the_fleet_is_a_value_error():
    with pytest.raises(ValueError, match="free cells"):
        world_mission({"kind": "maze", "seed": 0, "rows": 5, "cols": 5}, agents=8, victims=8)


def test_the_constructor_and_reset_options_take_a_map_file_or_generator_parameters():
    env = TunnelRescueParallelEnv({"kind": "tunnel", "seed": 3, "length_cells": 60})
    obs, _ = env.reset()
    assert env.sim.mission.name == "tunnel-3" and len(obs) == 4
    obs, _ = env.reset(options={"mission": suite_dir() / "maps" / "maze-2.map"})
    assert env.sim.mission.name == "maze-2" and env.sim.mission.world.shape == (33, 33)
