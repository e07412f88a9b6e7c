"""Perception end to end over 127.0.0.1 UDP: the in-process mock's companions, and
``sitl-mock world --attach`` (with ``--forward``) on a mock started without a mission."""

from __future__ import annotations

import asyncio
import os
import time

import numpy as np

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from sitl_mock import MockConfig, MockFleet  # noqa: E402
from sitl_mock.attach import Attachment  # noqa: E402
from sitl_mock.ports import free_udp_port
from swarmctl.flight.perception import PerceptionDecoder  # noqa: E402
from swarmctl.mission import mission_from_text  # noqa: E402
from swarmctl.wire.endpoint import parse_endpoint  # noqa: E402
from swarmctl.world import save_movingai  # noqa: E402


def _mission(tmp_path):
    blocked = np.zeros((8, 10), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[3, 1:4] = True
    save_movingai(tmp_path / "room.map", blocked)
    text = """\
world:
  map: room.map
  victims: [[2, 1], [5, 5]]
fleet:
  - {id: uav1, start: [1, 1]}
  - {id: uav2, start: [1, 2]}
"""
    return mission_from_text(text, "room.yaml", tmp_path)


async def _receive(conn, wall_s: float) -> list:
    out = []
    end = time.monotonic() + wall_s
    while time.monotonic() < end:
        for _ in range(10_000):
            msg = conn.recv_match(blocking=False)
            if msg is None:
                break
            if msg.get_type() != "BAD_DATA":
                out.append(msg)
        await asyncio.sleep(0.005)
    return out


def _client(endpoint: str):
    return mavutil.mavlink_connection(
        endpoint, source_system=255, source_component=190, dialect="ardupilotmega"
    )


async def test_mock_companion_publishes_scans_and_detections_at_the_rate(tmp_path):
    mission = _mission(tmp_path)
    async with MockFleet(MockConfig(mission=mission, speedup=4.0, base_port=0)) as fleet:
        conn = _client(fleet.endpoints[0])
        t0 = fleet.vehicles[0].time_boot_s
        received = await _receive(conn, 1.0)
        t1 = fleet.vehicles[0].time_boot_s
        conn.close()
    ours = [m for m in received if m.get_srcSystem() == 1 and m.get_srcComponent() == 191]
    scans = [m for m in ours if m.get_type() == "OBSTACLE_DISTANCE"]
    targets = [m for m in ours if m.get_type() == "LANDING_TARGET"]
    expected_scans = (t1 - t0) * 10.0  # 10 Hz of simulated time
    assert abs(len(scans) - expected_scans) <= 0.15 * expected_scans + 2
    assert len(targets) == len(scans)  # the victim north of the start is always in view
    assert any(m.get_type() == "HEARTBEAT" and m.type == 18 for m in ours)
    decoder = PerceptionDecoder("uav1", (1, 1), mission.sensor, mission.world.shape)
    observations = [o for o in (decoder.feed(m, (1, 1)) for m in ours) if o is not None]
    assert observations and all(
        o == mission.world.observe((1, 1), 0.0, mission.sensor) for o in observations
    )
    assert observations[-1].victims == ((2, 1),)
    assert decoder.stats.bad_total == 0
    stamps = [m.time_usec for m in scans]
    assert stamps == sorted(stamps) and t0 * 1e6 - 1e5 <= stamps[0] <= t1 * 1e6


async def test_attach_gives_a_mission_less_mock_perception_through_forward(tmp_path):
    mission = _mission(tmp_path)
    controller_port = free_udp_port()
    controller = _client(f"udpin:127.0.0.1:{controller_port}")
    found: list[str] = []
    async with MockFleet(MockConfig(count=2, speedup=4.0, base_port=0)) as fleet:
        assert fleet.perception is None  # no mission: the mock itself publishes nothing
        specs = [parse_endpoint(e) for e in fleet.endpoints]
        async with Attachment(
            specs, mission, forward=parse_endpoint(f"udpout:127.0.0.1:{controller_port}"),
            on_found=found.append,
        ) as attachment:  # fmt: skip
            received = await _receive(controller, 1.0)
            # commands from the controller reach the vehicle through the relay
            controller.mav.command_long_send(2, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            acks = await _receive(controller, 0.3)
            scans_sent = {t.sysid: t.scans_sent for t in attachment.vehicles.values()}
    controller.close()
    assert sorted(line.split()[2] for line in found) == ["1", "2"]
    by_sys = {
        sysid: [m for m in received if m.get_srcSystem() == sysid and m.get_srcComponent() == 191]
        for sysid in (1, 2)
    }
    for sysid, start in ((1, (1, 1)), (2, (1, 2))):
        scans = [m for m in by_sys[sysid] if m.get_type() == "OBSTACLE_DISTANCE"]
        assert len(scans) >= 25  # ~4 simulated s at 10 Hz, less the time to be found
        expected = mission.world.observe(start, 0.0, mission.sensor)
        assert list(scans[-1].distances[:72]) == list(expected.scan.distances_cm)
        assert scans_sent[sysid] >= len(scans)
    assert any(
        m.get_type() == "COMMAND_ACK" and m.command == 400 and m.get_srcSystem() == 2 for m in acks
    )
