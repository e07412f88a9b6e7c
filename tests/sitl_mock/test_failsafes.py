"""The failsafes a controller relies on, driven over real UDP with pymavlink."""

from __future__ import annotations

import math
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as M

from swarmctl.mission import load_mission
from tests.sitl_mock.clients import Pymav, fleet, mavutil, until

VEL_ONLY = 0x0FC7  # ignore position, acceleration, yaw, yaw rate


async def _airborne(gcs: Pymav, v, autopilot: str) -> None:
    await gcs.heartbeat()
    if autopilot == "ardupilot":
        await until(v.ekf_position_ok, 5, "EKF aligned")
        gcs.conn.set_mode("GUIDED")
        await until(lambda: v.mode_name == "GUIDED", 3, "GUIDED")
    assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    alt = float("nan") if autopilot == "px4" else 2.5
    assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *[0.0] * 6, alt) == M.MAV_RESULT_ACCEPTED
    await until(lambda: v.landed_state == M.MAV_LANDED_STATE_IN_AIR, 8, "airborne")


async def test_px4_refuses_offboard_without_setpoint_then_falls_back_to_hold() -> None:
    async with fleet("px4", speedup=10.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "px4")
            await until(lambda: v.mode_name == "LOITER", 3, "hold after takeoff")
            offboard = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
            result = await gcs.command(M.MAV_CMD_DO_SET_MODE, *offboard)
            assert result == M.MAV_RESULT_TEMPORARILY_REJECTED
            assert v.mode_name == "LOITER"
            gcs.setpoint(2.0, 0.0, -2.5)
            assert await gcs.command(M.MAV_CMD_DO_SET_MODE, *offboard) == M.MAV_RESULT_ACCEPTED
            assert v.mode_name == "OFFBOARD"
            # no more setpoints: after COM_OF_LOSS_T (1 s simulated = 0.1 s wall) -> hold
            text = await gcs.recv("STATUSTEXT", 3, lambda m: "Offboard lost" in m.text)
            assert text is not None and v.mode_name == "LOITER"
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: mavutil.mode_string_v10(m) == "LOITER")
            assert hb is not None and v.in_air
        finally:
            gcs.close()


async def test_ardupilot_zeroes_velocity_3s_after_last_update_but_keeps_position() -> None:
    async with fleet("ardupilot", speedup=5.0, ekf_align_s=0.5) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "ardupilot")
            gcs.setpoint(0, 0, 0, mask=VEL_ONLY, vel=(0.0, 1.0, 0.0))
            t0 = v.time_boot_s
            await until(lambda: v.velocity_ned[1] > 0.9, 3, "moving east")
            await until(
                lambda: abs(v.velocity_ned[1]) < 0.05 and v.time_boot_s - t0 > 3.0,
                5,
                "velocity zeroed",
            )
            stopped_after = v.time_boot_s - t0
            assert 3.0 < stopped_after < 5.0  # 3 s timeout plus braking at WPNAV_ACCEL
            assert v.mode_name == "GUIDED" and v.position_ned[1] > 2.0
            gcs.setpoint(v.position_ned[0] + 3.0, 0.0, -2.5)  # one position target, then silence
            goal = (v.position_ned[0] + 3.0, 0.0, -2.5)
            await until(lambda: math.dist(v.position_ned, goal) < 0.1, 10, "position kept")
        finally:
            gcs.close()


async def test_ardupilot_refuses_takeoff_until_ekf_has_position_and_auto_disarms() -> None:
    async with fleet("ardupilot", speedup=10.0, ekf_align_s=20.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            await gcs.ask_all({M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 2.0})  # 0 Hz until asked
            ekf = await gcs.recv("EKF_STATUS_REPORT", 3)
            assert ekf.flags & M.EKF_CONST_POS_MODE and not ekf.flags & M.EKF_POS_HORIZ_ABS
            gcs.conn.set_mode("GUIDED")
            await until(lambda: v.mode_name == "GUIDED", 3, "GUIDED")
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            takeoff = [0.0] * 6 + [3.0]
            assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *takeoff) == M.MAV_RESULT_FAILED
            armed_at = v.time_boot_s
            await until(lambda: not v.armed, 3, "auto-disarm")
            assert 9.5 < v.time_boot_s - armed_at < 11.0
            ekf = await gcs.recv(
                "EKF_STATUS_REPORT",
                3,
                lambda m: m.flags & M.EKF_POS_HORIZ_ABS,
            )
            assert ekf is not None and not ekf.flags & M.EKF_CONST_POS_MODE
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *takeoff) == M.MAV_RESULT_ACCEPTED
            await until(lambda: v.position_ned[2] < -2.7, 5, "takeoff after alignment")
        finally:
            gcs.close()


