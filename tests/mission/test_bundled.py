from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from swarmctl.mission import load_mission
from swarmctl.world import Collapse, Fire, Smoke, load_movingai

MISSIONS = Path(__file__).resolve().parents[2] / "missions"
FILES = sorted([*MISSIONS.glob("*.yaml"), *MISSIONS.glob("paper/*.yaml")])  # faults/: not missions


def test_all_bundled_missions_are_found():
    names = {p.relative_to(MISSIONS).as_posix() for p in FILES}
    assert {
        "quickstart.yaml",
        "tunnel-fire.yaml",
        "tunnel-collapse.yaml",
        "paper/maze-1.yaml",
        "paper/maze-2.yaml",
        "paper/maze-3.yaml",
        "paper/road-1.yaml",
        "paper/road-2.yaml",
        "paper/road-3.yaml",
    } <= names


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_bundled_mission_loads_and_its_victims_are_reachable(path):
    m = load_mission(path)
    assert m.path == path and m.name == path.stem
    reach = m.world.reachable(list(m.starts.values()))
    assert m.world.victims and all(reach[v] for v in m.world.victims)
    countable = m.world.observable_cells(list(m.starts.values()), m.sensor)
    assert all(countable[v] for v in m.world.victims)  # no victim sits where a hazard will be


def test_committed_maps_are_the_output_of_make_maps(tmp_path):
    spec = importlib.util.spec_from_file_location("make_maps", MISSIONS / "make_maps.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for name in module.MAPS:
        committed = load_movingai(MISSIONS / "maps" / f"{name}.map")
        assert np.array_equal(committed, module.build(name)), name
    assert module.main(["--check"]) == 0


@pytest.mark.parametrize(
    ("name", "agents"),
    [("maze-1", 1), ("maze-2", 1), ("maze-3", 1), ("road-1", 4), ("road-2", 4), ("road-3", 2)],
)
def test_paper_missions_have_the_papers_fleets_and_sizes(name, agents):
    m = load_mission(MISSIONS / "paper" / f"{name}.yaml")
    free = int((~m.world.blocked).sum())
    assert len(m.fleet) == agents
    if agents == 1:
        assert len(m.world.victims) == 1 and 400 <= free <= 1000
    else:
        assert 3 <= len(m.world.victims) <= 5 and 900 <= free <= 2500


def test_tunnel_missions_have_their_hazards():
    fire = load_mission(MISSIONS / "tunnel-fire.yaml")
    kinds = {type(h) for h in fire.world.hazards.hazards}
    assert kinds == {Fire, Smoke} and len(fire.fleet) == 3 and fire.origin is not None
    collapse = load_mission(MISSIONS / "tunnel-collapse.yaml")
    first = collapse.world.hazards.hazards[0]
    assert isinstance(first, Collapse) and len(collapse.fleet) == 3
    pillar = ~collapse.world.blocked[3:6, :].any(axis=0)  # open columns through the pillar
    assert all(pillar[c] for _, c in first.cells)  # it closes a cross-passage
    assert first.at_s > 0


def test_quickstart_is_small():
    m = load_mission(MISSIONS / "quickstart.yaml")
    assert m.world.shape == (12, 40) and len(m.fleet) == 2 and len(m.world.victims) == 2
    assert not m.world.hazards.hazards
