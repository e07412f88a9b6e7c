"""Failsafe honesty: when the decision loop stalls, setpoints stop and the autopilot's own
offboard-loss failsafe acts; when the loop comes back the mission goes on."""

from __future__ import annotations

import asyncio
import json

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.drill.kill import stop_process
from swarmctl.flight.joint_step import JointSteps
from swarmctl.records import read_events, read_tlog
from tests.fly.conftest import fly_quickstart
from tests.fly.serving import start_mock
from tests.fly.test_fly_external import _fly_ok, per_vehicle_missions

STALL_S = 2.0


async def test_a_stalled_loop_stops_the_stream_and_the_autopilot_holds(tmp_path, monkeypatch):
    original = JointSteps.fly_to
    calls = {"n": 0}

    async def stalling(self, targets, capture):
        calls["n"] += 1
        if calls["n"] == 8:  # the decision loop hangs (the event loop does not)
            await asyncio.sleep(STALL_S)
        return await original(self, targets, capture)

    monkeypatch.setattr(JointSteps, "fly_to", stalling)
    code, flight = await fly_quickstart(tmp_path)
    assert code == 0
    events = read_events(flight / "events.jsonl").events
    kinds = {(e["uav"], e["kind"]) for e in events if e["type"] == "failsafe"}
    assert {("uav1", "watchdog"), ("uav2", "watchdog")} <= kinds
    assert {("uav1", "offboard_loss"), ("uav2", "offboard_loss")} <= kinds
    report = json.loads((flight / "report.json").read_text())
    assert report["victims"]["found"] == 2
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]
    # on the wire: one gap in our setpoints per UAV, longer than the watchdog deadline and
    # shorter than the stall (the stream stopped after the deadline, not at the stall's end)
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    sent: dict[int, list[float]] = {1: [], 2: []}
    for rec in read_tlog(flight / "flight.tlog").records:
        for m in parser.parse_buffer(rec.packet) or []:
            if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.get_srcSystem() == 255:
                sent[m.target_system].append(rec.t_unix_s)
    for times in sent.values():
        gap = float(np.max(np.diff(times)))
        assert 1.0 < gap < STALL_S + 1.0, gap


@pytest.mark.slow
def test_a_real_rate_heartbeat_trips_no_watchdog_in_a_whole_flight(quickstart_copy, tmp_path):
    """PX4 and ArduPilot beat at 1 Hz of real time; a mock at speedup 10 beating at 0.1 Hz
    simulated does the same to the wall clock. Mode changes then take up to a second to show,
    and the setpoint stream must stay fed through them (takeoff to OFFBOARD, LAND)."""
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    proc = start_mock(plain, "--count", "2", "--base-port", str(base), "--heartbeat-hz", "0.1")
    try:
        report = _fly_ok(mission, tmp_path)
    finally:
        stop_process(proc)
    (flight,) = list((tmp_path / "logs").iterdir())
    # no lapse of our stream: the watchdog never fired (at speedup 10 the mock's own 1 s
    # offboard-loss timeout is 0.1 s of wall time, which a loaded machine can trip; that is
    # the autopilot's failsafe acting, and the controller re-engages)
    events = read_events(flight / "events.jsonl").events
    watchdog = [e for e in events if e["type"] == "failsafe" and e["kind"] == "watchdog"]
    assert watchdog == []
    assert [u["touchdown"] for u in report["uavs"]] == ["landed and disarmed"] * 2


async def test_a_loop_stalled_at_start_up_retries_the_refused_takeoff(tmp_path, monkeypatch):
    """The controller stalls 2.3 s (23 simulated s) between arming and takeoff while the
    autopilot runs on (a separate SITL would; the embedded mock's clock stops only when its own
    loop does): the vehicle disarms by itself and refuses the takeoff for now
    (TEMPORARILY_REJECTED, as PX4 does when disarmed); preflight arms again and it flies."""
    from swarmctl.fleet.vehicle import Vehicle

    original = Vehicle.takeoff
    stalled: list[str] = []

    async def stalling_takeoff(self, altitude_m):
        if not stalled:
            stalled.append(self.name)
            await asyncio.sleep(2.3)  # this coroutine stalls, the mock keeps its time
        return await original(self, altitude_m)

    monkeypatch.setattr(Vehicle, "takeoff", stalling_takeoff)
    code, flight = await fly_quickstart(tmp_path)
    assert code == 0
    events = read_events(flight / "events.jsonl").events
    retries = [e for e in events if e["type"] == "retry"]
    assert (
        retries and retries[0]["uav"] == "uav1" and "TEMPORARILY_REJECTED" in retries[0]["reason"]
    )
    report = json.loads((flight / "report.json").read_text())
    assert report["victims"]["found"] == 2
    assert [u["touchdown"] for u in report["uavs"]] == ["landed and disarmed"] * 2
