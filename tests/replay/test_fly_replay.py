"""Fly a bundled mission with the embedded mock, then replay its records."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from swarmctl import cli
from swarmctl.debrief import flightlog
from swarmctl.records import read_tlog

MISSIONS = Path(__file__).resolve().parents[2] / "missions"


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The record folder of one quickstart flight (flown once for this module)."""
    logs = tmp_path_factory.mktemp("fly-logs")
    code = cli.main(["fly", str(MISSIONS / "quickstart.yaml"), "--logs", str(logs), "--no-live"])
    assert code == 0
    (folder,) = [p for p in logs.iterdir() if p.is_dir()]
    return folder


@pytest.mark.slow
def test_replay_of_a_flown_mission_agrees_with_its_report(flown, tmp_path, capsys):
    capsys.readouterr()
    assert cli.main(["replay", str(flown), "--json", "--out", str(tmp_path)]) == 0
    doc = json.loads(capsys.readouterr().out)
    report = json.loads((flown / "report.json").read_text())
    assert doc["records"]["notes"] == []
    by_uav = {u["uav"]: u for u in doc["uavs"]}
    assert list(by_uav) == [u["id"] for u in report["uavs"]]
    for u in report["uavs"]:
        mine = by_uav[u["id"]]
        # the trajectory's last LOCAL_POSITION_NED lies in the report's final cell
        assert mine["final_cell"] == u["final_cell"] == mine["report_final_cell"]
        assert mine["sysid"] == u["sysid"] and mine["autopilot"] == u["autopilot"]
        assert mine["distance_m"] == pytest.approx(u["distance_m"], rel=0.05, abs=0.5)
    found = [(e["uav"], e["cell"]) for e in doc["timeline"] if e["kind"] == "victim_found"]
    assert found == [(v["uav"], v["cell"]) for v in report["victims"]["list"]]
    assert doc["totals"]["end_reason"] == report["end_reason"]
    kinds = {e["kind"] for e in doc["timeline"]}
    assert {"mission_start", "takeoff", "mode", "armed", "mission_end"} <= kinds
    for u in report["uavs"]:  # the timeline says how each UAV ended, as the report does
        ends = {e["kind"] for e in doc["timeline"] if e["uav"] == u["id"]}
        assert ("landed" in ends) == (u["state"] == "landed")
        assert ("failed" in ends) == (u["failed"] is not None)
    for name in ("map.png", "coverage.png", "debrief.md"):
        assert (tmp_path / name).stat().st_size > 1000, name


@pytest.mark.slow
def test_mavlogdump_reads_a_flown_tlog_whole(flown):
    tlog = flown / "flight.tlog"
    ours = flightlog.decode_records(read_tlog(tlog).records)[0]
    expected = Counter(p.msg.get_type() for p in ours if p.msg is not None)
    script = Path(sys.executable).parent / "mavlogdump.py"
    proc = subprocess.run(
        [sys.executable, str(script), "--format", "json", str(tlog)],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "MAVLINK20": "1"},
        check=True,
    )
    counts = Counter(json.loads(line)["meta"]["type"] for line in proc.stdout.splitlines() if line)
    assert counts == expected


@pytest.mark.slow
def test_a_flown_record_cut_mid_flight_and_garbled_is_read_and_said_cut_off(
    flown, tmp_path, capsys
):
    """The flown record as a kill mid-search leaves it (events and tlog up to the same moment,
    the last tlog record half written, no report), with garbage every 2 KB of the tlog."""
    import numpy as np

    folder = tmp_path / "killed"
    folder.mkdir()
    lines = (flown / "events.jsonl").read_text().splitlines(keepends=True)
    events = [json.loads(line) for line in lines]
    half = next(i for i, e in enumerate(events) if e["type"] == "arrived" and e["step"] >= 10)
    (folder / "events.jsonl").write_text("".join(lines[: half + 1]))
    records = read_tlog(flown / "flight.tlog").records
    kept = [r for r in records if r.t_unix_s <= events[half]["wall"]]
    data = (flown / "flight.tlog").read_bytes()[: kept[-1].offset + 8 + len(kept[-1].packet) + 5]
    rng = np.random.default_rng(3)
    garbled, places = bytearray(), 0
    for start in range(0, len(data), 2048):
        if start:
            garbled += rng.integers(0, 256, int(rng.integers(8, 48)), dtype=np.uint8).tobytes()
            places += 1
        garbled += data[start : start + 2048]
    (folder / "flight.tlog").write_bytes(bytes(garbled))
    capsys.readouterr()
    assert cli.main(["replay", str(folder), "--json", "--no-figures"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["totals"]["packets"] >= len(kept) - places
    assert doc["records"]["skipped"]["tlog_places"] >= 1
    cut = doc["records"]["cut_off"]
    assert cut["last_event_type"] == "arrived"
    assert cut["last_event_t"] == pytest.approx(events[half]["t"], abs=1e-3)
    assert cut["last_packet_t"] is not None and cut["last_packet_t"] > 0
    assert any(
        n.startswith("flight.tlog: stopped at byte") and "(truncated" in n
        for n in doc["records"]["notes"]
    )
