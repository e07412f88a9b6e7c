from __future__ import annotations

from pathlib import Path

import pytest

from swarmctl.bench.simulate import run_mission
from swarmctl.mission import load_mission
from swarmctl.planning.oracle import lower_bounds
from swarmctl.planning.registry import ALGORITHMS

ROOT = Path(__file__).resolve().parents[2] / "missions"
MISSIONS = (
    sorted(ROOT.glob("*.yaml"))
    + sorted((ROOT / "paper").glob("*.yaml"))
    + sorted((ROOT / "tunnels").glob("*.yaml"))
)


def test_run_mission_reports_consistent_metrics():
    mission = load_mission(ROOT / "paper" / "maze-1.yaml")
    r = run_mission(mission, "cme", 0, keep_trace=True)
    again = run_mission(mission, "cme", 0, keep_trace=True)
    assert r.trace == again.trace and r.steps == again.steps
    assert r.done_reason == "explored" and r.success
    assert r.explored_curve[-1] == r.reachable_cells and len(r.explored_curve) == r.steps + 1
    assert r.explored_curve == sorted(r.explored_curve)
    assert r.steps_to_first_victim <= r.steps_to_all_victims <= r.steps_to_full_map == r.steps
    assert r.decisions == len(r.trace) == r.steps
    assert r.mission_time_s == pytest.approx(r.steps * mission.step_duration_s)


@pytest.mark.slow
@pytest.mark.parametrize("path", MISSIONS, ids=lambda p: p.stem)
def test_every_algorithm_explores_every_bundled_mission(path):
    mission = load_mission(path)
    bounds = lower_bounds(mission.world, mission.starts, mission.sensor)
    for algorithm in ALGORITHMS:
        r = run_mission(mission, algorithm, 1)
        if mission.world.hazards.n_versions > 1:
            assert r.done_reason in ("explored", "fleet_lost"), (algorithm, r.done_reason)
            continue
        assert r.done_reason == "explored", (algorithm, r.done_reason)
        assert r.explored_curve[-1] == r.reachable_cells, algorithm
        assert r.steps >= bounds.steps_to_full_map
        if r.steps_to_all_victims is not None and bounds.steps_to_all_victims is not None:
            assert r.steps_to_all_victims >= bounds.steps_to_all_victims
