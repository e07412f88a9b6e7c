"""``swarmctl fly --resume``: the controller is killed with SIGKILL mid-search against a mock it
did not start; a new controller takes the vehicles over from the record and finishes the
mission in the same record folder, and replay reads it as one record with a resume."""

from __future__ import annotations

import json

import pytest

from swarmctl.cli import main
from swarmctl.drill.kill import kill_mid_search
from swarmctl.records import read_events
from tests.fly.test_fly_external import _mock, _stop, per_vehicle_missions


@pytest.mark.slow
def test_a_killed_controller_is_resumed_and_finishes_the_mission(quickstart_copy, tmp_path, capsys):
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    mock = _mock(plain, "--count", "2", "--base-port", str(base))
    try:
        folder = kill_mid_search(mission, tmp_path / "logs", speedup=10)
        before = read_events(folder / "events.jsonl").events
        assert not any(e["type"] == "mission_end" for e in before)
        code = main(["fly", "--resume", str(folder), "--no-live"])
    finally:
        _stop(mock)
    assert code == 0
    assert [p.name for p in (tmp_path / "logs").iterdir()] == [folder.name]  # same folder
    events = read_events(folder / "events.jsonl").events
    (resumed,) = [e for e in events if e["type"] == "resumed"]
    assert resumed["airborne"] == ["uav1", "uav2"] and resumed["landed"] == []
    assert resumed["step"] >= 2
    assert events[: len(before)] == before  # appended, nothing rewritten
    after = events[len(before) :]
    assert not any(e["type"] in ("mission_start", "takeoff") for e in after)  # no new takeoff
    report = json.loads((folder / "report.json").read_text())
    assert report["victims"]["found"] == report["victims"]["total"] == 2
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]
    # the mission clock goes on: no event after the resume is stamped before the cut
    assert min(e["t"] for e in after) >= before[-1]["t"]

    capsys.readouterr()
    assert main(["replay", str(folder), "--json", "--no-figures"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["records"]["cut_off"] is None
    (resume,) = doc["records"]["resumes"]
    assert resume["after_event"] == before[-1]["type"]
    assert doc["totals"]["victims_found"] == 2
    kinds = [entry["kind"] for entry in doc["timeline"]]
    assert kinds.count("resumed") == 1 and kinds.count("mission_start") == 1
