"""``sitl-mock world --attach`` against a vehicle speaking real MAVLink over 127.0.0.1 UDP.

The vehicle here is a pymavlink ``mavutil`` connection sending HEARTBEAT and
LOCAL_POSITION_NED like an autopilot; it reads back what the companion publishes.
"""

from __future__ import annotations

import asyncio
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from sitl_mock.attach import Attachment, parse_flag_endpoint, parse_sysids  # noqa: E402
from sitl_mock.perception import PerceptionConfig  # noqa: E402
from sitl_mock.ports import free_udp_port
from swarmctl.errors import UserError  # noqa: E402
from swarmctl.mission import load_mission  # noqa: E402
from swarmctl.wire.endpoint import parse_endpoint  # noqa: E402
from swarmctl.world import save_movingai  # noqa: E402

MISSION = """\
name: attach-test
world:
  map: room.map
  cell_size_m: 2.0
  victims: [[2, 4]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
sensor: {range_cells: 2}
"""


def _mission_file(tmp_path: Path) -> Path:
    blocked = np.zeros((6, 8), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    save_movingai(tmp_path / "room.map", blocked)
    path = tmp_path / "attach.yaml"
    path.write_text(MISSION, encoding="utf-8")
    return path


class _Autopilot:
    """A MAVLink vehicle as the companion sees it: heartbeat and local position, sim clock."""

    def __init__(self, port: int, sysid: int) -> None:
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}",
            source_system=sysid,
            source_component=1,
            dialect="ardupilotmega",
        )
        self.status = mavutil.mavlink.MAV_STATE_ACTIVE

    def heartbeat(self) -> None:
        self.conn.mav.heartbeat_send(2, 12, 0, 0, self.status)

    def position(self, t_s: float, north: float, east: float) -> None:
        self.conn.mav.local_position_ned_send(int(t_s * 1000), north, east, -1.5, 0, 0, 0)

    def drain(self) -> list:
        out = []
        for _ in range(10_000):
            msg = self.conn.recv_match(blocking=False)
            if msg is None:
                break
            out.append(msg)
        return out

    async def fly(self, seconds_sim: float, step_sim: float, speedup: float, north=0.0, east=0.0):
        """Report a fixed position every ``step_sim`` simulated seconds; collect replies."""
        received = []
        steps = round(seconds_sim / step_sim)
        for i in range(steps):
            if i % round(1.0 / step_sim) == 0:
                self.heartbeat()
            self.position(i * step_sim, north, east)
            await asyncio.sleep(step_sim / speedup)
            received += self.drain()
        await asyncio.sleep(0.05)
        return received + self.drain()


async def test_attach_publishes_perception_as_component_191_at_the_vehicle_clock_rate(tmp_path):
    port = free_udp_port()
    mission = load_mission(_mission_file(tmp_path))
    found: list[str] = []
    attachment = Attachment(
        [parse_endpoint(f"udpin:127.0.0.1:{port}")],
        mission,
        on_found=found.append,
        config=PerceptionConfig(rate_hz=10.0),
    )
    async with attachment:
        vehicle = _Autopilot(port, sysid=2)
        # 4 simulated seconds at speedup 10, position every 50 ms: 10 Hz scans = 40
        received = await vehicle.fly(4.0, 0.05, speedup=10.0, north=2.0, east=0.0)
        vehicle.conn.close()
    assert found == [
        f"found sysid 2 = uav2 (start [1, 2]) on udpin:127.0.0.1:{port}: "
        "publishing perception as component 191"
    ]
    ours = [m for m in received if m.get_srcSystem() == 2 and m.get_srcComponent() == 191]
    scans = [m for m in ours if m.get_type() == "OBSTACLE_DISTANCE"]
    targets = [m for m in ours if m.get_type() == "LANDING_TARGET"]
    beats = [m for m in ours if m.get_type() == "HEARTBEAT"]
    assert 38 <= len(scans) <= 41
    assert 3 <= len(beats) <= 5 and all(b.type == 18 and b.autopilot == 8 for b in beats)
    # uav2 at north 2 m of its start (1, 2) is in cell (2, 2): the victim (2, 4) is 2 cells east
    expected = mission.world.observe((2, 2), 0.0, mission.sensor)
    assert list(scans[0].distances[:72]) == list(expected.scan.distances_cm)
    assert len(targets) == len(scans)
    assert (targets[0].x, targets[0].y) == (2.0, 4.0)
    assert {t.time_usec for t in targets} == {s.time_usec for s in scans}
    assert attachment.vehicles[1].found is False  # uav1 never spoke


