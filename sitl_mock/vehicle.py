"""One mock vehicle: the autopilot state machine a MAVLink client talks to.

It answers commands, modes, parameters and missions like PX4 or ArduPilot (``flavours``), flies
a point mass (``kinematics``) in its own local NED frame (origin at its start cell centre), and
applies the failsafes a controller relies on: offboard loss, battery, EKF alignment, auto-disarm,
walls. Everything here runs on simulated time given by the fleet's tick.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import geo, kinematics
from sitl_mock.flavours import HOLD, LAND, MISSION, OFFBOARD, RTL, TAKEOFF, Flavour, Mode
from sitl_mock.kinematics import Limits, Target, hold_at
from sitl_mock.link import Packer, VehicleLink
from sitl_mock.missions import MissionProtocol
from sitl_mock.params import ParamStore
from sitl_mock.setpoints import from_local_ned
from sitl_mock.signing import SigningGuard
from sitl_mock.telemetry import DEFAULT_RATES_HZ, Telemetry
from swarmctl.grid import Cell, ned_to_cell

ACCEPTED = M.MAV_RESULT_ACCEPTED
DENIED = M.MAV_RESULT_DENIED
FAILED = M.MAV_RESULT_FAILED
UNSUPPORTED = M.MAV_RESULT_UNSUPPORTED
TEMP_REJECTED = M.MAV_RESULT_TEMPORARILY_REJECTED
AUTOPILOT_COMPONENT = 1
_IN_AIR_M = 0.1
_ARRIVE_ALT_M = 0.3
_FALL_CRASH_MPS = 2.0
_REFUSAL_NOTE_S = 0.5
_FORCE_MAGIC = 21196
#: global frames of mission items (x, y = lat, lon * 1e7 in MISSION_ITEM_INT, whichever name)
_GLOBAL_FRAMES = (
    M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
)
_AMSL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT)


@dataclass
class VehicleEnv:
    """What a vehicle takes from the mission (or the open-space defaults) and the fleet."""

    cell_size_m: float
    origin: tuple[float, float, float]  # lat, lon, alt of cell (0, 0)
    gps_denied: bool
    battery_capacity_s: float
    battery_low_fraction: float | None
    battery_critical_fraction: float | None
    takeoff_alt_m: float | None
    ekf_align_s: float
    signing_key: bytes | None
    clock: Callable[[], float]
    log: Callable[..., None]


class Vehicle:
    """A PX4- or ArduPilot-like multicopter on a MAVLink link (see module doc).

    Hook attributes for perception and faults: ``sysid``, ``start_cell``, ``position_ned``,
    ``velocity_ned``, ``armed``, ``crashed`` (out of the mission: wall, ground impact or motor
    failure; ``out_reason`` says which), ``in_air``, ``time_boot_s``, ``mode_name``, ``link``.
    """

    def __init__(
        self, sysid: int, start_cell: Cell, flavour: Flavour, env: VehicleEnv,
        send_raw: Callable[[bytes], None],
    ) -> None:
        self.sysid = sysid
        self.start_cell = start_cell
        self.flavour = flavour
        self.env = env
        self.link = VehicleLink(send_raw, env.clock)
        self.link.receiver = self._receive
        self._packers: dict[int, Packer] = {}
        self._guard = SigningGuard(env.signing_key) if env.signing_key is not None else None
        self._parser = M.MAVLink(None)
        self.refusals: Counter[str] = Counter()
        self._last_refusal_note = -math.inf
        self.handled = 0

        values = dict(flavour.params)
        values[flavour.roles["sysid"][0]] = sysid
        if env.takeoff_alt_m is not None:
            name, scale = flavour.roles["takeoff_alt"]
            values[name] = env.takeoff_alt_m / scale
        thresholds = [b.threshold_param for b in flavour.battery]
        if env.battery_low_fraction is not None:
            values[thresholds[0]] = env.battery_low_fraction
        if env.battery_critical_fraction is not None:
            values[thresholds[1]] = env.battery_critical_fraction
            if len(thresholds) > 2:
                values[thresholds[2]] = env.battery_critical_fraction / 2
        self.params = ParamStore(values, flavour.int_params, flavour.param_c_cast)
        self.limits = Limits()
        self._refresh_limits()

        self.n = self.e = self.d = 0.0
        self.vn = self.ve = self.vd = 0.0
        self.yaw_rad = self.yaw_rate_rps = self.roll_rad = self.pitch_rad = 0.0
        self.time_boot_s = 0.0
        self.armed = False
        self.crashed = False
        self.out_reason: str | None = None
        self.mode: Mode = flavour.mode(flavour.boot_mode)
        self.battery_fraction = 1.0
        self._battery_fired: set[str] = set()
        self._gps_lost = False
        self._target: Target | None = None
        self._sp_t = -math.inf  # last offboard setpoint (simulated s)
        self._sp: Target | None = None
        self._velocity_zeroed = False
        self._taking_off = False
        self._rtl_phase: str | None = None
        self._ground_s = 0.0
        self._flown = False
        self._touchdown = False
        self.speed_override_mps: float | None = None
        self.mission = MissionProtocol(self.send, self._on_new_mission, self._note)
        self.mission_seq = 0
        self.mission_state = M.MISSION_STATE_NO_MISSION
        self._wp_hold_until: float | None = None
        self.telemetry = Telemetry(self)
        self._home = geo.offset_to_global(env.origin, *self._world_ne(0.0, 0.0), 0.0)

    # -- hooks -----------------------------------------------------------------------------
    @property
    def position_ned(self) -> np.ndarray:
        return np.array((self.n, self.e, self.d))

    @property
    def velocity_ned(self) -> np.ndarray:
        return np.array((self.vn, self.ve, self.vd))

    @property
    def in_air(self) -> bool:
        return -self.d > _IN_AIR_M

    @property
    def mode_name(self) -> str:
        return self.mode.name

    @property
    def time_boot_ms(self) -> int:
        return int(self.time_boot_s * 1000)

    @property
    def out(self) -> bool:
        return self.crashed

    def fail_motor(self, reason: str) -> None:
        """A motor failure: the vehicle disarms, falls and is out of the mission."""
        self._go_out(f"motor failure: {reason}")

    def set_battery_fraction(self, fraction: float) -> None:
        """Set the remaining charge (0..1); levels above it may trigger again later."""
        self.battery_fraction = max(0.0, min(1.0, float(fraction)))
        self._battery_fired = {
            b.level for b in self.flavour.battery
            if b.level in self._battery_fired
            and self.battery_fraction <= self.params[b.threshold_param]
        }

    def set_gps_available(self, available: bool) -> None:
        """GPS lost or back (no effect when the mission is GPS-denied: there is none)."""
        if self.env.gps_denied or available != self._gps_lost:
            return
        self._gps_lost = not available
        self._log("gps", available=available)
        if not available:
            self.statustext(M.MAV_SEVERITY_CRITICAL, "GPS lost: landing")
            if self.in_air and not self.out:
                self._enter(self.flavour.mode(self.flavour.land_mode))
        else:
            self.statustext(M.MAV_SEVERITY_INFO, "GPS regained")

    def statustext(self, severity: int, text: str) -> None:
        self.send(M.MAVLink_statustext_message(severity, text[:50].encode(), 0, 0))

    def send(self, msg: M.MAVLink_message) -> None:
        """Send from the autopilot component."""
        self.send_as(AUTOPILOT_COMPONENT, msg)

    def send_as(self, component_id: int, msg: M.MAVLink_message) -> None:
        """Send ``msg`` from ``component_id`` of this system (own sequence, signed if keyed)."""
        packer = self._packers.get(component_id)
        if packer is None:
            packer = self._packers[component_id] = Packer(
                self.sysid, component_id, self.env.signing_key
            )
        self.link.send(packer.pack(msg))

    # -- state for telemetry ---------------------------------------------------------------
    @property
    def gps_present(self) -> bool:
        return not self.env.gps_denied

    @property
    def gps_available(self) -> bool:
        return not self.env.gps_denied and not self._gps_lost

    @property
    def home_alt_m(self) -> float:
        return self._home[2]

    def home_global(self) -> tuple[float, float, float]:
        return self._home

    def global_position(self) -> tuple[float, float, float]:
        wn, we = self._world_ne(self.n, self.e)
        return geo.offset_to_global(self.env.origin, wn, we, -self.d)

    def ekf_position_ok(self) -> bool:
        aligned = not self.flavour.needs_ekf_alignment or self.time_boot_s >= self.env.ekf_align_s
        return aligned and (self.gps_available or self.env.gps_denied)

    def _threshold(self, level: str) -> float:
        for b in self.flavour.battery:
            if b.level == level:
                return self.params[b.threshold_param]
        return 0.0

    def prearm_ok(self) -> bool:
        return (
            not self.out
            and self.battery_fraction > self._threshold("critical")
            and (self.gps_available or self.env.gps_denied)
        )

    @property
    def system_status(self) -> int:
        if self.out:
            return M.MAV_STATE_EMERGENCY
        if self.battery_fraction <= self._threshold("critical"):
            return M.MAV_STATE_CRITICAL
        return M.MAV_STATE_ACTIVE if self.armed else M.MAV_STATE_STANDBY

    @property
    def landed_state(self) -> int:
        if not self.in_air:
            return M.MAV_LANDED_STATE_ON_GROUND
        if self._taking_off:
            return M.MAV_LANDED_STATE_TAKEOFF
        if self.mode.behaviour == LAND or self._rtl_phase == "land":
            return M.MAV_LANDED_STATE_LANDING
        return M.MAV_LANDED_STATE_IN_AIR

    def battery_voltage_mv(self) -> int:
        return int(4 * (3500 + 700 * self.battery_fraction))

    def battery_charge_state(self) -> int:
        f = self.battery_fraction
        if f <= self._threshold("emergency") or f <= 0.0:
            return M.MAV_BATTERY_CHARGE_STATE_EMERGENCY
        if f <= self._threshold("critical"):
            return M.MAV_BATTERY_CHARGE_STATE_CRITICAL
        if f <= self._threshold("low"):
            return M.MAV_BATTERY_CHARGE_STATE_LOW
        return M.MAV_BATTERY_CHARGE_STATE_OK

    def battery_time_remaining_s(self) -> float:
        return self.battery_fraction * self.env.battery_capacity_s

    def mission_status(self) -> tuple[int, int, int]:
        return self.mission_seq, len(self.mission.items), self.mission_state

    # -- internals -------------------------------------------------------------------------
    def _world_ne(self, n: float, e: float) -> tuple[float, float]:
        cs = self.env.cell_size_m
        return self.start_cell[0] * cs + n, self.start_cell[1] * cs + e

    def _role(self, role: str) -> float:
        name, scale = self.flavour.roles[role]
        return self.params[name] * scale

    def _refresh_limits(self) -> None:
        self.limits = Limits(
            speed_xy_mps=self._role("speed_xy"),
            speed_up_mps=self._role("speed_up"),
            speed_down_mps=self._role("speed_down"),
            accel_mps2=self._role("accel"),
            yaw_rate_dps=self._role("yaw_rate"),
        )

    def _log(self, event: str, **fields: Any) -> None:
        self.env.log(event, sysid=self.sysid, **fields)

    def _note(self, text: str) -> None:
        self.statustext(M.MAV_SEVERITY_WARNING, text)
        self._log("note", text=text)

    def _go_out(self, reason: str) -> None:
        if self.crashed:
            return
        self.crashed = True
        self.out_reason = reason
        self.armed = False
        self._target = None
        self._taking_off = False
        self.statustext(M.MAV_SEVERITY_EMERGENCY, reason)
        self._log("out", reason=reason, position_ned=[self.n, self.e, self.d])

    # -- modes -----------------------------------------------------------------------------
    def _enter(self, mode: Mode) -> None:
        """Switch mode and set the behaviour's first target (checks are the caller's)."""
        self.mode = mode
        self._taking_off = False
        self._rtl_phase = None
        self._touchdown = False
        self.speed_override_mps = None
        b = mode.behaviour
        here = hold_at(self.n, self.e, self.d if self.in_air else 0.0)
        if b == HOLD:
            self._target = here
        elif b == OFFBOARD:
            self._target = self._sp if self._sp is not None else here
        elif b == TAKEOFF:
            self._begin_takeoff(self._role("takeoff_alt"))
        elif b == MISSION:
            if self.mission_state in (M.MISSION_STATE_COMPLETE, M.MISSION_STATE_NO_MISSION):
                self.mission_seq = 0
            self.mission_state = M.MISSION_STATE_ACTIVE
            self._wp_hold_until = None
            self._mission_target()
        elif b == RTL:
            self._rtl_phase = "climb"
            up = max(-self.d, self._role("rtl_alt"))
            self._target = hold_at(self.n, self.e, -up)
        elif b == LAND:
            self._land_here()
        if b != MISSION and self.mission_state == M.MISSION_STATE_ACTIVE:
            self.mission_state = M.MISSION_STATE_PAUSED
        self._log("mode", mode=mode.name)

    def _land_here(self) -> None:
        t = hold_at(self.n, self.e, 0.5)  # below ground: descends until touchdown
        t.speed_down_mps = self._role("speed_land")
        self._target = t

    def _begin_takeoff(self, alt_m: float) -> None:
        self._taking_off = True
        self._target = hold_at(self.n, self.e, -alt_m)

    def _mode_request(self, custom_mode: int, t_s: float) -> int:
        mode = self.flavour.mode_by_custom(custom_mode)
        if mode is None or self.out:
            return self.flavour.mode_denied
        if mode.behaviour == OFFBOARD:
            need = self.flavour.offboard_needs_recent_setpoint_s
            if need is not None and t_s - self._sp_t > need:
                self._note("offboard refused: no setpoint")
                return self.flavour.mode_denied
        if mode.behaviour == MISSION and not self.mission.items:
            return self.flavour.mode_denied
        if mode is not self.mode:
            self._enter(mode)
        return ACCEPTED

    # -- receive ---------------------------------------------------------------------------
    def _receive(self, frame: bytes, msg: Any) -> None:
        if self._guard is not None:
            reason = self._guard.check(frame)
            if reason is not None:
                self._refuse(reason, frame)
                return
        if msg is None:
            try:
                msg = self._parser.decode(bytearray(frame))
            except M.MAVError:
                return
        tsys = getattr(msg, "target_system", None)
        if tsys is not None and tsys not in (0, self.sysid):
            return
        tcomp = getattr(msg, "target_component", None)
        if tcomp is not None and tcomp not in (0, AUTOPILOT_COMPONENT):
            return
        handler = self._HANDLERS.get(msg.get_type())
        if handler is not None:
            self.handled += 1
            try:
                handler(self, msg, (msg.get_srcSystem(), msg.get_srcComponent()), self.env.clock())
            except (ValueError, OverflowError, TypeError) as exc:  # a malformed field
                self._log("bad_message", type=msg.get_type(), error=str(exc))

    def _refuse(self, reason: str, frame: bytes) -> None:
        self.refusals[reason] += 1
        self._log("signing_refused", reason=reason, count=self.refusals[reason], bytes=len(frame))
        now = self.env.clock()
        if now - self._last_refusal_note >= _REFUSAL_NOTE_S:
            self._last_refusal_note = now
            total = sum(self.refusals.values())
            self.statustext(M.MAV_SEVERITY_WARNING, f"signing: refused {reason} (total {total})")

    def _ack(self, command: int, result: int, src: tuple[int, int]) -> None:
        self.send(M.MAVLink_command_ack_message(command, result, 0, 0, src[0], src[1]))

    def _on_ping(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        if msg.target_system == 0:
            self.send(M.MAVLink_ping_message(msg.time_usec, msg.seq, src[0], src[1]))

    def _on_setpoint(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        target = from_local_ned(msg, (self.n, self.e, self.d), self.yaw_rad)
        if target is None:
            return
        self._sp = target
        self._sp_t = t_s
        self._velocity_zeroed = False
        if self.mode.behaviour == OFFBOARD and not self.out:
            self._taking_off = False
            self._target = target

    def _on_set_mode(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        self._ack(M.MAVLINK_MSG_ID_SET_MODE, self._mode_request(msg.custom_mode, t_s), src)

    def _on_command(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        p = [msg.param1, msg.param2, msg.param3, msg.param4]
        if msg.get_type() == "COMMAND_INT":
            p += [msg.x, msg.y, msg.z]
        else:
            p += [msg.param5, msg.param6, msg.param7]
        handler = self._COMMANDS.get(msg.command)
        result = UNSUPPORTED if handler is None else handler(self, p, src, t_s)
        self._ack(msg.command, result, src)

    def _on_mission(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        self.mission.handle(msg, src, t_s)

    def _on_mission_set_current(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        self._set_current(msg.seq)

    def _on_param_list(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        for i in range(len(self.params)):
            self._param_value(self.params.name_at(i))

    def _on_param_read(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        name = self.params.name_at(msg.param_index) if msg.param_index >= 0 else _pid(msg)
        if name is not None and name in self.params:
            self._param_value(name)

    def _on_param_set(self, msg: Any, src: tuple[int, int], t_s: float) -> None:
        name = _pid(msg)
        if name not in self.params:
            self._log("param_unknown", name=name)
            return
        self.params.set(name, self.params.from_wire(name, msg.param_value, msg.param_type))
        self._refresh_limits()
        self._param_value(name)

    def _param_value(self, name: str) -> None:
        p = self.params
        self.send(M.MAVLink_param_value_message(
            name.encode(), p.wire_value(name), p.param_type(name), len(p), p.index_of(name)
        ))

    # -- commands --------------------------------------------------------------------------
    def _cmd_arm(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        force = _int(p[1]) == _FORCE_MAGIC
        if p[0] >= 0.5:
            if self.armed:
                return ACCEPTED
            if not self.prearm_ok() and not (force and not self.out):
                self._note("Arming denied: prearm checks")
                return self.flavour.arm_denied
            self.armed = True
            self._flown = False
            self._ground_s = 0.0
            self._enter(self.mode)
            self.statustext(M.MAV_SEVERITY_INFO, "Armed")
            self._log("armed")
            return ACCEPTED
        if not self.armed:
            return ACCEPTED
        if self.in_air and not force:
            return self.flavour.arm_denied
        self._disarm("command")
        return ACCEPTED

    def _disarm(self, why: str) -> None:
        self.armed = False
        self._taking_off = False
        self.statustext(M.MAV_SEVERITY_INFO, f"Disarmed ({why})")
        self._log("disarmed", why=why)

    def _cmd_takeoff(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        f = self.flavour
        if self.out or not self.armed or self.in_air:
            return f.arm_denied if f.takeoff_mode else FAILED
        if f.takeoff_needs_mode is not None and self.mode.name != f.takeoff_needs_mode:
            return FAILED
        if f.needs_ekf_alignment and not self.ekf_position_ok():
            self._note("takeoff refused: EKF has no position")
            return FAILED
        alt = p[6]
        if not math.isfinite(alt) or (not f.takeoff_param7_amsl and alt <= 0):
            alt = self._role("takeoff_alt")
        elif f.takeoff_param7_amsl:
            alt -= self.home_alt_m
        if alt <= _IN_AIR_M:
            return DENIED
        if f.takeoff_mode is not None:
            self._enter(f.mode(f.takeoff_mode))
        self._begin_takeoff(alt)
        return ACCEPTED

    def _cmd_set_mode(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        if not _int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return UNSUPPORTED
        main = _int(p[1])
        custom = (main << 16) | (_int(p[2]) << 24) if self.flavour.sub_mode_param else main
        return self._mode_request(custom, t_s)

    def _cmd_named_mode(self, name: str, t_s: float) -> int:
        return self._mode_request(self.flavour.mode(name).custom_mode, t_s)

    def _cmd_land(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        return self._cmd_named_mode(self.flavour.land_mode, t_s)

    def _cmd_rtl(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        return self._cmd_named_mode(self.flavour.rtl_mode, t_s)

    def _cmd_mission_start(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        if not self.mission.items or self.out:
            return DENIED
        first = _int(p[0])
        if 0 < first < len(self.mission.items):
            self.mission_seq = first
        elif self.mission_state == M.MISSION_STATE_COMPLETE:
            self.mission_seq = 0
        self.mission_state = M.MISSION_STATE_NOT_STARTED
        mode = self.flavour.mode(self.flavour.mission_mode)
        self._enter(mode)
        return ACCEPTED

    def _cmd_message_interval(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        msg_id, interval_us = _int(p[0]), p[1]
        if msg_id not in self.telemetry.builders:
            return DENIED
        if interval_us == 0:
            hz = DEFAULT_RATES_HZ.get(msg_id, 0.0)
        else:
            hz = 0.0 if interval_us < 0 else 1e6 / interval_us
        self.telemetry.set_rate(msg_id, hz, t_s)
        return ACCEPTED

    def _cmd_get_interval(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        msg_id = _int(p[0])
        iv = self.telemetry.interval_s.get(msg_id)
        us = -1 if iv is None else int(iv * 1e6)
        self.send(M.MAVLink_message_interval_message(msg_id, us))
        return ACCEPTED

    def _cmd_request_message(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        build = self.telemetry.builders.get(_int(p[0]))
        msg = None if build is None else build()
        if msg is None:
            return DENIED
        self.send(msg)
        return ACCEPTED

    def _cmd_capabilities(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        self.send(self.telemetry.autopilot_version())
        return ACCEPTED

    def _cmd_change_speed(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        if p[1] > 0:
            self.speed_override_mps = p[1]
            if self._target is not None:
                self._target.speed_xy_mps = p[1]
        return ACCEPTED

    def _cmd_set_current(self, p: list[float], src: tuple[int, int], t_s: float) -> int:
        return ACCEPTED if self._set_current(_int(p[0])) else DENIED

    def _set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.mission.items):
            return False
        self.mission_seq = seq
        self._wp_hold_until = None
        if self.mode.behaviour == MISSION:
            self._mission_target()
        return True

    # -- mission execution -----------------------------------------------------------------
    def _on_new_mission(self) -> None:
        if self.mode.behaviour == MISSION:
            self._enter(self.flavour.mode(self.flavour.hold_mode))
        self.mission_seq = 0
        self.mission_state = (M.MISSION_STATE_NOT_STARTED if self.mission.items
                              else M.MISSION_STATE_NO_MISSION)

    def _item_local(self, item: Any) -> tuple[float | None, float | None, float | None]:
        """(n, e, d) an item asks for in this vehicle's frame; None keeps the current value."""
        fr = item.frame
        if fr == M.MAV_FRAME_LOCAL_NED:
            return item.x / 1e4, item.y / 1e4, item.z
        if fr in _GLOBAL_FRAMES:
            up = item.z - self.home_alt_m if fr in _AMSL_FRAMES else item.z
            if item.x == 0 and item.y == 0:
                return None, None, -up
            wn, we = geo.global_to_offset(self.env.origin, item.x / 1e7, item.y / 1e7)
            cs = self.env.cell_size_m
            return wn - self.start_cell[0] * cs, we - self.start_cell[1] * cs, -up
        return None, None, None

    def _mission_target(self) -> None:
        """Set the target for the current item; instantaneous items complete here."""
        items = self.mission.items
        while self.mission_seq < len(items):
            item = items[self.mission_seq]
            cmd = item.command
            if cmd in (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND):
                n, e, d = self._item_local(item)
                n = self.n if n is None else n
                e = self.e if e is None else e
                if cmd == M.MAV_CMD_NAV_LAND:
                    t = hold_at(n, e, 0.5)
                    t.speed_down_mps = self._role("speed_land")
                else:
                    t = hold_at(n, e, self.d if d is None else d)
                t.speed_xy_mps = self.speed_override_mps
                self._target = t
                self._taking_off = cmd == M.MAV_CMD_NAV_TAKEOFF
                return
            if cmd == M.MAV_CMD_DO_CHANGE_SPEED:
                if item.params[1] > 0:
                    self.speed_override_mps = item.params[1]
            elif cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                self._item_reached()
                self.mission_state = M.MISSION_STATE_COMPLETE
                self._enter(self.flavour.mode(self.flavour.rtl_mode))
                self.mission_state = M.MISSION_STATE_COMPLETE
                return
            else:
                self._note(f"mission item {self.mission_seq}: cmd {cmd} skipped")
            self._item_reached()
            self.mission_seq += 1
        self._mission_complete()

    def _item_reached(self) -> None:
        self.send(M.MAVLink_mission_item_reached_message(self.mission_seq))

    def _mission_complete(self) -> None:
        self.mission_seq = max(0, len(self.mission.items) - 1)
        self.mission_state = M.MISSION_STATE_COMPLETE
        self.statustext(M.MAV_SEVERITY_INFO, "Mission finished")
        end = self.flavour.mission_end_mode
        if end is not None:
            self._enter(self.flavour.mode(end))
            self.mission_state = M.MISSION_STATE_COMPLETE
        else:
            self._target = hold_at(self.n, self.e, self.d if self.in_air else 0.0)

    def _mission_progress(self, t_s: float) -> None:
        if self.mission_state != M.MISSION_STATE_ACTIVE or self._target is None:
            return
        items = self.mission.items
        if self.mission_seq >= len(items):
            return
        item = items[self.mission_seq]
        tp = self._target.pos
        if item.command == M.MAV_CMD_NAV_LAND:
            if not self._touchdown:
                return
        else:
            radius = item.params[1] if item.params[1] > 0 else self._role("acceptance_m")
            dist = math.dist((self.n, self.e, self.d), (tp[0], tp[1], tp[2]))
            if dist > max(radius, _ARRIVE_ALT_M):
                return
            if item.command == M.MAV_CMD_NAV_WAYPOINT and item.params[0] > 0:
                if self._wp_hold_until is None:
                    self._wp_hold_until = t_s + item.params[0]
                if t_s < self._wp_hold_until:
                    return
        self._wp_hold_until = None
        self._taking_off = False
        self._item_reached()
        self.mission_seq += 1
        self._mission_target()

    # -- the tick --------------------------------------------------------------------------
    def step(self, t_s: float, dt: float, blocked: np.ndarray | None) -> list[Any]:
        """Advance to simulated time ``t_s``; returns the telemetry messages due (sent by the
        caller so the fleet can count them)."""
        self.time_boot_s = t_s
        self.mission.tick(t_s)
        if dt > 0:
            self._failsafes(t_s, dt)
            self._guide(t_s)
            self._physics(dt, blocked, t_s)
        return self.telemetry.due(t_s)

    def _failsafes(self, t_s: float, dt: float) -> None:
        f = self.flavour
        if self.out:
            return
        if self.mode.behaviour == OFFBOARD and self._sp is not None:
            silent = t_s - self._sp_t
            if silent > self._role("offboard_loss_s"):
                if f.offboard_loss == "hold" and self._target is self._sp:
                    self._note("Offboard lost: switching to hold")
                    self._log("failsafe", kind="offboard_loss")
                    self._enter(f.mode(f.hold_mode))
                elif f.offboard_loss == "zero_velocity" and not self._velocity_zeroed:
                    self._velocity_zeroed = True
                    if self._target is self._sp:
                        self._target = _zero_velocity(self._target)
                        self._log("failsafe", kind="guided_velocity_timeout")
        if self.armed:
            drain = dt / self.env.battery_capacity_s
            self.battery_fraction = max(0.0, self.battery_fraction - drain)
            self._battery_failsafe()
            if self.battery_fraction <= 0.0 and self.in_air:
                self._go_out("battery depleted")
                return
            if self.in_air:
                self._flown = True
                self._ground_s = 0.0
            else:
                self._ground_s += dt
                limit = self._role("disarm_land_s" if self._flown else "disarm_preflight_s")
                if limit > 0 and self._ground_s >= limit and not self._wants_climb():
                    self._disarm("landed" if self._flown else "auto-disarm: no takeoff")

    def _wants_climb(self) -> bool:
        t = self._target
        return t is not None and t.pos[2] is not None and t.pos[2] < -_IN_AIR_M

    def _battery_failsafe(self) -> None:
        for b in self.flavour.battery:
            if b.level in self._battery_fired:
                continue
            if self.battery_fraction > self.params[b.threshold_param]:
                continue
            self._battery_fired.add(b.level)
            action = b.action
            if b.action_param is not None:
                code = int(self.params[b.action_param])
                action = b.action_codes[code] if 0 <= code < len(b.action_codes) else "warn"
            pct = int(round(self.battery_fraction * 100))
            self.statustext(M.MAV_SEVERITY_CRITICAL, f"Battery {b.level} {pct}%: {action}")
            self._log("battery", level=b.level, action=action, fraction=self.battery_fraction)
            if self.in_air:
                if action == "rtl" and self.mode.behaviour not in (RTL, LAND):
                    self._enter(self.flavour.mode(self.flavour.rtl_mode))
                elif action == "land" and self.mode.behaviour != LAND:
                    self._enter(self.flavour.mode(self.flavour.land_mode))

    def _guide(self, t_s: float) -> None:
        """Phase changes of the current behaviour: takeoff done, RTL legs, mission items."""
        t = self._target
        if t is None or self.out:
            return
        b = self.mode.behaviour
        if self._taking_off and b != MISSION and t.pos[2] is not None:
            if abs(self.d - t.pos[2]) < _ARRIVE_ALT_M:
                self._taking_off = False
                if b == TAKEOFF:
                    self._enter(self.flavour.mode(self.flavour.hold_mode))
                    self._target = t  # hold at the takeoff altitude, not where it is now
        elif b == RTL:
            if self._rtl_phase == "climb" and abs(self.d - t.pos[2]) < _ARRIVE_ALT_M:
                self._rtl_phase = "return"
                self._target = hold_at(0.0, 0.0, t.pos[2])
            elif self._rtl_phase == "return" and math.hypot(self.n, self.e) < 0.5:
                self._rtl_phase = "land"
                self._land_here()
        elif b == MISSION:
            self._mission_progress(t_s)

    def _physics(self, dt: float, blocked: np.ndarray | None, t_s: float) -> None:
        lim = self.limits
        if not self.armed:
            if self.in_air or self.vd < 0:  # no thrust: fall
                self.vd += kinematics.GRAVITY_MPS2 * dt
                self.vn *= 0.98
                self.ve *= 0.98
                self._integrate(dt, blocked, t_s)
            else:
                self.vn = self.ve = self.vd = 0.0
            return
        t = self._target
        if t is None:
            return
        want = kinematics.desired_velocity((self.n, self.e, self.d), t, lim)
        if not self.in_air and want[2] >= 0:
            self.vn = self.ve = self.vd = 0.0
            self.d = 0.0
            self._touchdown = True
            return
        self._touchdown = False
        v0n, v0e = self.vn, self.ve
        self.vn, self.ve, self.vd = kinematics.track((self.vn, self.ve, self.vd), want, lim, dt)
        self.yaw_rad, self.yaw_rate_rps = kinematics.turn(self.yaw_rad, t, lim, dt)
        an, ae = (self.vn - v0n) / dt, (self.ve - v0e) / dt
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        g = kinematics.GRAVITY_MPS2
        self.pitch_rad = -math.atan2(an * c + ae * s, g)
        self.roll_rad = math.atan2(-an * s + ae * c, g)
        self._integrate(dt, blocked, t_s)

    def _integrate(self, dt: float, blocked: np.ndarray | None, t_s: float) -> None:
        cs = self.env.cell_size_m
        travel = math.hypot(self.vn, self.ve) * dt
        steps = max(1, math.ceil(travel / (0.25 * cs))) if blocked is not None else 1
        h = dt / steps
        for _ in range(steps):
            self.n += self.vn * h
            self.e += self.ve * h
            self.d += self.vd * h
            if blocked is not None and not self.crashed:
                r, c = ned_to_cell(self.n, self.e, cs, origin=self.start_cell)
                if not (0 <= r < blocked.shape[0] and 0 <= c < blocked.shape[1]) or blocked[r, c]:
                    self._go_out(f"crash: wall at cell ({r}, {c})")
        if self.d >= 0.0:
            if self.vd > _FALL_CRASH_MPS and not self.armed:
                self._go_out(f"crash: hit the ground at {self.vd:.1f} m/s")
            self.d = 0.0
            self.vd = min(self.vd, 0.0)
            if not self.armed:
                self.vn = self.ve = self.vd = 0.0

    _HANDLERS: dict[str, Callable[..., None]] = {}
    _COMMANDS: dict[int, Callable[..., int]] = {}


