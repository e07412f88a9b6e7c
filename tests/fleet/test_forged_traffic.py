"""Sources are bound (issue 10): a forging pymavlink socket on 127.0.0.1 claims systems 1 and 2
during a whole quickstart flight on the embedded mock (HEARTBEAT disarmed, LOCAL_POSITION_NED
far away and NaN, OBSTACLE_DISTANCE from the companion, COMMAND_ACK, SYS_STATUS at 0 %); the
mission ends as a clean run does. Telemetry that cannot be true, from the vehicle's own address,
is dropped and counted."""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import socket

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.bench.simulate import run_mission
from swarmctl.fleet import Fleet, Vehicle
from swarmctl.flight import FlyOptions, fly
from swarmctl.flight.telemetry import off_map
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events
from tests.fleet.peer import PeerAutopilot, PeerConfig
from tests.fly.conftest import MISSIONS

QUICKSTART = MISSIONS / "quickstart.yaml"

#: forged bursts at most (one every 20 ms: far longer than the flight)
MAX_BURSTS = 20_000


def _forgeries(sysid: int) -> list[bytes]:
    autopilot = mavlink.MAVLink(None, sysid, 1)
    companion = mavlink.MAVLink(None, sysid, 191)
    nan = float("nan")
    frames = [
        autopilot.heartbeat_encode(2, 12, 1, 4 << 16 | 6 << 24, 4),  # disarmed, PX4 LAND
        autopilot.local_position_ned_encode(10_000, 500.0, 500.0, -2.0, 0, 0, 0),
        autopilot.local_position_ned_encode(10_000, nan, nan, nan, nan, nan, nan),
        autopilot.sys_status_encode(1 << 28, 1 << 28, 1 << 28, 0, 9000, -1, 0, 0, 0, 0, 0, 0, 0),
        autopilot.battery_status_encode(0, 0, 0, 2500, [3000] * 10, -1, -1, -1, 0),
        autopilot.command_ack_encode(mavlink.MAV_CMD_DO_SET_MODE, 0),
        autopilot.command_ack_encode(mavlink.MAV_CMD_NAV_TAKEOFF, 4),
        autopilot.extended_sys_state_encode(0, 1),  # on the ground
        companion.obstacle_distance_encode(10_000, 0, [0] * 72, 0, 1, 1000, 5.0),
    ]
    return [m.pack(mav) for m, mav in zip(frames, [autopilot] * 8 + [companion], strict=True)]


async def _forge(targets: list[tuple[str, int]], sent: list[int]) -> None:
    frames = _forgeries(1) + _forgeries(2)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        for _ in range(MAX_BURSTS):
            for target in targets:
                for frame in frames:
                    with contextlib.suppress(BlockingIOError):
                        s.sendto(frame, target)
                        sent[0] += 1
            await asyncio.sleep(0.02)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_a_forger_claiming_both_systems_changes_nothing(tmp_path, monkeypatch, autopilot):
    opened: list[Fleet] = []
    sent = [0]
    forger: list[asyncio.Task[None]] = []
    original = Fleet.open

    async def open_then_forge(self: Fleet) -> dict[str, Vehicle]:
        vehicles = await original(self)
        opened.append(self)
        targets = [("127.0.0.1", link.local_address[1]) for link in self.links.values()]
        forger.append(asyncio.create_task(_forge(targets, sent)))
        return vehicles

    monkeypatch.setattr(Fleet, "open", open_then_forge)
    try:
        code = await fly(
            FlyOptions(
                mission_path=QUICKSTART,
                logs_dir=tmp_path,
                live=False,
                out=io.StringIO(),
                autopilot=autopilot,
            )
        )
    finally:
        for task in forger:
            task.cancel()
        await asyncio.gather(*forger, return_exceptions=True)
    assert code == 0
    (flight,) = list(tmp_path.iterdir())
    report = json.loads((flight / "report.json").read_text())
    assert report["victims"]["found"] == report["victims"]["total"] == 2
    assert report["end_reason"] == "victims"
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]
    events = read_events(flight / "events.jsonl")
    decisions = [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(events, "decision")
    ]
    clean = run_mission(load_mission(QUICKSTART), stop_when="victims", keep_trace=True)
    assert decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in clean.trace]
    # the forger was heard, once per (source, system) that a UAV owns on that link
    (fleet,) = opened
    assert sent[0] > 1000
    assert sum(link.stats.source_conflicts for link in fleet.links.values()) > 500
    conflicts = list(iter_events(events, "source_conflict"))
    claimed = {(e["uav"], e["sysid"]) for e in conflicts}
    assert claimed == {(u.name, u.sysid) for u in fleet.vehicles.values()}
    assert len(conflicts) == len({(e["source"], e["uav"]) for e in conflicts})
    types = {e["type"] for e in events.events}
    assert not types & {"failed", "failsafe", "battery", "link_lost", "bad_telemetry"}
    # the flight's cells never left the map
    assert all(u["final_cell"] is not None for u in report["uavs"])


def _lpn(peer: PeerAutopilot, boot_ms: int, n: float, e: float) -> None:
    peer.send(peer.mav.local_position_ned_encode(boot_ms, n, e, -2.0, 0.0, 0.0, 0.0))


async def _until(predicate, what: str) -> None:
    for _ in range(300):  # bounded: 3 s
        if predicate():
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"never: {what}")


#: the peer's own position stream would come after the test (every 1000 s)
QUIET = 0.001


