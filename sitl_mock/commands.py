"""What a mock vehicle does with each incoming message: the signing check, the target filter
and routing (``Inbox``), message handlers and the COMMAND_LONG/COMMAND_INT commands, each
answered with a COMMAND_ACK.

Handlers change the vehicle through its public methods (``Vehicle.request_mode``,
``Vehicle.arm``, ...) and its state records (``guide``, ``setpoint``); the mission protocol goes
to ``MissionProtocol``. A field a handler cannot use (non-finite, out of its C type's range)
refuses the command: COMMAND_ACK FAILED, never an exception out of the handler.
"""

from __future__ import annotations

import math
import struct
from collections import Counter
from collections.abc import Callable
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import mission_exec
from sitl_mock.flavours import OFFBOARD
from sitl_mock.kinematics import hold_at
from sitl_mock.motion import IN_AIR_M
from sitl_mock.setpoints import from_local_ned
from swarmctl.wire.signing import SigningGuard

if TYPE_CHECKING:
    from sitl_mock.vehicle import Vehicle

ACCEPTED = M.MAV_RESULT_ACCEPTED
DENIED = M.MAV_RESULT_DENIED
FAILED = M.MAV_RESULT_FAILED
UNSUPPORTED = M.MAV_RESULT_UNSUPPORTED
TEMP_REJECTED = M.MAV_RESULT_TEMPORARILY_REJECTED
AUTOPILOT_COMPONENT = 1
_REFUSAL_NOTE_S = 0.5
_FORCE_MAGIC = 21196
_ACK_SENT = -1  # a command handler that acknowledged on its own
#: what a field outside its C type (a MESSAGE_INTERVAL id over 16 bits, ...) raises on packing
_MALFORMED = (ValueError, OverflowError, TypeError, struct.error)

Src = tuple[int, int]
CommandLike = M.MAVLink_command_long_message | M.MAVLink_command_int_message


class Inbox:
    """Everything a vehicle receives passes here: the signing guard, decoding, routing to its
    other links, the target filter, then the handler of the message type."""

    def __init__(self, vehicle: Vehicle, signing_key: bytes | None) -> None:
        self._v = vehicle
        self._guard = SigningGuard(signing_key) if signing_key is not None else None
        self._parser = M.MAVLink(None)
        self._routes: dict[int, set[int]] = {}  # system id -> links it was seen on
        self._last_refusal_note = -math.inf
        #: incoming frames refused by the signing guard, by reason
        self.refusals: Counter[str] = Counter()

    def forget_routes(self) -> None:
        """A reboot: the routing table starts empty, as in the autopilot's RAM."""
        self._routes.clear()

    def receive(self, frame: bytes, msg: M.MAVLink_message | None, channel: int = 0) -> None:
        """Check, decode, route and dispatch one frame that arrived on link ``channel``."""
        v = self._v
        if self._guard is not None:
            reason = self._guard.check(frame)
            if reason is not None:
                self._refuse(reason, frame)
                return
        if v.rebooting:
            return
        if msg is None:
            try:
                msg = self._parser.decode(bytearray(frame))
            except M.MAVError:
                return
        tsys = getattr(msg, "target_system", None)
        tcomp = getattr(msg, "target_component", None)
        if v.link.channels > 1:
            self._forward(frame, msg, channel, tsys, tcomp)
        if tsys is not None and tsys not in (0, v.sysid):
            return
        if tcomp is not None and tcomp not in (0, AUTOPILOT_COMPONENT):
            return
        v.reply_channel = channel
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        try:
            handled = dispatch(v, msg, src, v.env.clock())
        except _MALFORMED as exc:  # a field no handler check foresaw: logged, not raised
            v.log_event("bad_message", type=msg.get_type(), error=str(exc))
            handled = True
        if handled:
            v.handled += 1

    def _forward(
        self,
        frame: bytes,
        msg: M.MAVLink_message,
        channel: int,
        tsys: int | None,
        tcomp: int | None,
    ) -> None:
        """Pass a frame on to the vehicle's other links, as both autopilots route MAVLink
        (ArduPilot ``libraries/GCS_MAVLink/MAVLink_routing.cpp`` ``check_and_forward``; PX4
        ``Mavlink::forward_message`` on links started with ``-f``, as PX4 SITL starts them):
        broadcasts to every other link, a targeted message only to links its target system
        was seen on, and nothing that is for this autopilot alone."""
        v = self._v
        self._routes.setdefault(msg.get_srcSystem(), set()).add(channel)
        if tsys == v.sysid and tcomp == AUTOPILOT_COMPONENT:
            return
        if not tsys:
            targets = set(range(v.link.channels))
        else:
            targets = self._routes.get(tsys, set())
        for ch in targets:
            if ch != channel:
                v.link.send(frame, ch)

    def _refuse(self, reason: str, frame: bytes) -> None:
        v = self._v
        self.refusals[reason] += 1
        v.log_event("signing_refused", reason=reason, count=self.refusals[reason], bytes=len(frame))
        now = v.env.clock()
        if now - self._last_refusal_note >= _REFUSAL_NOTE_S:
            self._last_refusal_note = now
            total = sum(self.refusals.values())
            v.statustext(M.MAV_SEVERITY_WARNING, f"signing: refused {reason} (total {total})")