async def test_attach_stops_publishing_when_the_vehicle_reports_emergency(tmp_path):
    port = free_udp_port()
    mission = load_mission(_mission_file(tmp_path))
    async with Attachment(
        [parse_endpoint(f"udpin:127.0.0.1:{port}")], mission, on_found=lambda _: None
    ):
        vehicle = _Autopilot(port, sysid=1)
        alive = await vehicle.fly(1.0, 0.1, speedup=10.0)
        vehicle.status = mavutil.mavlink.MAV_STATE_EMERGENCY
        vehicle.heartbeat()
        await asyncio.sleep(0.05)
        vehicle.drain()
        crashed = await vehicle.fly(1.0, 0.1, speedup=10.0)
        vehicle.conn.close()
    assert sum(m.get_type() == "OBSTACLE_DISTANCE" for m in alive) >= 8
    assert not [m for m in crashed if m.get_srcComponent() == 191]


async def test_attach_forwards_both_ways_and_injects_perception(tmp_path):
    vehicle_port, controller_port = free_udp_port(), free_udp_port()
    mission = load_mission(_mission_file(tmp_path))
    controller = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{controller_port}",
        source_system=255,
        source_component=190,
        dialect="ardupilotmega",
    )
    async with Attachment(
        [parse_endpoint(f"udpin:127.0.0.1:{vehicle_port}")],
        mission,
        forward=parse_endpoint(f"udpout:127.0.0.1:{controller_port}"),
        on_found=lambda _: None,
    ):
        vehicle = _Autopilot(vehicle_port, sysid=1)
        await vehicle.fly(1.0, 0.1, speedup=10.0)
        seen = []
        for _ in range(200):
            msg = controller.recv_match(blocking=False)
            if msg is None:
                break
            seen.append(msg)
        controller.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)  # arm
        await asyncio.sleep(0.1)
        at_vehicle = [m for m in vehicle.drain() if m.get_type() == "COMMAND_LONG"]
        vehicle.conn.close()
    controller.close()
    kinds = {(m.get_srcComponent(), m.get_type()) for m in seen}
    assert {(1, "HEARTBEAT"), (1, "LOCAL_POSITION_NED"), (191, "OBSTACLE_DISTANCE")} <= kinds
    assert [m.command for m in at_vehicle] == [400]


def test_bad_endpoint_and_sysids_are_user_errors(tmp_path):
    with pytest.raises(UserError, match=r"^--attach: bad MAVLink endpoint 'udpin:127.0.0.1'"):
        parse_flag_endpoint("udpin:127.0.0.1", "--attach")
    with pytest.raises(UserError, match=r"^--forward: bad MAVLink endpoint 'carrier:pigeon'"):
        parse_flag_endpoint("carrier:pigeon", "--forward")
    with pytest.raises(UserError, match="--sysids"):
        parse_sysids("1,x")
    with pytest.raises(UserError, match="--sysids"):
        parse_sysids("0,1")
    mission = load_mission(_mission_file(tmp_path))
    with pytest.raises(UserError, match=r"--sysids: 3 system ids for a fleet of 2"):
        Attachment([parse_endpoint("udpin:127.0.0.1:1")], mission, sysids=[1, 2, 3])