def _int(x: float) -> int:
    """A command parameter as an integer; NaN and infinities (unset) are 0."""
    return int(x) if math.isfinite(x) else 0


def _pid(msg: Any) -> str:
    pid = msg.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", "replace")
    return pid.rstrip("\x00")


def _zero_velocity(t: Target) -> Target:
    """ArduPilot's guided timeout: velocity (and feed-forward) to zero, position axes kept."""
    return Target(pos=list(t.pos), vel=[0.0, 0.0, 0.0], yaw_rad=t.yaw_rad, yaw_rate_rps=None,
                  speed_xy_mps=t.speed_xy_mps)


Vehicle._HANDLERS = {
    "PING": Vehicle._on_ping,
    "SET_POSITION_TARGET_LOCAL_NED": Vehicle._on_setpoint,
    "SET_MODE": Vehicle._on_set_mode,
    "COMMAND_LONG": Vehicle._on_command,
    "COMMAND_INT": Vehicle._on_command,
    "PARAM_REQUEST_LIST": Vehicle._on_param_list,
    "PARAM_REQUEST_READ": Vehicle._on_param_read,
    "PARAM_SET": Vehicle._on_param_set,
    "MISSION_SET_CURRENT": Vehicle._on_mission_set_current,
    **{k: Vehicle._on_mission for k in (
        "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_REQUEST_LIST",
        "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL",
    )},
}
Vehicle._COMMANDS = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: Vehicle._cmd_arm,
    M.MAV_CMD_NAV_TAKEOFF: Vehicle._cmd_takeoff,
    M.MAV_CMD_DO_SET_MODE: Vehicle._cmd_set_mode,
    M.MAV_CMD_NAV_LAND: Vehicle._cmd_land,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: Vehicle._cmd_rtl,
    M.MAV_CMD_MISSION_START: Vehicle._cmd_mission_start,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: Vehicle._cmd_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: Vehicle._cmd_get_interval,
    M.MAV_CMD_REQUEST_MESSAGE: Vehicle._cmd_request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: Vehicle._cmd_capabilities,
    M.MAV_CMD_DO_CHANGE_SPEED: Vehicle._cmd_change_speed,
    M.MAV_CMD_DO_SET_MISSION_CURRENT: Vehicle._cmd_set_current,
}