def dispatch(v: Vehicle, msg: M.MAVLink_message, src: Src, t_s: float) -> bool:
    """Run the handler of ``msg``'s type; False when the vehicle has none (ignored)."""
    match msg:
        case M.MAVLink_ping_message():
            _on_ping(v, msg, src)
        case M.MAVLink_set_position_target_local_ned_message():
            _on_setpoint(v, msg, t_s)
        case M.MAVLink_set_mode_message():
            _ack(v, M.MAVLINK_MSG_ID_SET_MODE, v.request_mode(msg.custom_mode, t_s), src)
        case M.MAVLink_command_long_message() | M.MAVLink_command_int_message():
            _on_command(v, msg, src, t_s)
        case M.MAVLink_param_request_list_message():
            for i in range(len(v.params)):
                _param_value(v, v.params.name_at(i), v.reply_channel)
        case M.MAVLink_param_request_read_message():
            _on_param_read(v, msg)
        case M.MAVLink_param_set_message():
            _on_param_set(v, msg)
        case M.MAVLink_request_data_stream_message():
            v.streams[v.reply_channel].request_data_stream(
                msg.req_stream_id, msg.req_message_rate, msg.start_stop, t_s
            )
        case M.MAVLink_mission_set_current_message():
            mission_exec.set_current(v, msg.seq)
        case (
            M.MAVLink_mission_count_message()
            | M.MAVLink_mission_item_int_message()
            | M.MAVLink_mission_item_message()
            | M.MAVLink_mission_request_list_message()
            | M.MAVLink_mission_request_int_message()
            | M.MAVLink_mission_request_message()
            | M.MAVLink_mission_clear_all_message()
        ):
            v.mission.handle(msg, src, t_s)
        case _:
            return False
    return True


def _ack(v: Vehicle, command: int, result: int, src: Src) -> None:
    v.reply(M.MAVLink_command_ack_message(command, result, 0, 0, src[0], src[1]))


def _on_ping(v: Vehicle, msg: M.MAVLink_ping_message, src: Src) -> None:
    if msg.target_system == 0:
        v.reply(M.MAVLink_ping_message(msg.time_usec, msg.seq, src[0], src[1]))


def _on_setpoint(
    v: Vehicle, msg: M.MAVLink_set_position_target_local_ned_message, t_s: float
) -> None:
    target = from_local_ned(msg, (v.n, v.e, v.d), v.yaw_rad)
    if target is None:
        return
    v.setpoint.take(target, t_s)
    if v.mode.behaviour == OFFBOARD and not v.out:
        v.guide.taking_off = False
        v.guide.target = target


def _on_command(v: Vehicle, msg: CommandLike, src: Src, t_s: float) -> None:
    """Every COMMAND_LONG/COMMAND_INT gets one COMMAND_ACK: UNSUPPORTED without a handler,
    FAILED when a field cannot be used (both autopilots answer FAILED for a command they
    cannot carry out: ArduPilot ``GCS_MAVLINK::handle_command_long_packet`` results, PX4
    ``VEHICLE_CMD_RESULT_FAILED``)."""
    p = [msg.param1, msg.param2, msg.param3, msg.param4]
    if isinstance(msg, M.MAVLink_command_int_message):
        p += [float(msg.x), float(msg.y), msg.z]
    else:
        p += [msg.param5, msg.param6, msg.param7]
    handler = COMMANDS.get(msg.command)
    if handler is None:
        result = UNSUPPORTED
    else:
        try:
            result = handler(v, p, src, t_s)
        except _MALFORMED as exc:
            v.log_event("bad_command", command=msg.command, error=str(exc))
            result = FAILED
    if result != _ACK_SENT:
        _ack(v, msg.command, result, src)


def _on_param_read(v: Vehicle, msg: M.MAVLink_param_request_read_message) -> None:
    name = v.params.name_at(msg.param_index) if msg.param_index >= 0 else _pid(msg)
    if name is not None and name in v.params:
        _param_value(v, name, v.reply_channel)


