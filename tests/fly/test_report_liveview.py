"""Report from events, and the live view in both output modes."""

from __future__ import annotations

import io
import json

from swarmctl.flight.liveview import LiveView, LiveViewConfig, Snapshot, UavRow
from swarmctl.flight.report import UavFigures, build_report, write_report
from swarmctl.records import EventLog, read_events


def _flight_events(path):
    log = EventLog(path)
    log.emit(
        "mission_start",
        0.0,
        mission="m",
        algorithm="gwo-iql",
        seed=3,
        agents=["a", "b"],
        victims_total=2,
        rows=5,
        cols=6,
        cell_size_m=2.0,
        starts={"a": [1, 1], "b": [1, 2]},
        speedup=10.0,
    )
    log.emit("vehicle", 0.0, uav="a", sysid=1, autopilot="px4", endpoint="udpin:127.0.0.1:1")
    log.emit("vehicle", 0.0, uav="b", sysid=2, autopilot="px4", endpoint="udpin:127.0.0.1:2")
    log.emit("decision", 1.0, step=0, uav="a", **{"from": [1, 1], "to": [2, 1]}, action=1)
    log.emit("decision", 1.0, step=0, uav="b", **{"from": [1, 2], "to": [1, 2]}, action=0)
    log.emit("arrived", 2.0, step=0, uav="a", cell=[2, 1])
    log.emit("victim_found", 2.0, uav="a", cell=[3, 1], step=1)
    log.emit("setpoint_refused", 2.5, uav="b", cell=[2, 1], reason="reserved")
    log.emit("link_lost", 3.0, uav="b")
    log.emit("failed", 4.0, uav="b", reason="motor_failure")
    log.emit("coverage", 4.0, explored_cells=9, percent=75.0)
    log.emit("state", 5.0, uav="a", **{"from": "landing", "to": "landed"})
    log.emit("mission_end", 5.0, reason="max_steps", victims_found=1, steps=1, mission_time_s=5.0)
    log.close()


def test_report_summarises_the_recorded_events(tmp_path):
    _flight_events(tmp_path / "events.jsonl")
    events = read_events(tmp_path / "events.jsonl").events
    report = build_report(
        events, {"a": UavFigures(distance_m=2.04, battery_percent=90.0)}, reachable_cells=12
    )
    assert report["victims"] == {
        "found": 1,
        "total": 2,
        "list": [{"cell": [3, 1], "uav": "a", "step": 1, "t": 2.0}],
    }
    assert report["coverage"] == {"explored_cells": 9, "reachable_cells": 12, "percent": 75.0}
    a, b = report["uavs"]
    assert (a["id"], a["steps"], a["final_cell"], a["state"], a["distance_m"]) == (
        "a",
        1,
        [2, 1],
        "landed",
        2.04,
    )
    assert (b["links_lost"], b["setpoints_refused"], b["failed"], b["final_cell"]) == (
        1,
        1,
        "motor_failure",
        [1, 2],
    )
    assert report["totals"]["landed"] == 1 and report["totals"]["failed"] == 1
    assert report["end_reason"] == "max_steps" and report["mission_time_s"] == 5.0
    json_path, md_path = write_report(tmp_path, report)
    assert json.loads(json_path.read_text()) == report
    md = md_path.read_text()
    assert "victims found: 1/2" in md and "failed: motor_failure" in md


def _snap(step: int) -> Snapshot:
    rows = (
        UavRow("uav1", "searching", "OFFBOARD", (1, 2), 88.0, True, (1, 3)),
        UavRow("uav2", "lost", "OFFBOARD", (4, 4), None, False, None),
    )
    return Snapshot(rows, step, step * 1.0, 10 + step, 40.0, 1, 2)


def test_live_view_redraws_in_place_on_a_terminal():
    out = io.StringIO()
    view = LiveView(out, tty=True, config=LiveViewConfig(redraw_interval_s=0.0))
    view.update(_snap(1))
    view.update(_snap(2))
    view.note("victim found by uav1 at (2, 3)")
    text = out.getvalue()
    # the second frame moves the cursor up over the 4 lines of the first and clears them
    assert text.count("\x1b[4F\x1b[J") == 2
    assert "LOST" in text and "victims 1/2" in text
    last_frame = text.rsplit("\x1b[J", 1)[1]
    assert last_frame.startswith("victim found by uav1") and "step 2 " in last_frame


def test_live_view_prints_plain_lines_when_not_a_terminal():
    out = io.StringIO()
    view = LiveView(out, tty=False, config=LiveViewConfig(plain_status_interval_s=3600))
    view.update(_snap(1))
    view.update(_snap(2))  # paced out: within the status interval
    view.note("link lost: uav2")
    view.close()
    lines = out.getvalue().splitlines()
    assert "\x1b" not in out.getvalue()
    assert lines[0].startswith("step 1 ") and lines[1] == "link lost: uav2"
    assert lines[2].startswith("step 2 ") and len(lines) == 3
