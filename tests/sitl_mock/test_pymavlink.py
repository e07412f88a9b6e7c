"""pymavlink's mavutil flies both flavours: heartbeat, mode names, set_mode, arm, takeoff, land."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from tests.sitl_mock.clients import Pymav, fleet, mavutil, until

TAKEOFF = {"px4": float("nan"), "ardupilot": 3.0}


@pytest.mark.parametrize(
    ("autopilot", "boot", "guided"),
    [
        ("px4", "LOITER", "OFFBOARD"),
        ("ardupilot", "STABILIZE", "GUIDED"),
    ],
)
async def test_pymavlink_set_mode_arm_takeoff_land(autopilot: str, boot: str, guided: str) -> None:
    async with fleet(autopilot, speedup=10.0, ekf_align_s=0.5) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            hb = await gcs.heartbeat()
            assert hb.autopilot == (
                M.MAV_AUTOPILOT_PX4 if autopilot == "px4" else M.MAV_AUTOPILOT_ARDUPILOTMEGA
            )
            assert hb.type == M.MAV_TYPE_QUADROTOR and hb.get_srcComponent() == 1
            assert mavutil.mode_string_v10(hb) == boot
            # what a client must do on ArduPilot (it streams nothing unasked); PX4 accepts too
            await gcs.ask_all(
                {
                    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
                    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
                }
            )
            if autopilot == "ardupilot":
                await until(v.ekf_position_ok, 3, "EKF aligned")
                gcs.conn.set_mode("GUIDED")
                hb = await gcs.recv(
                    "HEARTBEAT", 3, lambda m: mavutil.mode_string_v10(m) == "GUIDED"
                )
                assert hb is not None
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            armed = M.MAV_MODE_FLAG_SAFETY_ARMED
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: m.base_mode & armed)
            assert hb is not None and hb.system_status == M.MAV_STATE_ACTIVE
            result = await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *[0.0] * 6, TAKEOFF[autopilot])
            assert result == M.MAV_RESULT_ACCEPTED
            await until(lambda: v.position_ned[2] < -2.2, 8, "climb")
            # stream setpoints, then switch to offboard / guided: the name decodes
            for _ in range(5):
                gcs.setpoint(3.0, -2.0, -2.5)
            gcs.conn.set_mode(guided)
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: mavutil.mode_string_v10(m) == guided)
            assert hb is not None

            def stream_and_check() -> bool:
                gcs.setpoint(3.0, -2.0, -2.5)
                return math.dist(v.position_ned, (3, -2, -2.5)) < 0.2

            await until(stream_and_check, 8, "offboard position reached")
            lpn = await gcs.recv(
                "LOCAL_POSITION_NED", 3, lambda m: math.dist((m.x, m.y, m.z), (3, -2, -2.5)) < 0.3
            )
            assert lpn is not None
            assert await gcs.command(M.MAV_CMD_NAV_LAND) == M.MAV_RESULT_ACCEPTED
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: mavutil.mode_string_v10(m) == "LAND")
            assert hb is not None
            await until(lambda: not v.armed, 15, "touchdown and disarm")
            ess = await gcs.recv(
                "EXTENDED_SYS_STATE", 3, lambda m: m.landed_state == M.MAV_LANDED_STATE_ON_GROUND
            )
            assert ess is not None
            assert v.position_ned[2] == 0.0 and not v.crashed
        finally:
            gcs.close()