def _on_param_set(v: Vehicle, msg: M.MAVLink_param_set_message) -> None:
    """Store a known parameter with a finite value and echo it on every link (both
    autopilots); unknown names, NaN/infinite values and (PX4) a mismatched type get no
    PARAM_VALUE (ArduPilot ``GCS_MAVLINK::handle_param_set`` ignores an unknown name and a
    NaN/inf value; PX4 ``MavlinkParametersManager::handle_message`` an unknown name and a type
    mismatch; the mock also refuses NaN/inf on PX4, where a float would store it)."""
    name = _pid(msg)
    if name not in v.params:
        v.log_event("param_unknown", name=name)
        return
    value = v.params.from_wire(name, msg.param_value, msg.param_type)
    if value is None:
        v.log_event("param_refused", name=name, param_type=msg.param_type)
        return
    if not math.isfinite(value):
        v.log_event("param_refused", name=name, value=str(value))
        return
    v.set_param(name, value)
    _param_value(v, name, None)  # a changed value goes to every link (both autopilots)


def _param_value(v: Vehicle, name: str, channel: int | None) -> None:
    p = v.params
    v.send(
        M.MAVLink_param_value_message(
            name.encode(), p.wire_value(name), p.param_type(name), len(p), p.index_of(name)
        ),
        channel,
    )


def _arm_action(v: Vehicle, param1: float) -> bool | None:
    """True: arm, False: disarm, None: neither (NaN, infinite, another number)."""
    if not math.isfinite(param1):
        return None
    if v.flavour.arm_param_rounded:  # C lroundf: halves away from zero
        param1 = math.copysign(math.floor(abs(param1) + 0.5), param1)
    return True if param1 == 1 else False if param1 == 0 else None


