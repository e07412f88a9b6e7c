"""MAVSDK 4 (the in-process C++ library) flies each flavour through a whole sortie, unmodified."""

from __future__ import annotations

import json
import math

import mavsdk
import pytest
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync, MavlinkMessage
from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw, VelocityNedYaw
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

from sitl_mock import geo
from tests.sitl_mock.clients import fleet, port_of, until

pytestmark = pytest.mark.slow


def _waypoint(home: tuple[float, float, float], north: float, east: float) -> MissionItem:
    lat, lon, _ = geo.offset_to_global(home, north, east, 0.0)
    return MissionItem(
        latitude_deg=lat,
        longitude_deg=lon,
        relative_altitude_m=3.0,
        speed_m_s=4.0,
        is_fly_through=True,
        gimbal_pitch_deg=float("nan"),
        gimbal_yaw_deg=float("nan"),
        camera_action=MissionItem.CameraAction.NONE,
        loiter_time_s=float("nan"),
        camera_photo_interval_s=float("nan"),
        acceptance_radius_m=1.0,
        yaw_deg=float("nan"),
        camera_photo_distance_m=float("nan"),
        vehicle_action=MissionItem.VehicleAction.NONE,
    )


async def _request_all_streams(system, sysid: int, rate_hz: int) -> None:
    """REQUEST_DATA_STREAM(MAV_DATA_STREAM_ALL) through MAVSDK's MavlinkDirect: what ground
    stations send ArduPilot, which streams nothing else unasked (MAVSDK asks only for
    EXTENDED_SYS_STATE and HOME_POSITION itself)."""
    fields = {
        "target_system": sysid,
        "target_component": 1,
        "req_stream_id": 0,
        "req_message_rate": rate_hz,
        "start_stop": 1,
    }
    await MavlinkDirectAsync(system).send_message(
        MavlinkMessage(
            message_name="REQUEST_DATA_STREAM",
            system_id=245,
            component_id=190,
            target_system_id=sysid,
            target_component_id=1,
            fields_json=json.dumps(fields),
        )
    )


async def _retry(call, timeout_s: float, what: str) -> None:
    async def attempt() -> bool:
        try:
            await call()
        except mavsdk.asyncio.MavsdkError:
            return False
        return True

    await until(attempt, timeout_s, what, poll_s=0.3)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_mavsdk_flies_a_whole_sortie(autopilot: str) -> None:
    mavsdk.log_subscribe(lambda *a: True)
    async with fleet(autopilot, speedup=8.0, ekf_align_s=4.0) as mock:
        v = mock.vehicles[0]
        sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{port_of(mock.endpoints[0])}")
            system = await sdk.first_autopilot(5.0)
            assert system is not None
            tel, action = TelemetryAsync(system), ActionAsync(system)
            offboard, mission = OffboardAsync(system), MissionAsync(system)
            if autopilot == "ardupilot":
                await _request_all_streams(system, v.sysid, 10)
            await until(tel.health_all_ok, 10, "health all ok")
            await action.arm()
            assert v.armed
            await _retry(action.takeoff, 10, "takeoff accepted")  # ArduPilot: after EKF
            await until(lambda: v.in_air and v.position_ned[2] < -1.8, 10, "takeoff")
            assert await tel.in_air()

            await offboard.set_position_ned(PositionNedYaw(6.0, 0.0, -3.0, 0.0))
            await offboard.start()
            assert v.mode_name == ("OFFBOARD" if autopilot == "px4" else "GUIDED")
            await until(lambda: math.dist(v.position_ned, (6, 0, -3)) < 0.3, 10, "offboard pos")
            await offboard.set_velocity_ned(VelocityNedYaw(0.0, 2.0, 0.0, 0.0))
            await until(lambda: v.position_ned[1] > 3.0, 10, "offboard velocity east")
            assert v.velocity_ned[1] > 1.5
            await offboard.stop()
            assert v.mode_name == ("LOITER" if autopilot == "px4" else "BRAKE")

            home = v.home_global()
            plan = MissionPlan([_waypoint(home, n, e) for n, e in ((0, 6), (6, 6), (6, 0))])
            await mission.upload_mission(plan)
            got = await mission.download_mission()
            assert len(got.mission_items) == 3
            assert got.mission_items[1].latitude_deg == pytest.approx(
                plan.mission_items[1].latitude_deg, abs=1e-6
            )
            await mission.start_mission()
            await until(mission.is_mission_finished, 25, "mission finished")
            assert math.dist(v.position_ned[:2], (6, 0)) < 1.5
            progress = await mission.mission_progress()
            assert progress.current == progress.total == 3

            await action.return_to_launch()
            await until(lambda: not v.armed, 30, "landed at home and disarmed")
            assert math.hypot(v.position_ned[0], v.position_ned[1]) < 0.6
            assert not v.in_air and not v.crashed
            await action.disarm()  # already disarmed: accepted
        finally:
            sdk.destroy()
