"""``swarmctl fly --resume``: the controller is killed with SIGKILL mid-search against a mock it
did not start; a new controller takes the vehicles over from the record and finishes the
mission in the same record folder, and replay reads it as one record with a resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from swarmctl.cli import main
from swarmctl.records import read_events
from tests.fly.test_fly_external import _mock, _stop, per_vehicle_missions

#: bounds of the waits on the record (wall seconds; they end early on what they wait for)
RECORD_WAIT_S = 120.0


def _controller(mission: Path, logs: Path) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [sys.executable, "-m", "swarmctl", "fly", str(mission), "--logs", str(logs)]
        + ["--no-live", "--speedup", "10"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def wait_mid_search(logs: Path, proc: subprocess.Popen[bytes], steps: int) -> Path:
    """The record folder once its search has made ``steps`` joint steps, with victims still
    to find (read from events.jsonl as written; bounded in polls and wall time)."""
    deadline = time.monotonic() + RECORD_WAIT_S
    while time.monotonic() < deadline and proc.poll() is None:
        for events in logs.glob("*/events.jsonl"):
            got = read_events(events).events
            arrived = [e for e in got if e["type"] == "arrived" and e["step"] >= steps]
            if arrived:
                found = sum(e["type"] == "victim_found" for e in got)
                total = next(e["victims_total"] for e in got if e["type"] == "mission_start")
                assert found < total, "every victim was found before the kill: not mid-search"
                return events.parent
        time.sleep(0.02)
    raise AssertionError(f"no joint step {steps} in the record (controller exit {proc.poll()})")


def kill_mid_search(mission: Path, logs: Path, steps: int = 2) -> Path:
    """Fly ``mission`` in a controller process and SIGKILL it after ``steps`` joint steps;
    returns its record folder."""
    proc = _controller(mission, logs)
    try:
        folder = wait_mid_search(logs, proc, steps)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
    assert proc.returncode == -signal.SIGKILL
    return folder


@pytest.mark.slow
def test_a_killed_controller_is_resumed_and_finishes_the_mission(quickstart_copy, tmp_path, capsys):
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    mock = _mock(plain, "--count", "2", "--base-port", str(base))
    try:
        folder = kill_mid_search(mission, tmp_path / "logs")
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
