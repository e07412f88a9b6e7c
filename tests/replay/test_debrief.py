"""The debrief of a recorded flight: timeline, per-UAV figures, totals, JSON, truncated records."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from swarmctl.debrief import flightlog
from swarmctl.debrief import summary as debrief
from tests.replay.flightgen import CELL_SIZE_M, PATHS, SPEEDUP, VICTIMS, build_flight


@pytest.fixture(scope="module")
def brief(shared_flight):
    return debrief.build_debrief(flightlog.load_flight(shared_flight.folder))


def _texts(d, uav=None):
    return [e.text for e in d.timeline if uav is None or e.uav == uav]


def test_timeline_has_every_kind_of_entry_in_time_order(brief):
    kinds = [e.kind for e in brief.timeline]
    for kind in (
        "mission_start",
        "takeoff",
        "victim_found",
        "coverage",
        "link_lost",
        "link_regained",
        "failsafe",
        "battery",
        "setpoint_refused",
        "landed",
        "mission_end",
        "mode",
        "armed",
        "disarmed",
        "statustext",
        "battery_state",
    ):
        assert kind in kinds, kind
    times = [e.t_s for e in brief.timeline]
    assert times == sorted(times)
    assert [e.text for e in brief.timeline if e.kind == "coverage"] == [
        "coverage 25 % (8 cells)",
        "coverage 50 % (14 cells)",
        "coverage 75 % (22 cells)",
    ]


def test_victims_are_listed_with_time_uav_and_cell(brief):
    found = [(e.uav, e.cell) for e in brief.timeline if e.kind == "victim_found"]
    assert sorted(c for _, c in found) == sorted(VICTIMS)
    assert {u for u, _ in found} == {"uav1", "uav2"}


def test_modes_are_decoded_for_px4_and_ardupilot(brief):
    assert [t for t in _texts(brief, "uav1") if t.startswith("mode ")] == [
        "mode LOITER",
        "mode TAKEOFF",
        "mode OFFBOARD",
        "mode LAND",
    ]
    assert [t for t in _texts(brief, "uav2") if t.startswith("mode ")] == [
        "mode STABILIZE",
        "mode GUIDED",
        "mode LAND",
    ]


def test_tlog_times_are_mapped_onto_the_mission_clock(brief):
    # the fixture arms at mission t = 2 s; its tlog stamps run at 1/SPEEDUP of mission time
    armed = [e.t_s for e in brief.timeline if e.kind == "armed"]
    assert armed == pytest.approx([2.0, 2.0], abs=0.01)
    assert brief.tracks["uav1"].t_s[-1] == pytest.approx(25.0, abs=0.01)


def test_per_uav_figures(brief):
    by = {u.uav: u for u in brief.uavs}
    for uav, path in PATHS.items():
        u = by[uav]
        moves = len(path) - 1
        # each move is one cell (2 m, all straight) plus the 2 m climb and the 2 m descent
        assert u.distance_m == pytest.approx(moves * CELL_SIZE_M + 4.0, abs=0.01)
        assert u.flight_time_s == pytest.approx(23.0, abs=0.05)  # armed from t=2 to t=25
        assert u.final_cell == path[-1]
        assert u.victims_found == 1
    assert by["uav1"].battery_used_pct == 34 and by["uav2"].battery_used_pct == 58
    assert by["uav1"].autopilot == "px4" and by["uav2"].autopilot == "ardupilot"
    # every cell known at the end was first seen by one of the UAVs
    total = sum(u.cells_discovered for u in brief.uavs)
    assert total == int((brief.exploration.known >= 0).sum()) == brief.totals["known_cells"]


def test_exploration_from_scans_agrees_with_the_controllers_belief(shared_flight, brief):
    rows = shared_flight.belief_rows
    truth = np.array([[{"?": -1, ".": 0, "#": 1}[ch] for ch in row] for row in rows])
    seen = ~np.isnan(brief.exploration.first_seen_t)
    assert brief.exploration.source == "belief event"
    assert np.array_equal(seen, truth >= 0)


def test_totals(shared_flight, brief):
    t = brief.totals
    assert t["victims_found"] == 2 and t["victims_total"] == 2
    assert t["link_losses"] == 1 and t["failsafes"] == 1 and t["setpoints_refused"] == 1
    assert t["end_reason"] == "max_steps" and t["mission_time_s"] == 25.0
    assert t["uavs"] == 2 and t["packets"] == len(shared_flight.offsets)


def test_cli_prints_and_writes_the_debrief(tmp_path, shared_flight, replay_cli):
    out_dir = tmp_path / "out"
    code, out, err = replay_cli(str(shared_flight.folder), "--out", str(out_dir), "--no-figures")
    assert code == 0, err
    assert "## Timeline" in out and "victim found at [4, 3]" in out
    assert (out_dir / "debrief.md").read_text(encoding="utf-8") in out


def test_json_debrief_follows_the_documented_schema(tmp_path, shared_flight, replay_cli):
    code, out, _ = replay_cli(
        str(shared_flight.folder), "--json", "--no-figures", "--out", str(tmp_path)
    )
    assert code == 0
    doc = json.loads(out)
    assert doc["schema"] == "swarmctl.debrief.summary/1"
    assert set(doc) >= {"records", "mission", "timeline", "uavs", "totals", "victims", "written"}
    assert doc["mission"]["agents"] == list(PATHS)
    assert {u["uav"]: u["final_cell"] for u in doc["uavs"]} == {
        u: list(p[-1]) for u, p in PATHS.items()
    }
    entry = next(e for e in doc["timeline"] if e["kind"] == "victim_found")
    assert set(entry) == {"t", "kind", "uav", "cell", "text"}
    assert doc["records"]["notes"] == []


def test_tlog_alone_gives_modes_and_local_trajectories(tmp_path, shared_flight, replay_cli):
    shutil.copy(shared_flight.tlog, tmp_path / "solo.tlog")
    code, out, err = replay_cli(str(tmp_path / "solo.tlog"), "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["mission"] is None
    assert [u["uav"] for u in doc["uavs"]] == ["sys1", "sys2"]  # the GCS (255) is no vehicle
    kinds = {e["kind"] for e in doc["timeline"]}
    assert {"mode", "armed", "disarmed", "statustext"} <= kinds
    assert "victim_found" not in kinds
    detections = [e["uav"] for e in doc["timeline"] if e["kind"] == "detection"]
    assert sorted(detections) == ["sys1", "sys2"]  # one LANDING_TARGET each
    assert "heartbeat_gap" not in kinds
    ends = {u["uav"]: u["final_ned_m"] for u in doc["uavs"]}
    for name, uav in (("sys1", "uav1"), ("sys2", "uav2")):
        start, end = PATHS[uav][0], PATHS[uav][-1]
        expect = [(end[0] - start[0]) * CELL_SIZE_M, (end[1] - start[1]) * CELL_SIZE_M, 0.0]
        assert ends[name] == pytest.approx(expect, abs=1e-6)
    # times are seconds since the first packet, which the fixture wrote at wall time
    assert doc["uavs"][0]["flight_time_s"] == pytest.approx(23.0 / SPEEDUP, abs=0.05)
    assert (tmp_path / "map.png").stat().st_size > 0
    assert not (tmp_path / "coverage.png").exists()  # no grid, no coverage


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_truncated_records_replay_up_to_the_last_whole_record(tmp_path, seed, replay_cli):
    flight = build_flight(tmp_path / "cut")
    rng = np.random.default_rng(seed)
    size = flight.tlog.stat().st_size
    cut = int(rng.integers(flight.offsets[5] + 1, size - 1))
    whole = sum(1 for off in flight.offsets[1:] + [size] if off <= cut)
    if cut in flight.offsets:  # a cut exactly between records leaves no partial record
        cut += 1
    flight.tlog.write_bytes(flight.tlog.read_bytes()[:cut])
    text = flight.events.read_bytes()
    ecut = int(rng.integers(len(text) // 3, len(text) - 2))
    if text[ecut - 1 : ecut] == b"\n":  # cut inside a line, not between two
        ecut += 1
    flight.events.write_bytes(text[:ecut])
    lines_whole = text[:ecut].count(b"\n")
    flight.report.unlink()  # a flight cut short has no report
    code, out, err = replay_cli(str(flight.folder), "--json", "--no-figures")
    assert code == 0, err
    doc = json.loads(out)
    notes = doc["records"]["notes"]
    assert any(f"flight.tlog: stopped at byte {flight.offsets[whole]} of {cut}" in n for n in notes)
    assert any(f"events.jsonl: stopped at line {lines_whole + 1}" in n for n in notes)
    assert doc["totals"]["packets"] == whole
    assert "stopped at byte" in err  # also said on stderr, once per file


def test_mission_clock_starts_when_event_times_start_running():
    # fly stamps preflight events with t = 0; its clock starts at wall 102 and runs at x2
    events = [
        {"type": "mission_start", "t": 0.0, "wall": 100.0, "speedup": 2.0},
        {"type": "vehicle", "t": 0.0, "wall": 100.5},
        {"type": "arrived", "t": 6.0, "wall": 105.0},
        {"type": "mission_end", "t": 20.0, "wall": 112.0},
    ]
    clock = flightlog.fit_clock(events, [])
    assert clock.mission_s(104.0) == pytest.approx(4.0)
    assert clock.mission_s(101.0) == pytest.approx(-2.0)  # preflight: before the clock ran
    fitted = flightlog.fit_clock([{**events[0], "speedup": None}, *events[1:]], [])
    assert fitted.scale == pytest.approx(2.0) and fitted.mission_s(104.0) == pytest.approx(4.0)


def test_heartbeat_gap_shows_in_a_tlog_without_events(tmp_path, shared_flight):
    """Dropping sysid 1 from wall s 4..9 (its heartbeats come every 0.5 s) leaves a 5.5 s gap."""
    from swarmctl.records import TlogWriter, read_tlog

    records = read_tlog(shared_flight.tlog).records
    t0 = records[0].t_unix_s
    with TlogWriter(tmp_path / "gap.tlog") as w:
        for r in records:
            dropped = 4.0 <= r.t_unix_s - t0 < 9.0 and r.packet[5] == 1  # v2 header sysid
            if not dropped:
                w.write(r.packet, r.t_unix_s)
    d = debrief.build_debrief(flightlog.load_flight(tmp_path / "gap.tlog"))
    gaps = [e for e in d.timeline if e.kind == "heartbeat_gap"]
    assert [g.uav for g in gaps] == ["sys1"]
    assert gaps[0].text == "no heartbeat for 5.5 s"


def test_an_unknown_battery_is_no_fault_in_the_timeline(tmp_path):
    """ArduPilot SITL reports -1 % until its battery monitor starts, with whatever charge state;
    that is "unknown", not "unhealthy". A real low state is still reported."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from swarmctl.records import TlogWriter

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    volts = [65535] * 10

    def battery(remaining: int, state: int) -> bytes:
        msg = mav.battery_status_encode(
            0, 0, 0, 0, volts, -1, -1, -1, remaining, time_remaining=0, charge_state=state
        )
        return msg.pack(mav)

    beat = mav.heartbeat_encode(2, 3, 0, 0, 3).pack(mav)
    with TlogWriter(tmp_path / "battery.tlog") as w:
        w.write(beat, 100.0)
        w.write(battery(-1, mavlink.MAV_BATTERY_CHARGE_STATE_UNHEALTHY), 100.5)
        w.write(battery(40, mavlink.MAV_BATTERY_CHARGE_STATE_LOW), 101.0)
    d = debrief.build_debrief(flightlog.load_flight(tmp_path / "battery.tlog"))
    states = [e.text for e in d.timeline if e.kind == "battery_state"]
    assert states == ["battery low (40 %, vehicle)"]
