"""``swarmctl fly --resume``: the controller is killed with SIGKILL mid-search against a mock it
did not start; a new controller takes the vehicles over from the record and finishes the
mission in the same record folder, and replay reads it as one record with a resume."""

from __future__ import annotations

import json
import time

import pytest
from pymavlink import mavutil

from swarmctl.cli import main
from swarmctl.drill.kill import kill_mid_search, stop_process
from swarmctl.flight.resume import close_cut_line
from swarmctl.records import EventLog, read_events
from tests.fly.serving import start_mock
from tests.fly.test_fly_external import per_vehicle_missions


@pytest.mark.slow
def test_a_killed_controller_is_resumed_and_finishes_the_mission(quickstart_copy, tmp_path, capsys):
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    mock = start_mock(plain, "--count", "2", "--base-port", str(base))
    try:
        folder = kill_mid_search(mission, tmp_path / "logs", speedup=10)
        before = read_events(folder / "events.jsonl").events
        assert not any(e["type"] == "mission_end" for e in before)
        code = main(["fly", "--resume", str(folder), "--no-live"])
    finally:
        stop_process(mock)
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


def _land_and_wait_disarmed(port: int) -> None:
    """As an operator would after the controller died: tell the vehicle on ``port`` to land
    (PX4 AUTO.LAND by DO_SET_MODE) and wait until its heartbeat says disarmed (bounded in
    messages and wall time)."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=250)
    try:
        hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=10)
        assert hb is not None, f"no heartbeat on {port}"
        target = hb.get_srcSystem()
        deadline = time.monotonic() + 60
        for _ in range(20000):
            if time.monotonic() > deadline:
                break
            conn.mav.command_long_send(target, 1, 176, 0, 1, 4, 6, 0, 0, 0, 0)
            msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
            if msg is not None and msg.get_srcSystem() == target and msg.autopilot != 8:
                if not msg.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED:
                    return
        raise AssertionError(f"system {target} did not land and disarm")
    finally:
        conn.close()


@pytest.mark.slow
def test_vehicles_landed_meanwhile_take_off_again_on_resume(quickstart_copy, tmp_path):
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    mock = start_mock(plain, "--count", "2", "--base-port", str(base))
    try:
        folder = kill_mid_search(mission, tmp_path / "logs", speedup=10)
        for port in (base, base + 1):
            _land_and_wait_disarmed(port)
        before = len(read_events(folder / "events.jsonl").events)
        code = main(["fly", "--resume", str(folder), "--no-live"])
    finally:
        stop_process(mock)
    assert code == 0
    after = read_events(folder / "events.jsonl").events[before:]
    (resumed,) = [e for e in after if e["type"] == "resumed"]
    assert resumed["airborne"] == [] and resumed["landed"] == ["uav1", "uav2"]
    assert sorted(e["uav"] for e in after if e["type"] == "takeoff") == ["uav1", "uav2"]
    report = json.loads((folder / "report.json").read_text())
    assert report["victims"]["found"] == 2
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]


def _record(folder, *events):
    folder.mkdir(parents=True, exist_ok=True)
    lines = [json.dumps({"t": 0.0, "wall": 1.0, **e}) for e in events]
    (folder / "events.jsonl").write_text("\n".join(lines) + "\n")
    return folder


def _start(mission_file):
    return {"type": "mission_start", "mission_file": str(mission_file), "speedup": 10.0}


def _one_error_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    return err[0]


def test_a_record_that_ended_is_not_resumed(tmp_path, capsys):
    folder = _record(tmp_path / "r", _start(tmp_path / "m.yaml"), {"type": "mission_end"})
    assert "the mission ended" in _one_error_line(capsys, ["fly", "--resume", str(folder)])


def test_a_folder_without_a_record_is_not_resumed(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    line = _one_error_line(capsys, ["fly", "--resume", str(tmp_path / "empty")])
    assert "no events.jsonl" in line


def test_a_record_without_the_scans_is_one_line(tmp_path, capsys):
    arrived = {"type": "arrived", "step": 1, "uav": "uav1", "cell": [1, 2]}  # no scan_cm
    folder = _record(tmp_path / "r", _start(tmp_path / "m.yaml"), arrived)
    line = _one_error_line(capsys, ["fly", "--resume", str(folder)])
    assert "event 2 (arrived)" in line and "scan_cm" in line


def test_the_embedded_mock_cannot_be_resumed(quickstart_copy, tmp_path, capsys):
    folder = _record(tmp_path / "r", _start(quickstart_copy()))
    line = _one_error_line(capsys, ["fly", "--resume", str(folder)])
    assert "names no vehicles to connect to" in line


def test_a_line_cut_by_the_kill_is_ended_before_appending(tmp_path):
    path = tmp_path / "events.jsonl"
    path.write_text('{"t": 0, "wall": 1, "type": "mission_start"}\n{"t": 1, "wa')
    close_cut_line(path)
    with EventLog(path) as log:
        log.emit("resumed", 2.0)
    scan = read_events(path)
    assert [e["type"] for e in scan.events] == ["mission_start", "resumed"]
    assert [line for line, _ in scan.skipped] == [2]
