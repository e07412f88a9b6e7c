"""End to end: `swarmctl fly` on a bundled mission with the embedded mock, both flavours."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink import mavutil

from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.debrief.overshoot import max_overshoot_m
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events
from tests.fly.conftest import MISSIONS

QUICKSTART = MISSIONS / "quickstart.yaml"


def _fly(tmp: Path, *args: str) -> tuple[int, Path]:
    code = main(["fly", str(QUICKSTART), "--logs", str(tmp), "--no-live", *args])
    (flight,) = list(tmp.iterdir())
    return code, flight


@pytest.fixture(scope="module", params=["px4", "ardupilot"])
def flight(request, tmp_path_factory):
    tmp = tmp_path_factory.mktemp(f"fly-{request.param}")
    code, path = _fly(tmp, "--autopilot", request.param)
    return request.param, code, path


def test_fly_finds_all_victims_lands_and_exits_0(flight):
    autopilot, code, path = flight
    assert code == 0
    report = json.loads((path / "report.json").read_text())
    assert report["victims"]["found"] == report["victims"]["total"] == 2
    assert report["end_reason"] == "victims"
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]
    assert {u["autopilot"] for u in report["uavs"]} == {autopilot}
    assert report["totals"]["collisions"] == 0 and report["totals"]["bad_perception_packets"] == 0
    assert all(u["distance_m"] > 10 for u in report["uavs"])
    assert (path / "report.md").read_text().startswith("# Mission report: quickstart")


def test_fly_records_are_readable(flight):
    _, _, path = flight
    scan = read_events(path / "events.jsonl")
    assert scan.stopped_at_line is None
    types = [e["type"] for e in scan.events]
    assert types[0] == "mission_start" and types[-1] == "mission_end"
    for needed in (
        "vehicle",
        "takeoff",
        "decision",
        "arrived",
        "victim_found",
        "coverage",
        "landed",
        "belief",
    ):
        assert needed in types, needed
    # the tlog is a standard one: pymavlink's own reader sees both directions
    log = mavutil.mavlink_connection(str(path / "flight.tlog"))
    seen: dict[tuple[str, int], int] = {}
    for _ in range(2_000_000):
        msg = log.recv_match()
        if msg is None:
            break
        key = (msg.get_type(), msg.get_srcSystem())
        seen[key] = seen.get(key, 0) + 1
    assert seen[("SET_POSITION_TARGET_LOCAL_NED", 255)] > 100  # ours
    assert seen[("OBSTACLE_DISTANCE", 1)] > 10 and seen[("OBSTACLE_DISTANCE", 2)] > 10
    assert seen[("HEARTBEAT", 1)] > 0 and seen[("HEARTBEAT", 255)] > 0


def test_fly_makes_the_decisions_of_bench(flight):
    _, _, path = flight
    decisions = [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(read_events(path / "events.jsonl"), "decision")
    ]
    bench = run_mission(load_mission(QUICKSTART), stop_when="victims", keep_trace=True)
    assert decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in bench.trace]
    assert len(decisions) > 20


def test_bad_flags_are_one_line_errors(tmp_path, capsys):
    assert main(["fly", str(QUICKSTART), "--speedup", "-1", "--logs", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["swarmctl fly: error: --speedup must be in (0, 1000], got -1"]
    with pytest.raises(SystemExit) as exc:
        main(["fly", str(QUICKSTART), "--autopilot", "inav"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--autopilot" in err[0] and "'inav'" in err[0], err
    assert main(["fly", str(tmp_path / "missing.yaml"), "--logs", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.yaml: mission file not found" in err[0], err


def test_fly_never_overshoots_a_cell_by_more_than_the_tolerance(flight):
    _, _, path = flight
    tolerance = load_mission(QUICKSTART).flight.arrival_tolerance_m
    overshoot = max_overshoot_m(path / "flight.tlog")
    assert set(overshoot) == {1, 2}
    assert max(overshoot.values()) <= tolerance, overshoot


def test_fly_sends_a_feed_forward_along_the_move(flight):
    _, _, path = flight
    log = mavutil.mavlink_connection(str(path / "flight.tlog"))
    speeds = []
    for _ in range(2_000_000):
        msg = log.recv_match(type="SET_POSITION_TARGET_LOCAL_NED")
        if msg is None:
            break
        speeds.append(math.hypot(msg.vx, msg.vy))
    speed_mps = load_mission(QUICKSTART).flight.speed_mps
    assert max(speeds) > 0.05 and max(speeds) <= speed_mps
    assert min(speeds) == 0.0  # at the centres (and during take-off) it is zero


def test_the_battery_figure_is_the_lowest_reading_of_the_flight(flight):
    """The report keeps the lowest reading while armed, not the last one: PX4's simulated
    battery refills on disarm (the mock models it, tests/sitl_mock/test_streams.py), and
    whether a reading after the refill reaches the tlog before the flight ends is a race, so
    "not the last" is proven in tests/fleet/test_vehicle_state.py; here, every reading the
    flight recorded is at least the report's figure, which is one of them."""
    _, _, path = flight
    report = json.loads((path / "report.json").read_text())
    log = mavutil.mavlink_connection(str(path / "flight.tlog"))
    lowest: dict[int, int] = {}
    for _ in range(2_000_000):
        msg = log.recv_match(type="SYS_STATUS")
        if msg is None:
            break
        if msg.battery_remaining >= 0:
            sysid = msg.get_srcSystem()
            lowest[sysid] = min(lowest.get(sysid, 100), msg.battery_remaining)
    for u in report["uavs"]:
        assert u["battery_percent"] is not None and u["battery_percent"] < 100
        assert u["battery_percent"] == lowest[u["sysid"]]
