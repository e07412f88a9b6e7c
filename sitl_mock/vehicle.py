"""One mock vehicle: the autopilot state machine a MAVLink client talks to.

It answers commands, modes, parameters and missions like PX4 or ArduPilot (``flavours``), flies
a point mass (``kinematics``) in its own local NED frame (origin at its start cell centre), and
applies the failsafes a controller relies on: offboard loss, battery, EKF alignment, auto-disarm,
walls. Everything here runs on simulated time given by the fleet's tick.

``Vehicle`` holds the state and the mode machine; the behaviour acting on that state lives in
one module per job: ``commands`` (incoming messages and commands), ``mission_exec`` (flying the
uploaded mission), ``failsafes`` (checked every tick) and ``motion`` (moving and crashing).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import commands, failsafes, geo, mission_exec, motion
from sitl_mock.commands import ACCEPTED, AUTOPILOT_COMPONENT
from sitl_mock.flavours import HOLD, LAND, MISSION, OFFBOARD, RTL, TAKEOFF, Flavour, Mode
from sitl_mock.guidance import GroundTimer, Guidance, OffboardSetpoint
from sitl_mock.kinematics import Limits, hold_at
from sitl_mock.link import Packer, VehicleLink
from sitl_mock.missions import MissionProtocol
from sitl_mock.params import ParamStore
from sitl_mock.streams import GPS_GLOBAL_ORIGIN, HOME_POSITION, StreamTable
from sitl_mock.telemetry import Telemetry
from swarmctl.wire.grid import Cell

_MIN_LIMIT, _MAX_LIMIT = 0.01, 1000.0  # kinematic limits the model accepts (SI units)
#: simulated seconds a rebooting vehicle is silent (the mock's choice: a SITL process restart)
REBOOT_S = 2.0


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
    heartbeat_hz: float
    links: int
    signing_key: bytes | None
    clock: Callable[[], float]
    log: Callable[..., None]  # fleet.log(event, **fields): JSON lines


class Vehicle:
    """A PX4- or ArduPilot-like multicopter on a MAVLink link (see module doc).

    Hook attributes for perception and faults: ``sysid``, ``start_cell``, ``position_ned``,
    ``velocity_ned``, ``armed``, ``crashed`` (out of the mission: wall, ground impact or motor
    failure; ``out_reason`` says which), ``in_air``, ``time_boot_s``, ``mode_name``, ``link``.
    The behaviour modules (``commands``, ``failsafes``, ``mission_exec``, ``motion``) change
    the vehicle only through its public methods and its typed state records: ``guide``
    (what it flies), ``setpoint`` (the last offboard setpoint), ``ground`` (auto-disarm timer).
    """

    def __init__(
        self,
        sysid: int,
        start_cell: Cell,
        flavour: Flavour,
        env: VehicleEnv,
        send_raw: Callable[[int, bytes], None],
    ) -> None:
        self.sysid = sysid
        self.start_cell = start_cell
        self.flavour = flavour
        self.env = env
        self.link = VehicleLink(send_raw, env.clock)
        self.link.channels = env.links
        #: checks, decodes, routes and dispatches what arrives (``commands``)
        self.inbox = commands.Inbox(self, env.signing_key)
        self.link.receiver = self.inbox.receive
        #: stream rates per link (channel), as the autopilot keeps them (``streams``)
        self.streams = [
            StreamTable(flavour.streams, ch, env.heartbeat_hz) for ch in range(env.links)
        ]
        #: the link the message being handled came in on (replies go back on it)
        self.reply_channel = 0
        self._requested: list[tuple[int, int]] = []  # (link, msg id) asked for once
        self._text_id = 0  # id of the last chunked STATUSTEXT
        self._boot_t0 = 0.0  # fleet time of the last boot (time_boot_ms counts from it)
        self._booting_until = -math.inf
        self._packers: dict[int, Packer] = {}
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
        self.refresh_limits()

        self.n = self.e = self.d = 0.0
        self.vn = self.ve = self.vd = 0.0
        self.yaw_rad = self.yaw_rate_rps = self.roll_rad = self.pitch_rad = 0.0
        self.time_boot_s = 0.0
        self.armed = False
        self.crashed = False
        self.out_reason: str | None = None
        self.mode: Mode = flavour.mode(flavour.boot_mode)
        self.battery_fraction = 1.0
        #: battery levels whose action has run (each acts once until the charge rises again)
        self.battery_levels_fired: set[str] = set()
        self._gps_lost = False
        self.guide = Guidance()
        self.setpoint = OffboardSetpoint()
        self.ground = GroundTimer()
        self.speed_override_mps: float | None = None
        self.mission = MissionProtocol(
            self.reply, lambda: mission_exec.on_new_mission(self), self.note
        )
        self.mission_seq = 0
        self.mission_state = M.MISSION_STATE_NO_MISSION
        self.telemetry = Telemetry(self)
        self._home = geo.offset_to_global(env.origin, *self._world_ne(0.0, 0.0), 0.0)
        self._home_announced = False

    # -- hooks -----------------------------------------------------------------------------
    @property
    def position_ned(self) -> np.ndarray:
        return np.array((self.n, self.e, self.d))

    @property
    def velocity_ned(self) -> np.ndarray:
        return np.array((self.vn, self.ve, self.vd))

    @property
    def in_air(self) -> bool:
        return -self.d > motion.IN_AIR_M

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
        self.go_out(f"motor failure: {reason}")

    def set_battery_fraction(self, fraction: float) -> None:
        """Set the remaining charge (0..1); levels above it may trigger again later."""
        self.battery_fraction = max(0.0, min(1.0, float(fraction)))
        self.battery_levels_fired = {
            b.level
            for b in self.flavour.battery
            if b.level in self.battery_levels_fired
            and self.battery_fraction <= self.params[b.threshold_param]
        }

    def set_gps_available(self, available: bool) -> None:
        """GPS lost or back (no effect when the mission is GPS-denied: there is none)."""
        if self.env.gps_denied or available != self._gps_lost:
            return
        self._gps_lost = not available
        self.log_event("gps", available=available)
        if not available:
            self.statustext(M.MAV_SEVERITY_CRITICAL, "GPS lost: landing")
            if self.in_air and not self.out:
                self.enter_mode(self.flavour.mode(self.flavour.land_mode))
        else:
            self.statustext(M.MAV_SEVERITY_INFO, "GPS regained")

    def statustext(self, severity: int, text: str) -> None:
        """STATUSTEXT on every link; over 50 characters in chunks of one id (MAVLink 2's
        ``id``/``chunk_seq``, as both autopilots send long texts)."""
        data = text.encode()
        if len(data) <= 50:
            self.send(M.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._text_id = self._text_id % 0xFFFF + 1
        for seq, start in enumerate(range(0, len(data), 50)):
            chunk = data[start : start + 50]
            self.send(M.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    def send(self, msg: M.MAVLink_message, channel: int | None = None) -> None:
        """Send from the autopilot component on ``channel`` (None: every link, like events)."""
        self.send_as(AUTOPILOT_COMPONENT, msg, channel)

    def reply(self, msg: M.MAVLink_message) -> None:
        """Answer on the link the request came in on (COMMAND_ACK, mission protocol, ...)."""
        self.send_as(AUTOPILOT_COMPONENT, msg, self.reply_channel)

    def send_as(
        self, component_id: int, msg: M.MAVLink_message, channel: int | None = None
    ) -> None:
        """Send ``msg`` from ``component_id`` of this system (own sequence, signed if keyed)
        on ``channel``, or on every link (the autopilot routes its companion's messages to all
        its links: ArduPilot ``MAVLink_routing.cpp``, PX4 ``Mavlink::forward_message``)."""
        packer = self._packers.get(component_id)
        if packer is None:
            packer = self._packers[component_id] = Packer(
                self.sysid, component_id, self.env.signing_key
            )
        self.link.send(packer.pack(msg), channel)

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
        if self.guide.taking_off:
            return M.MAV_LANDED_STATE_TAKEOFF
        if self.mode.behaviour == LAND or self.guide.rtl_phase == "land":
            return M.MAV_LANDED_STATE_LANDING
        return M.MAV_LANDED_STATE_IN_AIR

    def battery_remaining_pct(self) -> int:
        """Remaining charge in percent; -1 (unknown) until the battery monitor has started."""
        if self.time_boot_s < self.flavour.battery_unknown_s:
            return -1
        return int(round(self.battery_fraction * 100))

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

    # -- for the behaviour modules -------------------------------------------------------
    def _world_ne(self, n: float, e: float) -> tuple[float, float]:
        cs = self.env.cell_size_m
        return self.start_cell[0] * cs + n, self.start_cell[1] * cs + e

    def role(self, role: str) -> float:
        """The parameter playing ``role`` in this flavour, in SI units (``Flavour.roles``)."""
        name, scale = self.flavour.roles[role]
        return self.params[name] * scale

    @property
    def refusals(self) -> Counter[str]:
        """Incoming frames refused by the signing check, by reason."""
        return self.inbox.refusals

    def set_param(self, name: str, value: float) -> None:
        """Store a parameter (PARAM_SET) and apply what depends on it."""
        self.params.set(name, value)
        self.refresh_limits()

    def request_once(self, channel: int, msg_id: int) -> None:
        """Send message ``msg_id`` once on ``channel`` at the next tick (ArduPilot's queued
        REQUEST_MESSAGE, answered after the COMMAND_ACK)."""
        self._requested.append((channel, msg_id))

    def refresh_limits(self) -> None:
        # The autopilots store any value a PARAM_SET sends (range metadata is advisory); the
        # point-mass model needs positive finite limits, so it clamps them (a mock limit).
        def limit(role: str) -> float:
            return min(max(self.role(role), _MIN_LIMIT), _MAX_LIMIT)

        self.limits = Limits(
            speed_xy_mps=limit("speed_xy"),
            speed_up_mps=limit("speed_up"),
            speed_down_mps=limit("speed_down"),
            accel_mps2=limit("accel"),
            yaw_rate_dps=limit("yaw_rate"),
        )

    def log_event(self, event: str, **fields: object) -> None:
        """One line in the mock's log, with this vehicle's sysid."""
        self.env.log(event, sysid=self.sysid, **fields)

    def note(self, text: str) -> None:
        """A warning the operator should see: STATUSTEXT on every link, and the log."""
        self.statustext(M.MAV_SEVERITY_WARNING, text)
        self.log_event("note", text=text)

    def go_out(self, reason: str) -> None:
        """Out of the mission for good (crash, motor failure, empty battery): disarmed."""
        if self.crashed:
            return
        self.crashed = True
        self.out_reason = reason
        self.armed = False
        self.guide.target = None
        self.guide.taking_off = False
        self.statustext(M.MAV_SEVERITY_EMERGENCY, reason)
        self.log_event("out", reason=reason, position_ned=[self.n, self.e, self.d])

    # -- modes -----------------------------------------------------------------------------
    def enter_mode(self, mode: Mode) -> None:
        """Switch mode and set the behaviour's first target (checks are the caller's)."""
        self.mode = mode
        self.guide.reset_phase()
        self.speed_override_mps = None
        b = mode.behaviour
        here = hold_at(self.n, self.e, self.d if self.in_air else 0.0)
        if b == HOLD:
            self.guide.target = here
        elif b == OFFBOARD:
            self.guide.target = self.setpoint.target if self.setpoint.target is not None else here
        elif b == TAKEOFF:
            self.begin_takeoff(self.role("takeoff_alt"))
        elif b == MISSION:
            if self.mission_state in (M.MISSION_STATE_COMPLETE, M.MISSION_STATE_NO_MISSION):
                self.mission_seq = 0
            self.mission_state = M.MISSION_STATE_ACTIVE
            self.guide.wp_hold_until = None
            mission_exec.mission_target(self)
        elif b == RTL:
            self.guide.rtl_phase = "climb"
            up = max(-self.d, self.role("rtl_alt"))
            self.guide.target = hold_at(self.n, self.e, -up)
        elif b == LAND:
            self.land_here()
        if b != MISSION and self.mission_state == M.MISSION_STATE_ACTIVE:
            self.mission_state = M.MISSION_STATE_PAUSED
        self.log_event("mode", mode=mode.name)

    def land_here(self) -> None:
        """Descend where it is at the flavour's landing speed until touchdown."""
        t = hold_at(self.n, self.e, 0.5)  # below ground: descends until touchdown
        t.speed_down_mps = self.role("speed_land")
        self.guide.target = t

    def begin_takeoff(self, alt_m: float) -> None:
        """Climb where it is to ``alt_m`` above its start (the takeoff phase)."""
        self.guide.taking_off = True
        self.guide.target = hold_at(self.n, self.e, -alt_m)

    def request_mode(self, custom_mode: int, t_s: float) -> int:
        """A client's mode change (SET_MODE, DO_SET_MODE, LAND, RTL): the MAV_RESULT."""
        mode = self.flavour.mode_by_custom(custom_mode)
        if mode is None or self.out:
            return self.flavour.mode_denied
        if mode.behaviour == OFFBOARD:
            need = self.flavour.offboard_needs_recent_setpoint_s
            if need is not None and self.setpoint.silent_s(t_s) > need:
                self.note("offboard refused: no setpoint")
                return self.flavour.mode_denied
        if mode.behaviour == MISSION and not self.mission.items:
            return self.flavour.mode_denied
        if mode is not self.mode:
            self.enter_mode(mode)
        return ACCEPTED

    @property
    def rebooting(self) -> bool:
        return self.env.clock() < self._booting_until

    def reboot(self, t_s: float) -> None:
        """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: silent for ``REBOOT_S``, then a fresh boot: the
        clock (time_boot_ms) from 0, boot mode, every link's stream rates back to their
        defaults (ArduPilot: 0 Hz until asked again), the EKF aligning again, home announced
        again; parameters and the stored mission are kept, as in the autopilots' storage."""
        self.log_event("reboot")
        self._booting_until = t_s + REBOOT_S
        self._boot_t0 = self._booting_until
        self.time_boot_s = 0.0
        self.armed = False  # a forced reboot in the air drops the vehicle
        self.guide.taking_off = False
        self.mode = self.flavour.mode(self.flavour.boot_mode)
        self.guide.target = None
        self.setpoint.clear()
        self._home_announced = False
        self.inbox.forget_routes()
        self._requested.clear()
        for table in self.streams:
            table.reset(self._booting_until)

    def arm(self) -> None:
        """Arm (the caller has checked prearm): the current mode starts over."""
        self.armed = True
        self.ground.reset()
        self.enter_mode(self.mode)
        self.statustext(M.MAV_SEVERITY_INFO, "Armed")
        self.log_event("armed")

    def disarm(self, why: str) -> None:
        self.armed = False
        self.guide.taking_off = False
        text = self.flavour.landed_disarm_text if why == "landed" else f"Disarmed ({why})"
        self.statustext(M.MAV_SEVERITY_INFO, text)
        self.log_event("disarmed", why=why)

    # -- the tick --------------------------------------------------------------------------
    def step(
        self, t_s: float, dt: float, blocked: np.ndarray | None
    ) -> list[tuple[int | None, M.MAVLink_message]]:
        """Advance to simulated time ``t_s``; returns the telemetry due as (link, message)
        pairs, link None = every link (sent by the caller so the fleet can count them)."""
        if t_s < self._booting_until:  # rebooting: silent, deaf, on the ground
            return []
        self.time_boot_s = t_s - self._boot_t0
        self.mission.tick(t_s)
        if dt > 0:
            failsafes.apply(self, t_s, dt)
            self._guide(t_s)
            motion.advance(self, dt, blocked, t_s)
        out: list[tuple[int | None, M.MAVLink_message]] = []
        if self.flavour.announces_home and not self._home_announced and self.ekf_position_ok():
            # ArduPilot sends HOME_POSITION and GPS_GLOBAL_ORIGIN to every link when the EKF
            # origin and home are set (AP_AHRS / Copter::set_home -> gcs().send_message).
            self._home_announced = True
            for msg_id in (HOME_POSITION, GPS_GLOBAL_ORIGIN):
                home = self.telemetry.build(msg_id)
                if home is not None:
                    out.append((None, home))
        built: dict[int, M.MAVLink_message | None] = {}
        for ch, msg_id in self._requested:
            msg = self.telemetry.build(msg_id)
            if msg is not None:
                out.append((ch, msg))
        self._requested.clear()
        for ch, table in enumerate(self.streams):
            for msg_id in table.due(t_s):
                if msg_id not in built:
                    built[msg_id] = self.telemetry.build(msg_id)
                msg = built[msg_id]
                if msg is not None:
                    out.append((ch, msg))
        return out

    def _guide(self, t_s: float) -> None:
        """Phase changes of the current behaviour: takeoff done, RTL legs, mission items."""
        t = self.guide.target
        if t is None or self.out:
            return
        b = self.mode.behaviour
        if self.guide.taking_off and b != MISSION and t.pos[2] is not None:
            if abs(self.d - t.pos[2]) < motion.ARRIVE_ALT_M:
                self.guide.taking_off = False
                if b == TAKEOFF:
                    self.enter_mode(self.flavour.mode(self.flavour.hold_mode))
                    self.guide.target = t  # hold at the takeoff altitude, not where it is now
        elif b == RTL:
            if self.guide.rtl_phase == "climb" and abs(self.d - t.pos[2]) < motion.ARRIVE_ALT_M:
                self.guide.rtl_phase = "return"
                self.guide.target = hold_at(0.0, 0.0, t.pos[2])
            elif self.guide.rtl_phase == "return" and math.hypot(self.n, self.e) < 0.5:
                self.guide.rtl_phase = "land"
                self.land_here()
        elif b == MISSION:
            mission_exec.progress(self, t_s)
