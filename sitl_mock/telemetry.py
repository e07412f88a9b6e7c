"""The telemetry messages a vehicle sends, built from its state (``streams`` decides when).

Message objects are built once per vehicle and refreshed in place (cheaper than constructing).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink

if TYPE_CHECKING:
    from sitl_mock.vehicle import Vehicle

M = mavlink
EKF_GOOD = (
    M.EKF_ATTITUDE
    | M.EKF_VELOCITY_HORIZ
    | M.EKF_VELOCITY_VERT
    | M.EKF_POS_HORIZ_REL
    | M.EKF_POS_HORIZ_ABS
    | M.EKF_POS_VERT_ABS
    | M.EKF_PRED_POS_HORIZ_REL
    | M.EKF_PRED_POS_HORIZ_ABS
)
EKF_ALIGNING = M.EKF_ATTITUDE | M.EKF_VELOCITY_VERT | M.EKF_CONST_POS_MODE

_S = M  # sensor bits
SENSORS_BASE = (
    _S.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | _S.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | _S.MAV_SYS_STATUS_SENSOR_3D_MAG
    | _S.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | _S.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | _S.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | _S.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | _S.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | _S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | _S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | _S.MAV_SYS_STATUS_SENSOR_BATTERY
)
SENSOR_GPS = _S.MAV_SYS_STATUS_SENSOR_GPS
PREARM = _S.MAV_SYS_STATUS_PREARM_CHECK
_CELLS_V = 4
_CELL_FULL_MV, _CELL_EMPTY_MV = 4200, 3500
_UINT16_NONE = 65535


class Telemetry:
    """The streams of one vehicle: when each is due and how to build it."""

    def __init__(self, v: Vehicle) -> None:
        self.v = v
        self._hb = M.MAVLink_heartbeat_message(
            M.MAV_TYPE_QUADROTOR, v.flavour.autopilot, 0, 0, 0, 3
        )
        self._att = M.MAVLink_attitude_message(0, 0, 0, 0, 0, 0, 0)
        self._lpn = M.MAVLink_local_position_ned_message(0, 0, 0, 0, 0, 0, 0)
        self._gpi = M.MAVLink_global_position_int_message(0, 0, 0, 0, 0, 0, 0, 0, 0)
        self._vfr = M.MAVLink_vfr_hud_message(0, 0, 0, 0, 0, 0)
        self._ess = M.MAVLink_extended_sys_state_message(0, 0)
        self.builders = {
            M.MAVLINK_MSG_ID_HEARTBEAT: self.heartbeat,
            M.MAVLINK_MSG_ID_SYS_STATUS: self.sys_status,
            M.MAVLINK_MSG_ID_BATTERY_STATUS: self.battery_status,
            M.MAVLINK_MSG_ID_ATTITUDE: self.attitude,
            M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self.local_position,
            M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self.global_position,
            M.MAVLINK_MSG_ID_GPS_RAW_INT: self.gps_raw,
            M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: self.extended_sys_state,
            M.MAVLINK_MSG_ID_VFR_HUD: self.vfr_hud,
            M.MAVLINK_MSG_ID_MISSION_CURRENT: self.mission_current,
            M.MAVLINK_MSG_ID_HOME_POSITION: self.home_position,
            M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: self.gps_global_origin,
            M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: self.ekf_status,
            M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self.autopilot_version,
        }

    def build(self, msg_id: int) -> M.MAVLink_message | None:
        """The current ``msg_id`` message, or None when there is nothing to report."""
        return self.builders[msg_id]()

    # -- builders ---------------------------------------------------------------------------
    def heartbeat(self) -> M.MAVLink_message:
        v = self.v
        hb = self._hb
        mode = v.mode
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mode.base_flags
        if v.armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        hb.base_mode = base
        hb.custom_mode = mode.custom_mode
        hb.system_status = v.system_status
        return hb

    def sys_status(self) -> M.MAVLink_message:
        v = self.v
        present = SENSORS_BASE | PREARM
        health = SENSORS_BASE
        if v.gps_present:
            present |= SENSOR_GPS
            if v.gps_available:
                health |= SENSOR_GPS
        if v.prearm_ok():
            health |= PREARM
        mv = v.battery_voltage_mv()
        return M.MAVLink_sys_status_message(
            present,
            present,
            health,
            200,
            mv,
            1000 if v.in_air else 100,
            v.battery_remaining_pct(),
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )

    def battery_status(self) -> M.MAVLink_message:
        v = self.v
        cell = int(v.battery_voltage_mv() / _CELLS_V)
        voltages = [cell] * _CELLS_V + [_UINT16_NONE] * 6
        charge = v.battery_charge_state()
        return M.MAVLink_battery_status_message(
            0,
            M.MAV_BATTERY_FUNCTION_ALL,
            M.MAV_BATTERY_TYPE_LIPO,
            2500,
            voltages,
            1000 if v.in_air else 100,
            -1,
            -1,
            v.battery_remaining_pct(),
            int(v.battery_time_remaining_s()),
            charge,
            [0, 0, 0, 0],
            0,
            0,
        )

    def attitude(self) -> M.MAVLink_message:
        v = self.v
        a = self._att
        a.time_boot_ms = v.time_boot_ms
        a.roll, a.pitch, a.yaw = v.roll_rad, v.pitch_rad, v.yaw_rad
        a.yawspeed = v.yaw_rate_rps
        return a

    def local_position(self) -> M.MAVLink_message:
        v = self.v
        m = self._lpn
        m.time_boot_ms = v.time_boot_ms
        m.x, m.y, m.z = v.n, v.e, v.d
        m.vx, m.vy, m.vz = v.vn, v.ve, v.vd
        return m

    def global_position(self) -> M.MAVLink_message | None:
        v = self.v
        if not v.gps_available:
            return None
        lat, lon, alt = v.global_position()
        m = self._gpi
        m.time_boot_ms = v.time_boot_ms
        m.lat, m.lon = int(lat * 1e7), int(lon * 1e7)
        m.alt, m.relative_alt = int(alt * 1000), int(-v.d * 1000)
        m.vx, m.vy, m.vz = int(v.vn * 100), int(v.ve * 100), int(v.vd * 100)
        m.hdg = int(math.degrees(v.yaw_rad) % 360 * 100)
        return m

    def gps_raw(self) -> M.MAVLink_message | None:
        v = self.v
        if not v.gps_present:
            return None
        lat, lon, alt = v.global_position()
        ok = v.gps_available
        return M.MAVLink_gps_raw_int_message(
            int(v.time_boot_s * 1e6),
            M.GPS_FIX_TYPE_3D_FIX if ok else M.GPS_FIX_TYPE_NO_FIX,
            int(lat * 1e7) if ok else 0,
            int(lon * 1e7) if ok else 0,
            int(alt * 1000) if ok else 0,
            80,
            120,
            int(math.hypot(v.vn, v.ve) * 100),
            _UINT16_NONE,
            12 if ok else 0,
        )

    def extended_sys_state(self) -> M.MAVLink_message:
        m = self._ess
        m.vtol_state = M.MAV_VTOL_STATE_UNDEFINED
        m.landed_state = self.v.landed_state
        return m

    def vfr_hud(self) -> M.MAVLink_message:
        v = self.v
        m = self._vfr
        gs = math.hypot(v.vn, v.ve)
        m.airspeed = m.groundspeed = gs
        m.heading = int(math.degrees(v.yaw_rad) % 360)
        m.throttle = 50 if v.in_air else 0
        m.alt = v.home_alt_m - v.d
        m.climb = -v.vd
        return m

    def mission_current(self) -> M.MAVLink_message:
        seq, total, state = self.v.mission_status()
        return M.MAVLink_mission_current_message(seq, total, state, 0)

    def home_position(self) -> M.MAVLink_message:
        v = self.v
        lat, lon, alt = v.home_global()
        return M.MAVLink_home_position_message(
            int(lat * 1e7),
            int(lon * 1e7),
            int(alt * 1000),
            0.0,
            0.0,
            0.0,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            int(v.time_boot_s * 1e6),
        )

    def gps_global_origin(self) -> M.MAVLink_message:
        lat, lon, alt = self.v.home_global()  # the EKF origin is set where the vehicle boots
        return M.MAVLink_gps_global_origin_message(
            int(lat * 1e7), int(lon * 1e7), int(alt * 1000), int(self.v.time_boot_s * 1e6)
        )

    def ekf_status(self) -> M.MAVLink_message:
        good = self.v.ekf_position_ok()
        return M.MAVLink_ekf_status_report_message(
            EKF_GOOD if good else EKF_ALIGNING, 0.1, 0.1 if good else 1.5, 0.1, 0.1, 0.0, 0.0
        )

    def autopilot_version(self) -> M.MAVLink_message:
        v = self.v
        sysid = v.sysid
        return M.MAVLink_autopilot_version_message(
            v.flavour.capabilities,
            v.flavour.sw_version,
            0,
            0,
            0,
            [0] * 8,
            [0] * 8,
            [0] * 8,
            0x1209,
            0x5741,
            0x5357_0000 + sysid,
            list((0x5357_0000 + sysid).to_bytes(18, "little")),
        )