async def test_impossible_telemetry_from_the_vehicle_itself_is_dropped_and_counted(link):
    reports: list[tuple[str, str, int]] = []
    async with PeerAutopilot(link.local_address, PeerConfig(sysid=4, telemetry_hz=QUIET)) as peer:
        async with Vehicle(link, 4) as v:
            v.on_bad_telemetry = lambda *a: reports.append(a)
            await v.wait_connected(2.0)
            _lpn(peer, 1000, 0.0, 0.0)
            await _until(lambda: v.position_ned is not None, "a first position")
            for i in range(10):
                _lpn(peer, 1100 + i, float("nan"), 0.0)  # non-finite
            _lpn(peer, 1200, 500.0, 0.0)  # 500 m in 0.2 s: a jump
            peer.send(peer.mav.extended_sys_state_encode(0, 9))  # no such landed state
            peer.send(peer.mav.battery_status_encode(0, 0, 0, 0, [0] * 10, 0, 0, 0, 101))
            _lpn(peer, 1300, 0.5, 0.0)  # a true one: 0.5 m in 0.3 s
            await _until(lambda: v.position_ned == (0.5, 0.0, -2.0), "the true position")
            assert v.bad_telemetry == {
                ("LOCAL_POSITION_NED", "non_finite"): 10,
                ("LOCAL_POSITION_NED", "jump"): 1,
                ("EXTENDED_SYS_STATE", "out_of_range"): 1,
                ("BATTERY_STATUS", "out_of_range"): 1,
            }
            assert v.battery_percent is None
            # reported at the 1st and the 10th of each kind, not at every one
            assert [r for r in reports if r[1] == "non_finite"] == [
                ("LOCAL_POSITION_NED", "non_finite", 1),
                ("LOCAL_POSITION_NED", "non_finite", 10),
            ]


async def test_a_position_off_the_map_is_refused_as_bad_telemetry(link):
    async with PeerAutopilot(link.local_address, PeerConfig(sysid=5, telemetry_hz=QUIET)) as peer:
        async with Vehicle(link, 5, start_cell=(1, 1), cell_size_m=2.0) as v:
            v.position_guard = lambda ned: off_map(ned, 2.0, (1, 1), (4, 4))
            await v.wait_connected(2.0)
            _lpn(peer, 1000, 0.0, 0.0)
            _lpn(peer, 6000, 0.0, -5.0)  # cell (1, -1): one cell outside, tolerated
            await _until(lambda: v.cell == (1, -1), "the edge position")
            _lpn(peer, 7000, 0.0, -7.0)  # cell (1, -2): off the map
            _lpn(peer, 8000, 2.0, 0.0)  # cell (2, 1)
            await _until(lambda: v.cell == (2, 1), "the position back on the map")
            assert v.bad_telemetry == {("LOCAL_POSITION_NED", "off_map"): 1}


async def test_a_frame_from_another_address_is_never_routed_and_reported_once(link):
    conflicts: list[tuple[str, str]] = []
    async with PeerAutopilot(link.local_address, PeerConfig(sysid=6)) as real:
        async with Vehicle(link, 6) as v:
            v.on_source_conflict = lambda *a: conflicts.append(a)
            await v.wait_connected(2.0)
            async with PeerAutopilot(link.local_address, PeerConfig(sysid=6)) as forger:
                forger.state.armed = True  # its heartbeats say armed
                for _ in range(100):  # bounded: 1 s
                    if link.stats.source_conflicts >= 5:
                        break
                    await asyncio.sleep(0.01)
            assert link.stats.source_conflicts >= 5
            assert not v.armed
            here = real.transport.get_extra_info("sockname")
            assert link.bound_peer(6) == here[:2]
            assert len(conflicts) == 1 and conflicts[0][1] == f"{here[0]}:{here[1]}"


async def test_on_one_shared_network_a_forger_takes_neither_vehicle():
    """The issue's setup: two ArduPilot mock vehicles on one UDP network, a forger beside
    them claiming both; the fleet keeps their true state and still commands them."""
    from sitl_mock import MockConfig, MockFleet
    from sitl_mock.ports import free_udp_port
    from swarmctl.fleet import FleetConfig, VehicleSpec

    network = f"udp:127.0.0.1:{free_udp_port()}"
    mock_cfg = MockConfig(count=2, autopilot="ardupilot", speedup=5.0, base_port=0,
                          network=network, ekf_align_s=0)  # fmt: skip
    sent = [0]
    async with MockFleet(mock_cfg) as mock:
        specs = [VehicleSpec("u0", (0, 0)), VehicleSpec("u1", (0, 1))]
        config = FleetConfig(discover_timeout_s=5.0)
        async with Fleet(specs, 2.0, network=mock.endpoints[0], config=config) as fleet:
            vehicles = list(fleet.vehicles.values())
            await asyncio.gather(*(v.wait_ready(10.0) for v in vehicles))
            (link,) = fleet.links.values()
            forger = asyncio.create_task(_forge([("127.0.0.1", link.local_address[1])], sent))
            try:
                for v in vehicles:
                    await v.set_mode("GUIDED")
                    await v.arm()  # acked by the vehicle, not by the forger's COMMAND_ACKs
                await _until(lambda: link.stats.source_conflicts > 100, "the forger heard")
                for v in vehicles:
                    assert v.armed and v.mode_name == "GUIDED"
                    assert v.position_ned is not None and abs(v.position_ned[0]) < 1.0
                    assert v.battery_percent is not None and v.battery_percent > 50
                    assert len(v.conflicting_sources) == 1
                    await v.disarm()
            finally:
                forger.cancel()
                await asyncio.gather(forger, return_exceptions=True)