async def test_attach_to_a_port_in_use_is_a_user_error(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        port = busy.getsockname()[1]
        attachment = Attachment(
            [parse_endpoint(f"udpin:127.0.0.1:{port}")],
            load_mission(_mission_file(tmp_path)),
        )
        with pytest.raises(
            UserError, match=rf"^--attach: cannot open MAVLink endpoint 'udpin:127.0.0.1:{port}'"
        ):
            async with attachment:
                pass


def test_cli_bad_flag_is_one_line_exit_2(tmp_path):
    mission = _mission_file(tmp_path)
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sitl_mock",
            "world",
            "--attach",
            "bogus",
            "--mission",
            str(mission),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert (
        len(proc.stderr.strip().splitlines()) == 1
        and "--attach: bad MAVLink endpoint 'bogus'" in proc.stderr
    )


async def test_attach_asks_ardupilot_for_positions_and_asks_again_after_a_reboot(tmp_path):
    """Against the ArduPilot mock's second link (it streams nothing unasked there): attach asks
    with SET_MESSAGE_INTERVAL, publishes perception, the mock routes it to the controller's
    link; after the controller reboots the autopilot (rates back to 0 Hz) attach asks again."""
    from sitl_mock import MockConfig, MockFleet
    from tests.sitl_mock.clients import Pymav, until

    mission = load_mission(_mission_file(tmp_path))
    notes: list[str] = []
    async with MockFleet(
        MockConfig(count=1, autopilot="ardupilot", speedup=5.0, base_port=0, gcs_base_port=0)
    ) as mock:
        controller = Pymav(mock.endpoints[0])
        attachment = Attachment(
            [parse_endpoint(mock.gcs_endpoints[0])], mission, on_found=notes.append,
            on_note=notes.append,
        )  # fmt: skip
        try:
            async with attachment:
                tracked = attachment.vehicles[1]
                await until(lambda: tracked.scans_sent >= 5, 10, "perception published")
                scan = await controller.recv(
                    "OBSTACLE_DISTANCE", 3, lambda m: m.get_srcComponent() == 191
                )
                assert scan is not None and scan.get_srcSystem() == 1
                assert tracked.asks == 1 and tracked.fallbacks == 0
                reboot = mavutil.mavlink.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
                assert await controller.command(reboot, 1) == 0  # every link back to 0 Hz
                sent = tracked.scans_sent
                await until(lambda: tracked.asks >= 2, 6, "asked again")
                await until(lambda: tracked.scans_sent > sent + 5, 6, "perception resumed")
        finally:
            controller.close()
    assert "asked sysid 1 for LOCAL_POSITION_NED at 10 Hz (SET_MESSAGE_INTERVAL)" in notes


async def test_attach_falls_back_to_request_data_stream_when_refused(tmp_path):
    port = free_udp_port()
    mission = load_mission(_mission_file(tmp_path))
    notes: list[str] = []
    async with Attachment(
        [parse_endpoint(f"udpin:127.0.0.1:{port}")], mission, on_found=notes.append,
        on_note=notes.append,
    ) as attachment:  # fmt: skip
        vehicle = _Autopilot(port, sysid=2)
        m = mavutil.mavlink
        streaming, received = False, []
        for i in range(120):  # 6 simulated s in steps of 50 ms, at speedup 10
            if i % 20 == 0:
                vehicle.heartbeat()
            for msg in vehicle.drain():
                received.append(msg)
                if (
                    msg.get_type() == "COMMAND_LONG"
                    and msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL
                ):
                    vehicle.conn.mav.command_ack_send(
                        msg.command, m.MAV_RESULT_UNSUPPORTED, 0, 0, 2, 191
                    )
                elif msg.get_type() == "REQUEST_DATA_STREAM" and msg.start_stop == 1:
                    streaming = msg.req_stream_id == m.MAV_DATA_STREAM_POSITION
            if streaming:
                vehicle.position(i * 0.05, 2.0, 0.0)
            await asyncio.sleep(0.005)
        vehicle.conn.close()
    tracked = attachment.vehicles[2]
    assert streaming and tracked.fallbacks >= 1 and tracked.scans_sent > 0
    assert (
        "sysid 2 refused SET_MESSAGE_INTERVAL (result 3): sent REQUEST_DATA_STREAM for the "
        "POSITION group"
    ) in notes
    assert any(x.get_type() == "OBSTACLE_DISTANCE" for x in received)