async def test_px4_battery_low_warns_critical_returns_emergency_lands() -> None:
    async with fleet("px4", speedup=10.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "px4")
            v.set_battery_fraction(0.12)
            low = await gcs.recv("STATUSTEXT", 3, lambda m: "Battery low" in m.text)
            assert low is not None and v.mode_name == "LOITER"
            v.set_battery_fraction(0.06)
            crit = await gcs.recv("STATUSTEXT", 3, lambda m: "Battery critical" in m.text)
            assert crit is not None and v.mode_name == "RTL"
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: m.system_status == M.MAV_STATE_CRITICAL)
            assert hb is not None
            v.set_battery_fraction(0.04)
            await until(lambda: v.mode_name == "LAND", 3, "emergency land")
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        finally:
            gcs.close()


async def test_ardupilot_battery_failsafe_follows_fs_batt_params() -> None:
    async with fleet("ardupilot", speedup=10.0, ekf_align_s=0.5) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "ardupilot")
            v.set_battery_fraction(0.12)  # FS_BATT_ENABLE = 2: RTL
            await until(lambda: v.mode_name == "RTL", 3, "low battery RTL")
            v.set_battery_fraction(0.05)  # BATT_FS_CRT_ACT = 1: land
            await until(lambda: v.mode_name == "LAND", 3, "critical battery land")
            await until(lambda: not v.armed, 10, "landed and disarmed")
            await gcs.ask_all({M.MAVLINK_MSG_ID_SYS_STATUS: 2.0})
            prearm = await gcs.recv(
                "SYS_STATUS", 3, lambda m: not m.onboard_control_sensors_health & (1 << 28)
            )
            assert prearm is not None
            result = await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            assert result == M.MAV_RESULT_FAILED and not v.armed
        finally:
            gcs.close()


async def test_battery_drains_with_flight_time_to_a_motor_stop() -> None:
    async with fleet("px4", speedup=20.0) as mock:
        v = mock.vehicles[0]
        v.env.battery_capacity_s = 30.0  # 1.5 s wall of charge
        v.params.set("BAT_CRIT_THR", 0.0)
        v.params.set("BAT_EMERGEN_THR", 0.0)
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "px4")
            await until(lambda: v.crashed, 5, "battery depleted")
            assert v.out_reason == "battery depleted" and not v.armed
        finally:
            gcs.close()


def _walled_mission(tmp_path: Path) -> Path:
    rows = ["..@..", "..@..", "..@..", "..@..", "..@.."]
    (tmp_path / "wall.map").write_text(
        "type octile\nheight 5\nwidth 5\nmap\n" + "\n".join(rows) + "\n"
    )
    (tmp_path / "wall.yaml").write_text(
        "name: wall\nworld: {map: wall.map, cell_size_m: 2.0, victims: [[0, 4]]}\n"
        "fleet:\n  - {id: a, start: [2, 0]}\n  - {id: b, start: [2, 3], sysid: 7}\n"
        "flight: {altitude_m: 1.5}\n"
    )
    return tmp_path / "wall.yaml"


async def test_flying_into_a_wall_is_a_crash(tmp_path: Path) -> None:
    mission = load_mission(_walled_mission(tmp_path))
    async with fleet("px4", mission=mission, speedup=10.0) as mock:
        a, b = mock.vehicles
        assert (a.sysid, a.start_cell, b.sysid, b.start_cell) == (1, (2, 0), 7, (2, 3))
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, a, "px4")
            assert a.position_ned[2] == -1.5 or abs(a.position_ned[2] + 1.5) < 0.3
            gcs.setpoint(0.0, 2.0, -1.5)  # cell (2, 1): free
            # DO_SET_MODE by number: the companion's heartbeat (component 191) would make
            # mavutil.set_mode guess the wrong autopilot
            offboard = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
            assert await gcs.command(M.MAV_CMD_DO_SET_MODE, *offboard) == M.MAV_RESULT_ACCEPTED

            def east(x: float) -> bool:
                gcs.setpoint(0.0, x, -1.5)
                return a.crashed or math.dist(a.position_ned, (0.0, x, -1.5)) < 0.1

            await until(lambda: east(2.0), 5, "free neighbour reached")
            assert not a.crashed
            await until(lambda: east(4.0), 5, "into the wall")  # cell (2, 2) is a wall
            assert a.crashed and "crash" in a.out_reason and not a.armed
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: m.system_status == M.MAV_STATE_EMERGENCY)
            assert hb is not None
            await until(lambda: not a.in_air, 5, "fell")
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED
            assert not b.crashed
        finally:
            gcs.close()


async def test_motor_failure_hook_drops_the_vehicle_out() -> None:
    async with fleet("ardupilot", speedup=10.0, ekf_align_s=0.5) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await _airborne(gcs, v, "ardupilot")
            v.fail_motor("test")
            text = await gcs.recv("STATUSTEXT", 3, lambda m: "motor failure" in m.text)
            assert text is not None and v.crashed and not v.armed
            await until(lambda: not v.in_air, 3, "fall")
            # it keeps falling below the in-air threshold and comes to rest on the ground
            await until(lambda: v.position_ned[2] == 0.0, 3, "resting on the ground")
            assert not v.armed and v.crashed
        finally:
            gcs.close()
