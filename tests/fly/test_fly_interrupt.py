"""Ctrl-C: streaming stops, UAVs are told to land, records are closed, exit code 130."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

from swarmctl.records import read_events
from tests.fly.conftest import MISSIONS, told_to_land


def test_ctrl_c_lands_closes_records_and_exits_130(tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "swarmctl",
            "fly",
            str(MISSIONS / "quickstart.yaml"),
            "--no-live",
            "--logs",
            str(tmp_path),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            flights = list(tmp_path.iterdir())
            if flights and (flights[0] / "events.jsonl").exists():
                text = (flights[0] / "events.jsonl").read_text()
                if text.count('"decision"') >= 6:
                    break
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "swarmctl fly: interrupted"
    (flight,) = list(tmp_path.iterdir())
    events = read_events(flight / "events.jsonl")
    assert events.stopped_at_line is None
    assert events.events[-1]["type"] == "mission_end"
    assert events.events[-1]["reason"] == "interrupted"
    report = json.loads((flight / "report.json").read_text())
    assert report["end_reason"] == "interrupted"
    assert "# Mission report" in out
    # both UAVs were told to land: DO_SET_MODE to PX4 LAND (main 4, sub 6) on the wire
    assert told_to_land(flight / "flight.tlog") == {1, 2}