def _cmd_arm(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    action = _arm_action(v, p[0])
    if action is None:
        return v.flavour.arm_param_refused
    force = _int(p[1]) == _FORCE_MAGIC
    if action:
        if v.armed:
            return ACCEPTED
        if not v.prearm_ok() and not (force and not v.out):
            v.note("Arming denied: prearm checks")
            return v.flavour.arm_denied
        v.arm()
        return ACCEPTED
    if not v.armed:
        return ACCEPTED
    if v.in_air and not force:
        return v.flavour.arm_denied
    v.disarm("command")
    return ACCEPTED


def _cmd_takeoff(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    f = v.flavour
    if v.out or not v.armed or v.in_air:
        return f.arm_denied if f.takeoff_mode else FAILED
    if f.takeoff_needs_mode is not None and v.mode.name != f.takeoff_needs_mode:
        return FAILED
    if f.needs_ekf_alignment and not v.ekf_position_ok():
        v.note("takeoff refused: EKF has no position")
        return FAILED
    alt = p[6]
    if not math.isfinite(alt) or (not f.takeoff_param7_amsl and alt <= 0):
        alt = v.role("takeoff_alt")  # PX4: MIS_TAKEOFF_ALT; ArduPilot: PILOT_TKOFF_ALT
    elif f.takeoff_param7_amsl:
        alt -= v.home_alt_m  # PX4 takes param7 as AMSL
    if f.takeoff_mode is not None:
        v.enter_mode(f.mode(f.takeoff_mode))
        if alt <= IN_AIR_M:
            # measured on PX4 SITL: an AMSL altitude below home is accepted, the vehicle
            # switches to TAKEOFF and stays on the ground (issue 12)
            v.guide.taking_off = False
            v.guide.target = hold_at(v.n, v.e, 0.0)
            return ACCEPTED
    elif alt <= IN_AIR_M:
        return DENIED
    v.begin_takeoff(alt)
    return ACCEPTED


def _cmd_set_mode(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    if not _int(p[0]) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return UNSUPPORTED
    main = _int(p[1])
    custom = (main << 16) | (_int(p[2]) << 24) if v.flavour.sub_mode_param else main
    return v.request_mode(custom, t_s)


def _cmd_named_mode(v: Vehicle, name: str, t_s: float) -> int:
    return v.request_mode(v.flavour.mode(name).custom_mode, t_s)


def _cmd_land(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    return _cmd_named_mode(v, v.flavour.land_mode, t_s)


def _cmd_rtl(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    return _cmd_named_mode(v, v.flavour.rtl_mode, t_s)


def _cmd_mission_start(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    if not v.mission.items or v.out:
        return DENIED
    first = _int(p[0])
    if 0 < first < len(v.mission.items):
        v.mission_seq = first
    elif v.mission_state == M.MISSION_STATE_COMPLETE:
        v.mission_seq = 0
    v.mission_state = M.MISSION_STATE_NOT_STARTED
    v.enter_mode(v.flavour.mode(v.flavour.mission_mode))
    return ACCEPTED


def _cmd_message_interval(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    table = v.streams[v.reply_channel]
    result, text = table.set_message_interval(p[0], p[1], p[2], t_s)
    if text:  # GCS_SEND_TEXT: to every link
        v.statustext(M.MAV_SEVERITY_INFO, text)
    return result


def _cmd_get_interval(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    result, msg_id, interval_us = v.streams[v.reply_channel].get_message_interval(p[0])
    v.reply(M.MAVLink_message_interval_message(msg_id, interval_us))
    return result


def _cmd_request_message(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    """MAV_CMD_REQUEST_MESSAGE: one message on this link. PX4 sends it before the ACK and
    DENIES an id it has no stream for (``handle_request_message_command``); ArduPilot queues it
    after the ACK and FAILS an id without an ``ap_message`` (``handle_command_request_message``,
    which also answers MESSAGE_INTERVAL as GET_MESSAGE_INTERVAL of param2)."""
    policy = v.flavour.streams
    deferred = policy.groups is not None
    refused = FAILED if deferred else DENIED
    if not math.isfinite(p[0]):
        return refused
    msg_id = int(p[0])
    if deferred and msg_id == M.MAVLINK_MSG_ID_MESSAGE_INTERVAL:
        return _cmd_get_interval(v, p[1:], src, t_s)
    if not policy.known(msg_id) and msg_id != M.MAVLINK_MSG_ID_HEARTBEAT:
        return refused
    if deferred:
        v.request_once(v.reply_channel, msg_id)
        return ACCEPTED
    msg = v.telemetry.build(msg_id)
    if msg is None:
        return refused
    v.reply(msg)
    return ACCEPTED


def _cmd_reboot(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    """MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, param1 = 1 (reboot the autopilot; other actions are
    not modelled: UNSUPPORTED). Refused while armed: ArduPilot FAILED unless forced with
    param6 (y) = 20190226 (``GCS_MAVLINK::handle_preflight_reboot``); PX4 DENIED. The ACK goes
    out first (ArduPilot: "send ack before we reboot")."""
    if p[0] != 1:
        return UNSUPPORTED
    forced = v.flavour.reboot_force_magic is not None and p[5] == v.flavour.reboot_force_magic
    if v.armed and not forced:
        return v.flavour.reboot_denied
    _ack(v, M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, ACCEPTED, src)
    v.reboot(t_s)
    return _ACK_SENT


def _cmd_capabilities(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    v.reply(v.telemetry.autopilot_version())
    return ACCEPTED


def _cmd_change_speed(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    if not math.isfinite(p[1]):
        return DENIED
    if p[1] > 0:
        v.speed_override_mps = p[1]
        if v.guide.target is not None:
            v.guide.target.speed_xy_mps = p[1]
    return ACCEPTED


def _cmd_set_current(v: Vehicle, p: list[float], src: Src, t_s: float) -> int:
    return ACCEPTED if mission_exec.set_current(v, _int(p[0])) else DENIED


def _int(x: float) -> int:
    """A command parameter as an integer; NaN and infinities (unset) are 0."""
    return int(x) if math.isfinite(x) else 0


def _pid(msg: M.MAVLink_param_set_message | M.MAVLink_param_request_read_message) -> str:
    pid: str | bytes = msg.param_id
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", "replace")
    return pid.rstrip("\x00")


Command = Callable[["Vehicle", list[float], Src, float], int]
COMMANDS: dict[int, Command] = {
    M.MAV_CMD_COMPONENT_ARM_DISARM: _cmd_arm,
    M.MAV_CMD_NAV_TAKEOFF: _cmd_takeoff,
    M.MAV_CMD_DO_SET_MODE: _cmd_set_mode,
    M.MAV_CMD_NAV_LAND: _cmd_land,
    M.MAV_CMD_NAV_RETURN_TO_LAUNCH: _cmd_rtl,
    M.MAV_CMD_MISSION_START: _cmd_mission_start,
    M.MAV_CMD_SET_MESSAGE_INTERVAL: _cmd_message_interval,
    M.MAV_CMD_GET_MESSAGE_INTERVAL: _cmd_get_interval,
    M.MAV_CMD_REQUEST_MESSAGE: _cmd_request_message,
    M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _cmd_capabilities,
    M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: _cmd_reboot,
    M.MAV_CMD_DO_CHANGE_SPEED: _cmd_change_speed,
    M.MAV_CMD_DO_SET_MISSION_CURRENT: _cmd_set_current,
}
