"""Autopilot differences as data, keyed by ``HEARTBEAT.autopilot`` (PX4 12, ArduPilot 3).

Everything that differs between PX4 and ArduPilot copter for this controller is in one
``Flavour`` record: mode names and their ``custom_mode`` numbers, how a mode is split into
DO_SET_MODE parameters, which mode each role uses (offboard, hold, land, RTL), the takeoff and
offboard rules, what "ready to fly" means and the setpoint type mask. The vehicle code reads the
record and never branches on the autopilot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from swarmctl.fleet.streams import (
    DATA_STREAM_EXTENDED_STATUS,
    DATA_STREAM_EXTRA3,
    DATA_STREAM_POSITION,
    StreamRequest,
)

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_SYS_STATUS_PREARM_CHECK = 1 << 28
EKF_POS_HORIZ_ABS = 16
EKF_CONST_POS_MODE = 128

#: SET_POSITION_TARGET_LOCAL_NED type_mask bits: ignore acceleration (0x1C0), yaw (0x400) and
#: yaw rate (0x800); use position and velocity (the velocity is a feed-forward along the move).
TYPE_MASK_POSITION_VELOCITY = 0x1C0 | 0x400 | 0x800


def _px4(main: int, sub: int = 0) -> int:
    return main << 16 | sub << 24


@dataclass(frozen=True)
class Flavour:
    """How one autopilot family is flown over MAVLink."""

    name: str  # "px4" / "ardupilot" (the events' ``autopilot`` field)
    autopilot: int  # HEARTBEAT.autopilot
    modes: dict[str, int]  # mode name -> HEARTBEAT.custom_mode
    #: DO_SET_MODE param2.. are ``(custom_mode >> shift) & 0xFF`` for each shift
    mode_param_shifts: tuple[int, ...]
    offboard_mode: str
    hold_mode: str
    land_mode: str
    rtl_mode: str
    #: mode to enter before NAV_TAKEOFF (None: any mode, after arming)
    takeoff_mode: str | None
    #: NAV_TAKEOFF param7 carries the altitude (else every param is NaN: the vehicle's own default)
    takeoff_altitude_in_param7: bool
    #: setpoints that must have been sent before switching to the offboard mode
    setpoints_before_offboard: int
    #: the telemetry the controller reads, asked for on every link (fleet/streams.py)
    telemetry: tuple[StreamRequest, ...] = ()
    #: readiness: SYS_STATUS health bits that must be set, local position needed, EKF flags
    ready_health_bits: int = 0
    ready_needs_local_position: bool = False
    ready_ekf_set: int = 0
    ready_ekf_clear: int = 0
    #: parameter that sets the takeoff altitude before NAV_TAKEOFF (PX4 MIS_TAKEOFF_ALT)
    takeoff_altitude_param: str | None = None
    setpoint_type_mask: int = TYPE_MASK_POSITION_VELOCITY
    _names: dict[int, str] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_names", {v: k for k, v in self.modes.items()})

    def mode_name(self, custom_mode: int) -> str:
        """The name of a HEARTBEAT custom_mode (``custom_mode=N`` when not in the table)."""
        return self._names.get(custom_mode, f"custom_mode={custom_mode}")

    def set_mode_params(self, name: str, armed: bool) -> tuple[float, ...]:
        """DO_SET_MODE params 1.. for mode ``name`` (param1 = base-mode flags).

        Raises:
            KeyError: the flavour has no such mode.
        """
        custom = self.modes[name]
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        return (float(base), *(float((custom >> s) & 0xFF) for s in self.mode_param_shifts))

    def takeoff_params(self, altitude_m: float) -> tuple[float, ...]:
        """The seven NAV_TAKEOFF params."""
        if self.takeoff_altitude_in_param7:
            return (0.0, 0.0, 0.0, math.nan, 0.0, 0.0, float(altitude_m))
        return (math.nan,) * 7

    @property
    def ready_messages(self) -> tuple[str, ...]:
        """The messages readiness is judged from (a wait names the ones never heard)."""
        names = []
        if self.ready_health_bits:
            names.append("SYS_STATUS")
        if self.ready_needs_local_position:
            names.append("LOCAL_POSITION_NED")
        if self.ready_ekf_set or self.ready_ekf_clear:
            names.append("EKF_STATUS_REPORT")
        return tuple(names)

    def not_ready(
        self,
        health_bits: int | None,
        have_local_position: bool,
        ekf_flags: int | None,
    ) -> str | None:
        """What readiness still waits for, from the latest SYS_STATUS health,
        LOCAL_POSITION_NED and EKF_STATUS_REPORT flags (None: not received yet); None when
        ready to arm and take off."""
        if self.ready_ekf_set or self.ready_ekf_clear:
            if ekf_flags is None:
                return "EKF_STATUS_REPORT"
            if (
                ekf_flags & self.ready_ekf_set != self.ready_ekf_set
                or ekf_flags & self.ready_ekf_clear
            ):
                return f"EKF position (flags 0x{ekf_flags:x})"
        if self.ready_needs_local_position and not have_local_position:
            return "LOCAL_POSITION_NED"
        if self.ready_health_bits:
            if health_bits is None:
                return "SYS_STATUS"
            if health_bits & self.ready_health_bits != self.ready_health_bits:
                return "armable (SYS_STATUS pre-arm check)"
        return None

    def ready(
        self,
        health_bits: int | None,
        have_local_position: bool,
        ekf_flags: int | None,
    ) -> bool:
        """Ready to arm and take off (see ``not_ready``)."""
        return self.not_ready(health_bits, have_local_position, ekf_flags) is None


PX4 = Flavour(
    name="px4",
    autopilot=MAV_AUTOPILOT_PX4,
    modes={
        "MANUAL": _px4(1),
        "ALTCTL": _px4(2),
        "POSCTL": _px4(3),
        "READY": _px4(4, 1),
        "TAKEOFF": _px4(4, 2),
        "HOLD": _px4(4, 3),
        "MISSION": _px4(4, 4),
        "RTL": _px4(4, 5),
        "LAND": _px4(4, 6),
        "PRECLAND": _px4(4, 9),
        "ACRO": _px4(5),
        "OFFBOARD": _px4(6),
        "STABILIZED": _px4(7),
    },
    mode_param_shifts=(16, 24),
    offboard_mode="OFFBOARD",
    hold_mode="HOLD",
    land_mode="LAND",
    rtl_mode="RTL",
    takeoff_mode=None,
    takeoff_altitude_in_param7=False,
    setpoints_before_offboard=5,
    # PX4 streams these unasked on its links, but at rates of its choosing per link mode
    # (mavlink_main.cpp configure_streams_to_default): ask for the rates we need
    telemetry=(
        StreamRequest("LOCAL_POSITION_NED", 10.0),
        StreamRequest("SYS_STATUS", 2.0),
        StreamRequest("EXTENDED_SYS_STATE", 2.0),
        StreamRequest("BATTERY_STATUS", 1.0),
    ),
    ready_health_bits=MAV_SYS_STATUS_PREARM_CHECK,
    ready_needs_local_position=True,
    # NAV_TAKEOFF's param7 is AMSL on PX4; with NaN it climbs to MIS_TAKEOFF_ALT (2.5 m by
    # default, measured on PX4 SITL): set that parameter to the mission's altitude first
    takeoff_altitude_param="MIS_TAKEOFF_ALT",
)

ARDUPILOT = Flavour(
    name="ardupilot",
    autopilot=MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes={
        "STABILIZE": 0,
        "ACRO": 1,
        "ALT_HOLD": 2,
        "AUTO": 3,
        "GUIDED": 4,
        "LOITER": 5,
        "RTL": 6,
        "CIRCLE": 7,
        "LAND": 9,
        "POSHOLD": 16,
        "BRAKE": 17,
        "SMART_RTL": 21,
    },
    mode_param_shifts=(0,),
    offboard_mode="GUIDED",
    hold_mode="BRAKE",  # holds position without a pilot stick or GPS-loiter assumptions
    land_mode="LAND",
    rtl_mode="RTL",
    takeoff_mode="GUIDED",
    takeoff_altitude_in_param7=True,
    setpoints_before_offboard=0,
    # ArduPilot streams none of these until asked (its MAVn_* rates default to 0); the
    # REQUEST_DATA_STREAM groups are ArduCopter/GCS_Mavlink.cpp's STREAM_* lists
    telemetry=(
        StreamRequest("LOCAL_POSITION_NED", 10.0, DATA_STREAM_POSITION),
        StreamRequest("SYS_STATUS", 2.0, DATA_STREAM_EXTENDED_STATUS),
        StreamRequest("EXTENDED_SYS_STATE", 2.0, DATA_STREAM_EXTENDED_STATUS),
        StreamRequest("EKF_STATUS_REPORT", 2.0, DATA_STREAM_EXTRA3),
        StreamRequest("BATTERY_STATUS", 1.0, DATA_STREAM_EXTRA3),
    ),
    ready_ekf_set=EKF_POS_HORIZ_ABS,
    ready_ekf_clear=EKF_CONST_POS_MODE,
)

FLAVOURS: dict[int, Flavour] = {f.autopilot: f for f in (PX4, ARDUPILOT)}


def flavour_for(autopilot: int) -> Flavour | None:
    """The flavour for a HEARTBEAT.autopilot value, None when unsupported."""
    return FLAVOURS.get(autopilot)
