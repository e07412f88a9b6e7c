"""Fault drills on the embedded mock: link cut, motor failure, battery critical."""

from __future__ import annotations

import json

import pytest

from swarmctl.cli import main
from swarmctl.records import read_events
from tests.fly.conftest import MISSIONS

QUICKSTART = MISSIONS / "quickstart.yaml"


def _drill(tmp_path, faults: str):
    path = tmp_path / "faults.yaml"
    path.write_text(f"faults:\n  - {faults}\n")
    logs = tmp_path / "logs"
    code = main(
        ["fly", str(QUICKSTART), "--logs", str(logs), "--no-live", "--mock-faults", str(path)]
    )
    (flight,) = list(logs.iterdir())
    report = json.loads((flight / "report.json").read_text())
    events = read_events(flight / "events.jsonl").events
    return code, report, events


def _types(events, uav):
    return [e["type"] for e in events if e.get("uav") == uav]


@pytest.mark.slow
def test_link_cut_marks_the_uav_lost_then_it_rejoins(tmp_path):
    # mock time: the search starts about 16 s in (later on a loaded machine), ends after 140 s
    code, report, events = _drill(tmp_path, "{kind: link_cut, vehicle: 2, from_s: 50, to_s: 65}")
    assert code == 0
    kinds = _types(events, "uav2")
    assert kinds.index("link_lost") < kinds.index("link_regained")
    states = [e["to"] for e in events if e["type"] == "state" and e["uav"] == "uav2"]
    assert "lost" in states and states[states.index("lost") + 1] == "searching"
    lost_at = next(e["t"] for e in events if e["type"] == "link_lost")
    back_at = next(e["t"] for e in events if e["type"] == "link_regained")
    # no decisions for uav2 while it was lost; decisions again after it rejoined
    during = [
        e
        for e in events
        if e["type"] == "decision" and e["uav"] == "uav2" and lost_at < e["t"] < back_at
    ]
    assert during == []
    assert report["victims"]["found"] == 2
    assert report["uavs"][1]["links_lost"] == 1
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]


@pytest.mark.slow
def test_motor_failure_fails_that_uav_and_the_rest_finish(tmp_path):
    code, report, events = _drill(tmp_path, "{kind: motor_failure, vehicle: 2, at_s: 20}")
    assert code == 0
    failed = [e for e in events if e["type"] == "failed"]
    assert [e["uav"] for e in failed] == ["uav2"]
    assert report["uavs"][1]["failed"] and report["uavs"][0]["state"] == "landed"
    assert report["victims"]["found"] == 2  # uav1 found both alone
    late = [
        e
        for e in events
        if e["type"] == "decision" and e["uav"] == "uav2" and e["t"] > failed[0]["t"]
    ]
    assert late == []


@pytest.mark.slow
def test_battery_critical_takes_the_uav_out_and_lands_it(tmp_path):
    code, report, events = _drill(tmp_path, "{kind: battery_critical, vehicle: 1, at_s: 30}")
    assert code == 0
    battery = [e for e in events if e["type"] == "battery" and e["uav"] == "uav1"]
    assert "critical" in [e["level"] for e in battery]
    assert "battery_critical" in report["uavs"][0]["failsafes"]
    assert report["uavs"][0]["state"] == "landed"
    assert report["victims"]["found"] == 2


@pytest.mark.slow
def test_every_link_lost_at_once_is_waited_for_not_the_end_of_the_mission(tmp_path):
    """All links drop together for 8 simulated seconds (what a stall of the controller's own
    loop looks like): the mission waits for them instead of ending as fleet_lost."""
    both = (
        "{kind: link_cut, vehicle: 1, from_s: 50, to_s: 58}\n"
        "  - {kind: link_cut, vehicle: 2, from_s: 50, to_s: 58}"
    )
    code, report, events = _drill(tmp_path, both)
    assert code == 0
    lost = [e["uav"] for e in events if e["type"] == "link_lost"]
    assert sorted(lost) == ["uav1", "uav2"]
    assert report["end_reason"] == "victims" and report["victims"]["found"] == 2
    assert [u["touchdown"] for u in report["uavs"]] == ["landed and disarmed"] * 2
