"""Each fault kind, injected into the in-process mock, as a real pymavlink client on 127.0.0.1
UDP sees it. Times are simulated seconds; waits are bounded in wall time."""

from __future__ import annotations

import asyncio
import json
import os
import time

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from sitl_mock import MockConfig, MockFleet  # noqa: E402
from sitl_mock.faults import Fault, FaultError, FaultSchedule  # noqa: E402
from swarmctl.mission import mission_from_text  # noqa: E402
from swarmctl.world import save_movingai  # noqa: E402

M = mavutil.mavlink


class Client:
    """A ground station on one vehicle's endpoint: pymavlink mavutil, polled without blocking."""

    def __init__(self, endpoint: str) -> None:
        self.conn = mavutil.mavlink_connection(
            endpoint, source_system=255, source_component=190, dialect="ardupilotmega"
        )
        self.log: list[tuple[float, object]] = []  # (wall time, message)

    def poll(self) -> None:
        for _ in range(10_000):
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                return
            if msg.get_type() != "BAD_DATA":
                self.log.append((time.monotonic(), msg))

    async def run(self, wall_s: float) -> None:
        """Receive for ``wall_s`` seconds."""
        end = time.monotonic() + wall_s
        while time.monotonic() < end:
            self.poll()
            await asyncio.sleep(0.005)

    async def wait(self, pred, wall_s: float):
        """First message (received from now on) satisfying ``pred``, or None after ``wall_s``."""
        start = len(self.log)
        end = time.monotonic() + wall_s
        while time.monotonic() < end:
            self.poll()
            for _, msg in self.log[start:]:
                if pred(msg):
                    return msg
            start = len(self.log)
            await asyncio.sleep(0.005)
        return None

    def command(self, sysid: int, cmd: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(sysid, 1, cmd, 0, *p)

    async def ack(self, sysid: int, cmd: int, wall_s: float = 1.0):
        return await self.wait(
            lambda m: m.get_type() == "COMMAND_ACK" and m.command == cmd
            and m.get_srcSystem() == sysid,
            wall_s,
        )  # fmt: skip

    def texts(self) -> list[str]:
        return [m.text for _, m in self.log if m.get_type() == "STATUSTEXT"]

    def of(self, kind: str, component: int | None = None) -> list[tuple[float, object]]:
        return [
            (t, m) for t, m in self.log
            if m.get_type() == kind and (component is None or m.get_srcComponent() == component)
        ]  # fmt: skip

    def close(self) -> None:
        self.conn.close()


def _schedule(*faults: Fault, seed: int = 0) -> FaultSchedule:
    return FaultSchedule(list(faults), seed=seed)


def _mission(tmp_path, gps_denied: bool = True):
    blocked = np.zeros((8, 10), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    save_movingai(tmp_path / "room.map", blocked)
    text = f"""\
world:
  map: room.map
  victims: [[3, 3]]
  origin: {{lat_deg: 46.6, lon_deg: 8.6, alt_m: 1100}}
  gps_denied: {str(gps_denied).lower()}
fleet:
  - {{id: uav1, start: [1, 1]}}
  - {{id: uav2, start: [1, 2]}}
"""
    return mission_from_text(text, "room.yaml", tmp_path)


async def _arm(client: Client, sysid: int) -> None:
    for _ in range(20):
        client.command(sysid, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        ack = await client.ack(sysid, M.MAV_CMD_COMPONENT_ARM_DISARM, 0.5)
        if ack is not None and ack.result == M.MAV_RESULT_ACCEPTED:
            return
    raise AssertionError("vehicle did not arm")


def _armed(hb) -> bool:
    return bool(hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)


async def test_packet_loss_out_drops_that_share_of_the_vehicles_packets(tmp_path):
    loss = Fault("packet_loss", vehicle=1, percent=30.0, direction="out")
    config = MockConfig(count=2, speedup=10.0, base_port=0, faults=_schedule(loss))
    async with MockFleet(config) as fleet:
        lossy, clean = Client(fleet.endpoints[0]), Client(fleet.endpoints[1])
        await asyncio.gather(lossy.run(2.0), clean.run(0.0))
        await clean.run(0.05)
        lossy.close(), clean.close()
    received = [m for _, m in lossy.log if m.get_srcComponent() == 1]
    seqs = np.unwrap(np.array([m.get_seq() for m in received], dtype=float), period=256)
    sent = seqs[-1] - seqs[0] + 1
    assert sent > 300  # a bounded but meaningful sample
    assert 0.24 < 1.0 - len(received) / sent < 0.36


async def test_latency_adds_its_delay_to_a_command_round_trip(tmp_path):
    # 150 ms each way, simulated, at speedup 1: +300 ms wall on a round trip
    late = Fault("latency", vehicle=1, latency_ms=150.0)
    config = MockConfig(count=2, speedup=1.0, base_port=0, faults=_schedule(late))
    async with MockFleet(config) as fleet:
        clients = [Client(e) for e in fleet.endpoints]
        await asyncio.gather(*(c.wait(lambda m: m.get_type() == "HEARTBEAT", 3.0) for c in clients))
        rtts = {}
        for sysid, client in ((1, clients[0]), (2, clients[1])):
            samples = []
            for _ in range(3):
                t0 = time.monotonic()
                client.command(sysid, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
                assert await client.ack(sysid, M.MAV_CMD_REQUEST_MESSAGE, 2.0) is not None
                samples.append(time.monotonic() - t0)
            rtts[sysid] = min(samples)
        for c in clients:
            c.close()
    assert 0.25 < rtts[1] - rtts[2] < 0.45


async def test_link_cut_stops_traffic_both_ways_then_resumes(tmp_path):
    cut = Fault("link_cut", vehicle=2, start_s=2.0, end_s=5.0)
    log_path = tmp_path / "mock.jsonl"
    config = MockConfig(count=2, speedup=4.0, base_port=0, faults=_schedule(cut), log_path=log_path)
    async with MockFleet(config) as fleet:
        client = Client(fleet.endpoints[1])
        start = await client.wait(lambda m: m.get_type() == "STATUSTEXT", 2.0)
        t_cut = time.monotonic()
        # an arm command sent into the cut must never reach the vehicle
        client.command(2, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        await client.run(0.2)
        end = await client.wait(lambda m: m.get_type() == "STATUSTEXT", 2.0)
        t_end = time.monotonic()
        after = await client.wait(lambda m: m.get_type() == "HEARTBEAT", 1.0)
        await _arm(client, 2)  # and the link works again
        client.close()
    assert start is not None and start.text == "fault start: link_cut"
    assert end is not None and end.text == "fault end: link_cut"
    assert [m for t, m in client.log if t_cut + 0.05 < t < t_end - 0.05] == []
    assert t_end - t_cut > 0.5  # 3 simulated seconds at speedup 4
    assert after is not None and not _armed(after)
    events = [json.loads(line) for line in log_path.read_text().splitlines()]
    faults = [(e["event"], e["kind"], e["sysid"]) for e in events if e["event"].startswith("fault")]
    assert faults == [("fault_start", "link_cut", 2), ("fault_end", "link_cut", 2)]


async def test_motor_failure_disarms_the_vehicle_with_a_statustext():
    failure = Fault("motor_failure", vehicle=1, start_s=3.0)
    async with MockFleet(
        MockConfig(count=1, speedup=4.0, base_port=0, faults=_schedule(failure))
    ) as fleet:
        client = Client(fleet.endpoints[0])
        await client.wait(lambda m: m.get_type() == "HEARTBEAT", 2.0)
        await _arm(client, 1)
        armed = await client.wait(lambda m: m.get_type() == "HEARTBEAT" and _armed(m), 1.0)
        fell = await client.wait(
            lambda m: m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and not _armed(m),
            3.0,
        )
        client.close()
    assert armed is not None and fell is not None
    assert "fault start: motor_failure" in client.texts()


async def test_battery_critical_triggers_the_failsafe_mode():
    critical = Fault("battery_critical", vehicle=1, start_s=4.0)
    async with MockFleet(
        MockConfig(count=1, speedup=4.0, base_port=0, faults=_schedule(critical))
    ) as fleet:
        client = Client(fleet.endpoints[0])
        await client.wait(lambda m: m.get_type() == "HEARTBEAT", 2.0)
        await _arm(client, 1)
        client.command(1, M.MAV_CMD_NAV_TAKEOFF, *([float("nan")] * 7))
        before = await client.wait(lambda m: m.get_type() == "HEARTBEAT", 1.0)
        after = await client.wait(
            lambda m: m.get_type() == "HEARTBEAT" and m.custom_mode != before.custom_mode
            and m.custom_mode in (_px4_mode(4, 5), _px4_mode(4, 6)),
            4.0,
        )  # fmt: skip
        # PX4 streams BATTERY_STATUS at 0.5 Hz on the onboard link: wait for the next one
        battery = await client.wait(
            lambda m: m.get_type() == "BATTERY_STATUS" and m.battery_remaining <= 10, 3.0
        )  # PX4 flavour's critical level: 7 %
        client.close()
    assert after is not None, "no RTL/LAND after battery critical"
    assert battery is not None, "no BATTERY_STATUS at the critical level"
    assert "fault start: battery_critical" in client.texts()
    assert any(t.startswith("Battery critical") for t in client.texts())


def _px4_mode(main: int, sub: int) -> int:
    return main << 16 | sub << 24


async def test_sensor_dropout_stops_scans_but_not_the_companion_heartbeat(tmp_path):
    dropout = Fault("sensor_dropout", vehicle=1, start_s=2.0, end_s=4.0)
    config = MockConfig(
        mission=_mission(tmp_path), speedup=4.0, base_port=0, faults=_schedule(dropout)
    )
    async with MockFleet(config) as fleet:
        client = Client(fleet.endpoints[0])
        await client.run(1.6)  # 6.4 simulated seconds
        client.close()
    start = next(t for t, m in client.of("STATUSTEXT") if m.text == "fault start: sensor_dropout")
    end = next(t for t, m in client.of("STATUSTEXT") if m.text == "fault end: sensor_dropout")
    scans = [t for t, _ in client.of("OBSTACLE_DISTANCE", 191)]
    assert [t for t in scans if start + 0.05 < t < end - 0.05] == []
    assert any(t < start for t in scans) and any(t > end for t in scans)
    beats = [t for t, _ in client.of("HEARTBEAT", 191)]
    assert len(beats) >= 5


async def test_gps_loss_stops_global_position_int(tmp_path):
    gps = Fault("gps_loss", vehicle=1, start_s=2.0)
    config = MockConfig(
        mission=_mission(tmp_path, gps_denied=False), speedup=4.0, base_port=0,
        faults=_schedule(gps),
    )  # fmt: skip
    async with MockFleet(config) as fleet:
        client = Client(fleet.endpoints[0])
        lost = await client.wait(lambda m: m.get_type() == "STATUSTEXT", 2.0)
        t_lost = time.monotonic()
        await client.run(0.5)
        client.close()
    assert lost is not None and lost.text == "fault start: gps_loss"
    gpi = [t for t, _ in client.of("GLOBAL_POSITION_INT")]
    assert any(t < t_lost for t in gpi)
    assert [t for t in gpi if t > t_lost + 0.05] == []


async def test_fault_for_a_missing_vehicle_is_a_user_error():
    faults = _schedule(Fault("link_cut", vehicle=7, where="f.yaml:3: faults[0]"))
    with pytest.raises(
        FaultError, match=r"f.yaml:3: faults\[0\]: vehicle: no vehicle with system id 7"
    ):
        async with MockFleet(MockConfig(count=2, base_port=0, faults=faults)):
            pass
