"""PX4 and ArduPilot differences as data: modes, encodings, parameters, result codes, failsafes.

The vehicle code reads these tables; it never branches on the flavour's name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.streams import ARDUPILOT_STREAMS, PX4_STREAMS, StreamPolicy

CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
_STAB = mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
_GUIDED = mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
_AUTO = mavlink.MAV_MODE_FLAG_AUTO_ENABLED
_MANUAL = mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED

#: Behaviours the kinematic controller implements; every mode maps to one.
HOLD, TAKEOFF, OFFBOARD = "hold", "takeoff", "offboard"
MISSION, RTL, LAND = "mission", "rtl", "land"


@dataclass(frozen=True)
class Mode:
    """One flight mode: its name as pymavlink's ``mode_string_v10`` prints it, its custom_mode
    encoding, the behaviour it flies and the extra HEARTBEAT base_mode flags it shows."""

    name: str
    custom_mode: int
    behaviour: str
    base_flags: int


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


@dataclass(frozen=True)
class BatteryAction:
    """What a battery level triggers: ``threshold`` is a parameter name (fraction 0..1);
    ``action`` is fixed ("warn", "rtl", "land") or chosen by parameter ``action_param`` whose
    value indexes ``action_codes``."""

    level: str
    threshold_param: str
    action: str = "warn"
    action_param: str | None = None
    action_codes: tuple[str, ...] = ()


@dataclass(frozen=True)
class Flavour:
    """Everything that differs between the PX4 and the ArduPilot stand-in."""

    name: str
    autopilot: int
    modes: tuple[Mode, ...]
    boot_mode: str
    hold_mode: str  # where PX4 goes after takeoff, mission end and offboard loss
    offboard_mode: str
    mission_mode: str
    rtl_mode: str
    land_mode: str
    mission_end_mode: str | None  # None: stay in the mission mode, holding the last point
    sub_mode_param: bool  # DO_SET_MODE: PX4 main mode in param2, sub mode in param3
    takeoff_mode: str | None  # None: takeoff is flown inside the offboard (GUIDED) mode
    takeoff_needs_mode: str | None  # ArduPilot: NAV_TAKEOFF only in GUIDED
    takeoff_param7_amsl: bool  # PX4: param7 is AMSL; ArduPilot: relative to home
    needs_ekf_alignment: bool  # ArduPilot: NAV_TAKEOFF fails until EKF has a position
    offboard_needs_recent_setpoint_s: float | None  # PX4 refuses OFFBOARD without a setpoint
    offboard_loss: str  # "hold" (switch to hold_mode) or "zero_velocity"
    arm_denied: int
    #: ARM_DISARM param1 that is neither arm nor disarm: PX4 rounds it (``lroundf``) and
    #: refuses other values ("Unsupported ARM_DISARM param", Commander.cpp); ArduPilot wants
    #: exactly 1 or 0, else UNSUPPORTED (``GCS_MAVLINK::handle_command_component_arm_disarm``)
    arm_param_rounded: bool
    arm_param_refused: int
    mode_denied: int
    param_c_cast: bool  # ArduPilot sends integer params as float values; PX4 bytewise
    capabilities: int
    sw_version: int  # AUTOPILOT_VERSION.flight_sw_version
    #: role -> (parameter, scale to SI units)
    roles: dict[str, tuple[str, float]]
    battery: tuple[BatteryAction, ...]
    streams: StreamPolicy  # telemetry per link: defaults and what requests do
    announces_home: bool  # ArduPilot: HOME_POSITION + GPS_GLOBAL_ORIGIN once, when the EKF has them
    battery_unknown_s: float  # SYS_STATUS battery_remaining is -1 until then (simulated s)
    battery_refills_disarmed: bool  # PX4 SIH battery simulator is full again once disarmed
    landed_disarm_text: str  # STATUSTEXT of the auto-disarm after landing
    reboot_denied: int  # result of a reboot request while armed
    reboot_force_magic: float | None  # param6 that forces a reboot while armed
    params: dict[str, float] = field(default_factory=dict)
    int_params: frozenset[str] = frozenset()

    def mode(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise KeyError(name)

    def mode_by_custom(self, custom_mode: int) -> Mode | None:
        """The mode a DO_SET_MODE / SET_MODE custom_mode asks for, or None when unsupported."""
        for m in self.modes:
            if m.custom_mode == custom_mode:
                return m
        return None


_CAPS = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)

PX4 = Flavour(
    name="px4",
    autopilot=mavlink.MAV_AUTOPILOT_PX4,
    modes=(
        Mode("MANUAL", _px4(1), HOLD, _STAB | _MANUAL),
        Mode("ALTCTL", _px4(2), HOLD, _STAB | _MANUAL),
        Mode("POSCTL", _px4(3), HOLD, _STAB | _MANUAL | _GUIDED),
        Mode("TAKEOFF", _px4(4, 2), TAKEOFF, _STAB | _GUIDED | _AUTO),
        Mode("LOITER", _px4(4, 3), HOLD, _STAB | _GUIDED | _AUTO),
        Mode("MISSION", _px4(4, 4), MISSION, _STAB | _GUIDED | _AUTO),
        Mode("RTL", _px4(4, 5), RTL, _STAB | _GUIDED | _AUTO),
        Mode("LAND", _px4(4, 6), LAND, _STAB | _GUIDED | _AUTO),
        Mode("OFFBOARD", _px4(6), OFFBOARD, _STAB | _GUIDED | _AUTO),
    ),
    boot_mode="LOITER",
    hold_mode="LOITER",
    offboard_mode="OFFBOARD",
    mission_mode="MISSION",
    rtl_mode="RTL",
    land_mode="LAND",
    mission_end_mode="LOITER",
    sub_mode_param=True,
    takeoff_mode="TAKEOFF",
    takeoff_needs_mode=None,
    takeoff_param7_amsl=True,
    needs_ekf_alignment=False,
    offboard_needs_recent_setpoint_s=0.5,
    offboard_loss="hold",
    arm_denied=mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    arm_param_rounded=True,
    arm_param_refused=mavlink.MAV_RESULT_DENIED,
    mode_denied=mavlink.MAV_RESULT_TEMPORARILY_REJECTED,
    param_c_cast=False,
    capabilities=_CAPS | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE,
    sw_version=0x010F00FF,
    roles={
        "sysid": ("MAV_SYS_ID", 1.0),
        "speed_xy": ("MPC_XY_VEL_MAX", 1.0),
        "speed_up": ("MPC_Z_VEL_MAX_UP", 1.0),
        "speed_down": ("MPC_Z_VEL_MAX_DN", 1.0),
        "speed_land": ("MPC_LAND_SPEED", 1.0),
        "accel": ("MPC_ACC_HOR", 1.0),
        "yaw_rate": ("MPC_YAWRAUTO_MAX", 1.0),
        "takeoff_alt": ("MIS_TAKEOFF_ALT", 1.0),
        "rtl_alt": ("RTL_RETURN_ALT", 1.0),
        "offboard_loss_s": ("COM_OF_LOSS_T", 1.0),
        "disarm_preflight_s": ("COM_DISARM_PRFLT", 1.0),
        "disarm_land_s": ("COM_DISARM_LAND", 1.0),
        "acceptance_m": ("NAV_ACC_RAD", 1.0),
    },
    battery=(
        BatteryAction("low", "BAT_LOW_THR", "warn"),
        BatteryAction("critical", "BAT_CRIT_THR", "rtl"),
        BatteryAction("emergency", "BAT_EMERGEN_THR", "land"),
    ),
    streams=PX4_STREAMS,
    announces_home=False,  # HOME_POSITION / GPS_GLOBAL_ORIGIN are default streams instead
    battery_unknown_s=0.0,
    # src/modules/simulation/battery_simulator/BatterySimulator.cpp (Run): discharges while
    # armed; while disarmed the consumed charge is zeroed and the percentage set back to 1 at
    # once (measured on PX4 SIH: 99-100 % right after "Disarmed by landing")
    battery_refills_disarmed=True,
    # measured on PX4 SITL SIH (issue 12); commander's auto-disarm after COM_DISARM_LAND
    landed_disarm_text="Disarmed by landing",
    reboot_denied=mavlink.MAV_RESULT_DENIED,  # commander refuses to reboot while armed
    reboot_force_magic=None,
    params={
        "MAV_SYS_ID": 1,
        "MIS_TAKEOFF_ALT": 2.5,
        "MPC_XY_VEL_MAX": 5.0,
        "MPC_Z_VEL_MAX_UP": 3.0,
        "MPC_Z_VEL_MAX_DN": 1.5,
        "MPC_LAND_SPEED": 0.7,
        "MPC_ACC_HOR": 3.0,
        "MPC_YAWRAUTO_MAX": 45.0,
        "RTL_RETURN_ALT": 10.0,
        "COM_OF_LOSS_T": 1.0,
        "COM_DISARM_PRFLT": 10.0,
        "COM_DISARM_LAND": 2.0,
        "NAV_ACC_RAD": 1.0,
        "BAT_LOW_THR": 0.15,
        "BAT_CRIT_THR": 0.07,
        "BAT_EMERGEN_THR": 0.05,
    },
    int_params=frozenset({"MAV_SYS_ID"}),
)

ARDUPILOT = Flavour(
    name="ardupilot",
    autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes=(
        Mode("STABILIZE", 0, HOLD, _STAB | _MANUAL),
        Mode("ALT_HOLD", 2, HOLD, _STAB | _MANUAL),
        Mode("AUTO", 3, MISSION, _STAB | _GUIDED | _AUTO),
        Mode("GUIDED", 4, OFFBOARD, _STAB | _GUIDED),
        Mode("LOITER", 5, HOLD, _STAB | _MANUAL),
        Mode("RTL", 6, RTL, _STAB | _GUIDED | _AUTO),
        Mode("LAND", 9, LAND, _STAB | _GUIDED | _AUTO),
        Mode("POSHOLD", 16, HOLD, _STAB | _MANUAL),
        Mode("BRAKE", 17, HOLD, _STAB | _GUIDED),
    ),
    boot_mode="STABILIZE",
    hold_mode="LOITER",
    offboard_mode="GUIDED",
    mission_mode="AUTO",
    rtl_mode="RTL",
    land_mode="LAND",
    mission_end_mode=None,
    sub_mode_param=False,
    takeoff_mode=None,
    takeoff_needs_mode="GUIDED",
    takeoff_param7_amsl=False,
    needs_ekf_alignment=True,
    offboard_needs_recent_setpoint_s=None,
    offboard_loss="zero_velocity",
    arm_denied=mavlink.MAV_RESULT_FAILED,
    arm_param_rounded=False,
    arm_param_refused=mavlink.MAV_RESULT_UNSUPPORTED,
    mode_denied=mavlink.MAV_RESULT_FAILED,
    param_c_cast=True,
    capabilities=_CAPS | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST,
    sw_version=0x040600FF,
    roles={
        "sysid": ("MAV_SYSID", 1.0),
        "speed_xy": ("WPNAV_SPEED", 0.01),
        "speed_up": ("WPNAV_SPEED_UP", 0.01),
        "speed_down": ("WPNAV_SPEED_DN", 0.01),
        "speed_land": ("LAND_SPEED", 0.01),
        "accel": ("WPNAV_ACCEL", 0.01),
        "yaw_rate": ("ATC_RATE_Y_MAX", 1.0),
        "takeoff_alt": ("PILOT_TKOFF_ALT", 0.01),
        "rtl_alt": ("RTL_ALT", 0.01),
        "offboard_loss_s": ("GUID_TIMEOUT", 1.0),
        "disarm_preflight_s": ("DISARM_DELAY", 1.0),
        "disarm_land_s": ("LAND_DISARM_DELAY", 1.0),
        "acceptance_m": ("WPNAV_RADIUS", 0.01),
    },
    battery=(
        BatteryAction(
            "low",
            "BATT_LOW_FRAC",
            action_param="FS_BATT_ENABLE",
            action_codes=("warn", "land", "rtl"),
        ),
        BatteryAction(
            "critical",
            "BATT_CRT_FRAC",
            action_param="BATT_FS_CRT_ACT",
            action_codes=("warn", "land", "rtl"),
        ),
    ),
    streams=ARDUPILOT_STREAMS,
    announces_home=True,
    # measured on ArduCopter SITL: SYS_STATUS reports -1 % until the battery monitor starts
    # (issue 8); the mock's "a few seconds" is 3 s simulated
    battery_unknown_s=3.0,
    battery_refills_disarmed=False,
    landed_disarm_text="Disarmed (landed)",  # the mock's wording, not ArduPilot's
    reboot_denied=mavlink.MAV_RESULT_FAILED,  # GCS_MAVLINK::handle_preflight_reboot
    reboot_force_magic=20190226,
    params={
        "MAV_SYSID": 1,
        "WPNAV_SPEED": 500.0,
        "WPNAV_SPEED_UP": 250.0,
        "WPNAV_SPEED_DN": 150.0,
        "WPNAV_ACCEL": 250.0,
        "WPNAV_RADIUS": 100.0,
        "LAND_SPEED": 50.0,
        "ATC_RATE_Y_MAX": 45.0,
        "PILOT_TKOFF_ALT": 250.0,
        "RTL_ALT": 1000.0,
        "GUID_TIMEOUT": 3.0,
        "DISARM_DELAY": 10.0,
        "LAND_DISARM_DELAY": 2.0,  # measured: LAND disarms ~2 s after touchdown (issue 8)
        "FS_BATT_ENABLE": 2,
        "BATT_FS_CRT_ACT": 1,
        "BATT_LOW_FRAC": 0.15,
        "BATT_CRT_FRAC": 0.07,
    },
    int_params=frozenset({"MAV_SYSID", "FS_BATT_ENABLE", "BATT_FS_CRT_ACT"}),
)

FLAVOURS = {"px4": PX4, "ardupilot": ARDUPILOT}
