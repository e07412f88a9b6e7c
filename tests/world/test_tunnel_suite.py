from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from swarmctl.bench.runs import suite_missions
from swarmctl.mission import load_mission
from swarmctl.world import generate
from swarmctl.world.tunnels import MetroParams, MineParams, TwinBoreParams

from .test_generate import one_component

ROOT = Path(__file__).resolve().parents[2] / "missions"


def _script():
    spec = importlib.util.spec_from_file_location("make_tunnels", ROOT / "make_tunnels.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_tunnels"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("kind", ["twin-bore", "mine", "metro"])
def test_tunnel_layouts_are_deterministic_walled_and_connected(kind):
    a, b = generate(kind, 5), generate(kind, 5)
    assert np.array_equal(a, b) and a[0].all() and a[:, -1].all()
    assert one_component(a)
    assert not np.array_equal(a, generate(kind, 6))


@pytest.mark.parametrize(
    ("cls", "bad"),
    [
        (TwinBoreParams, dict(bore_cells=0)),
        (MineParams, dict(collapsed_fraction=1.0)),
        (MetroParams, dict(stations=1)),
        (MetroParams, dict(rows=10.5)),
    ],
)
def test_tunnel_parameters_out_of_range_are_value_errors(cls, bad):
    with pytest.raises(ValueError):
        cls(**bad)


def test_committed_suite_is_the_scripts_output(tmp_path):
    assert _script().main(["--check"]) == 0


def test_suite_has_30_layouts_of_every_kind_with_2_to_8_uavs_and_victims():
    files = suite_missions("tunnels")
    assert len(files) >= 30
    kinds = {p.stem.split("-", 1)[1] for p in files}
    assert kinds == {"twin-bore", "mine", "metro"}
    uavs, victims = set(), set()
    for path in files:
        mission = load_mission(path)
        uavs.add(len(mission.fleet))
        victims.add(len(mission.world.victims))
        reach = mission.world.reachable(list(mission.starts.values()))
        assert all(reach[v] for v in mission.world.victims), path.name
    assert uavs == set(range(2, 9)) and victims == set(range(2, 9))


def test_a_layout_has_dead_ends_and_bends():
    # a dead end: a free cell with a single free edge neighbour
    blocked = generate("twin-bore", 3, bend_cells=5, dead_ends=3)
    free = ~blocked
    n = free[:-2, 1:-1].astype(int) + free[2:, 1:-1] + free[1:-1, :-2] + free[1:-1, 2:]
    assert ((n == 1) & free[1:-1, 1:-1]).any()
    rows_used = np.flatnonzero(free.any(axis=1))
    assert rows_used.size > 2 * 2 + 3  # the bores change row: bends
