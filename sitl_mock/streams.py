"""Telemetry stream rates per link, as each autopilot keeps them.

Both autopilots keep stream rates per MAVLink channel (one per port), so a request on one link
never changes what another link receives:

* **PX4** starts every link with the default set of its link mode
  (``src/modules/mavlink/mavlink_main.cpp``, ``Mavlink::configure_streams_to_default``, tables
  ``streams_mode_onboard`` / ``streams_mode_normal``; HEARTBEAT at a constant 1 Hz from
  ``Mavlink::task_main``). PX4 SITL starts its offboard link (remote port 14540+i) with
  ``-m onboard`` and its ground-station link (18570+i) in normal mode plus 50 Hz
  LOCAL_POSITION_NED, GLOBAL_POSITION_INT and ATTITUDE
  (``ROMFS/px4fmu_common/init.d-posix/px4-rc.mavlink``). SET_MESSAGE_INTERVAL follows
  ``MavlinkReceiver::set_message_interval`` (``src/modules/mavlink/mavlink_receiver.cpp``):
  HEARTBEAT or an unknown id fails (MAV_RESULT_FAILED); interval < 0 stops, > 0 sets
  1e6/interval Hz, anything else (0, NaN) restores the mode's default. REQUEST_DATA_STREAM is
  deprecated there and does nothing.
* **ArduPilot** streams only HEARTBEAT on its own (``GCS_MAVLINK::update_send``); every other
  stream belongs to a group whose rate parameter ``MAVn_*`` (formerly ``SRn_*``) defaults to 0
  (``libraries/GCS_MAVLink/GCS_MAVLink_Parameters.cpp``, with the group tables
  ``STREAM_EXTENDED_STATUS_msgs`` ... ``STREAM_EXTRA3_msgs``). REQUEST_DATA_STREAM sets a group's
  rate on the link it arrived on (``GCS_MAVLINK::handle_request_data_stream`` in
  ``GCS_Common.cpp``); SET_MESSAGE_INTERVAL sets one message (``GCS_MAVLINK::set_message_interval``:
  0 = the group's rate (not sent outside any group), -1 = stop, other negatives DENIED, above
  60 s = 60 s, faster than one scheduler loop DENIED ("... too fast. Increase SCHED_LOOP_RATE"),
  an id without an ``ap_message`` DENIED with STATUSTEXT "No ap_message for mavlink id (N)";
  ``handle_command_set_message_interval`` DENIES a non-zero param3).

Rates are simulated Hz; the mock sends at most one message of a stream per physics tick.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as M

ACCEPTED = M.MAV_RESULT_ACCEPTED
DENIED = M.MAV_RESULT_DENIED
FAILED = M.MAV_RESULT_FAILED

HEARTBEAT = M.MAVLINK_MSG_ID_HEARTBEAT
SYS_STATUS = M.MAVLINK_MSG_ID_SYS_STATUS
BATTERY_STATUS = M.MAVLINK_MSG_ID_BATTERY_STATUS
ATTITUDE = M.MAVLINK_MSG_ID_ATTITUDE
LOCAL_POSITION_NED = M.MAVLINK_MSG_ID_LOCAL_POSITION_NED
GLOBAL_POSITION_INT = M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
GPS_RAW_INT = M.MAVLINK_MSG_ID_GPS_RAW_INT
EXTENDED_SYS_STATE = M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
VFR_HUD = M.MAVLINK_MSG_ID_VFR_HUD
MISSION_CURRENT = M.MAVLINK_MSG_ID_MISSION_CURRENT
HOME_POSITION = M.MAVLINK_MSG_ID_HOME_POSITION
GPS_GLOBAL_ORIGIN = M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN
EKF_STATUS_REPORT = M.MAVLINK_MSG_ID_EKF_STATUS_REPORT
AUTOPILOT_VERSION = M.MAVLINK_MSG_ID_AUTOPILOT_VERSION

#: PX4 ``unlimited_rate`` streams send on every new sample; the mock's GPS gives one at 5 Hz.
_PX4_GPS_SAMPLE_HZ = 5.0

#: ``streams_mode_onboard`` (the offboard link), for the messages the mock builds.
PX4_ONBOARD: dict[int, float] = {
    SYS_STATUS: 5.0,
    BATTERY_STATUS: 0.5,
    ATTITUDE: 100.0,
    LOCAL_POSITION_NED: 30.0,
    GLOBAL_POSITION_INT: 50.0,
    GPS_RAW_INT: _PX4_GPS_SAMPLE_HZ,
    EXTENDED_SYS_STATE: 5.0,
    VFR_HUD: 10.0,
    HOME_POSITION: 0.5,
    GPS_GLOBAL_ORIGIN: 1.0,
}
#: ``streams_mode_normal`` plus the 50 Hz streams px4-rc.mavlink adds on the GCS port.
PX4_GCS: dict[int, float] = {
    SYS_STATUS: 1.0,
    BATTERY_STATUS: 0.5,
    ATTITUDE: 50.0,
    LOCAL_POSITION_NED: 50.0,
    GLOBAL_POSITION_INT: 50.0,
    GPS_RAW_INT: 5.0,
    EXTENDED_SYS_STATE: 1.0,
    VFR_HUD: 4.0,
    HOME_POSITION: 0.5,
    GPS_GLOBAL_ORIGIN: 1.0,
}
#: MISSION_CURRENT comes from PX4's mission manager (``mavlink_mission.cpp``) on every link.
_PX4_MISSION_CURRENT_HZ = 1.0

#: MAV_DATA_STREAM id -> the messages of ArduCopter's group that the mock builds
#: (``STREAM_EXTENDED_STATUS_msgs``: SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT, ...;
#: ``STREAM_POSITION_msgs``: GLOBAL_POSITION_INT, LOCAL_POSITION_NED; ``STREAM_EXTRA1_msgs``:
#: ATTITUDE; ``STREAM_EXTRA2_msgs``: VFR_HUD; ``STREAM_EXTRA3_msgs``: BATTERY_STATUS,
#: EKF_STATUS_REPORT). RAW_SENSORS and RC_CHANNELS hold only messages the mock does not build.
ARDUPILOT_GROUPS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_RAW_SENSORS: (),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (SYS_STATUS, MISSION_CURRENT, GPS_RAW_INT),
    M.MAV_DATA_STREAM_RC_CHANNELS: (),
    M.MAV_DATA_STREAM_RAW_CONTROLLER: (),
    M.MAV_DATA_STREAM_POSITION: (GLOBAL_POSITION_INT, LOCAL_POSITION_NED),
    M.MAV_DATA_STREAM_EXTRA1: (ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (BATTERY_STATUS, EKF_STATUS_REPORT),
}
#: Messages with an ``ap_message`` but in no group: only SET_MESSAGE_INTERVAL streams them.
_ARDUPILOT_UNGROUPED = (
    HEARTBEAT,
    EXTENDED_SYS_STATE,
    HOME_POSITION,
    GPS_GLOBAL_ORIGIN,
    AUTOPILOT_VERSION,
)
_INT32_MAX = 2**31 - 1
#: the shortest interval ArduCopter streams at: one loop of its 400 Hz scheduler
#: (SCHED_LOOP_RATE), in whole ms; shorter requests are DENIED (``cap_message_interval``)
ARDUCOPTER_MIN_INTERVAL_MS = 1000 // 400


@dataclass(frozen=True)
class StreamPolicy:
    """How one autopilot schedules telemetry on its links (see module doc).

    Attributes:
        link_modes: per link index (0 = the link the controller uses, 1 = the ground-station
            port), the name of the link's mode and its default rates.
        groups: REQUEST_DATA_STREAM stream id -> messages, or None when it is ignored (PX4).
        ungrouped: messages that may be streamed by SET_MESSAGE_INTERVAL outside any group.
        heartbeat_settable: whether SET_MESSAGE_INTERVAL may change HEARTBEAT (PX4: no).
    """

    name: str
    link_modes: tuple[tuple[str, dict[int, float]], ...]
    groups: dict[int, tuple[int, ...]] | None
    ungrouped: tuple[int, ...] = ()
    heartbeat_settable: bool = True

    def known(self, msg_id: int) -> bool:
        """Whether the autopilot can stream ``msg_id`` (and the mock builds it)."""
        if self.groups is None:
            return any(msg_id in rates for _, rates in self.link_modes) or msg_id in self.ungrouped
        return msg_id in self.ungrouped or any(msg_id in g for g in self.groups.values())

    def group_of(self, msg_id: int) -> int | None:
        for stream_id, members in (self.groups or {}).items():
            if msg_id in members:
                return stream_id
        return None


PX4_STREAMS = StreamPolicy(
    name="px4",
    link_modes=(
        ("onboard", {**PX4_ONBOARD, MISSION_CURRENT: _PX4_MISSION_CURRENT_HZ}),
        ("normal", {**PX4_GCS, MISSION_CURRENT: _PX4_MISSION_CURRENT_HZ}),
    ),
    groups=None,
    ungrouped=(AUTOPILOT_VERSION,),
    heartbeat_settable=False,
)
ARDUPILOT_STREAMS = StreamPolicy(
    name="ardupilot",
    link_modes=(("SERIAL0", {}), ("SERIAL1", {})),
    groups=ARDUPILOT_GROUPS,
    ungrouped=_ARDUPILOT_UNGROUPED,
)


@dataclass
class StreamTable:
    """The stream rates of one link of one vehicle, and when each message is next due."""

    policy: StreamPolicy
    link: int
    heartbeat_hz: float
    interval_s: dict[int, float] = field(default_factory=dict)
    next_s: dict[int, float] = field(default_factory=dict)
    group_hz: dict[int, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.reset(0.0)

    def defaults(self) -> dict[int, float]:
        return self.policy.link_modes[min(self.link, len(self.policy.link_modes) - 1)][1]

    def reset(self, t_s: float) -> None:
        """The rates the link starts with (also after an autopilot reboot)."""
        self.interval_s.clear()
        self.next_s.clear()
        self.group_hz = dict.fromkeys(self.policy.groups or {}, 0.0)
        self.set_hz(HEARTBEAT, self.heartbeat_hz, t_s)
        for msg_id, hz in self.defaults().items():
            self.set_hz(msg_id, hz, t_s)

    def set_hz(self, msg_id: int, hz: float, t_s: float) -> None:
        """Stream ``msg_id`` at ``hz`` simulated; 0 (or less) stops it."""
        if hz <= 0 or not math.isfinite(hz):
            self.interval_s.pop(msg_id, None)
            self.next_s.pop(msg_id, None)
        else:
            self.interval_s[msg_id] = 1.0 / hz
            self.next_s[msg_id] = t_s

    def due(self, t_s: float) -> list[int]:
        """Message ids due at ``t_s``; each at most once per call (the tick-rate cap)."""
        out = []
        nxt = self.next_s
        for msg_id, when in nxt.items():
            if t_s >= when:
                when += self.interval_s[msg_id]
                nxt[msg_id] = when if when > t_s else t_s + 1e-9
                out.append(msg_id)
        return out

    # -- requests ---------------------------------------------------------------------------
    def set_message_interval(
        self, param1: float, param2: float, param3: float, t_s: float
    ) -> tuple[int, str]:
        """MAV_CMD_SET_MESSAGE_INTERVAL on this link: (MAV_RESULT, STATUSTEXT or "")."""
        if self.policy.groups is None:
            return self._px4_interval(param1, param2, t_s), ""
        if param3 != 0:  # NaN included
            return DENIED, ""
        return self._ardupilot_interval(param1, param2, t_s)

    def _px4_interval(self, param1: float, param2: float, t_s: float) -> int:
        # msg id = (int)roundf(param1): a non-finite id matches no stream
        if not math.isfinite(param1):
            return FAILED
        msg_id = int(round(param1))
        if msg_id == HEARTBEAT and not self.policy.heartbeat_settable:
            return FAILED
        if not self.policy.known(msg_id):
            return FAILED
        if param2 < -1e-5:
            hz = 0.0
        elif param2 > 1e-5:
            hz = 1e6 / param2  # an infinite interval gives 0 Hz: stopped
        else:  # 0 and NaN (neither comparison holds): the mode's default rate
            hz = self.defaults().get(msg_id, 0.0)
        self.set_hz(msg_id, hz, t_s)
        return ACCEPTED

    def _ardupilot_interval(self, param1: float, param2: float, t_s: float) -> tuple[int, str]:
        # ArduPilot casts param1 to uint32 and param2 to int32; for NaN, infinities and values
        # outside those types the C cast is undefined, so the mock refuses them.
        if not (math.isfinite(param1) and math.isfinite(param2)):
            return DENIED, ""
        if not 0 <= param1 <= 0xFFFFFFFF or abs(param2) > _INT32_MAX:
            return DENIED, ""
        msg_id, interval_us = int(param1), int(param2)
        if not self.policy.known(msg_id):
            return DENIED, f"No ap_message for mavlink id ({msg_id})"
        if interval_us == 0:  # the default: the group's rate; outside any group, not sent
            group = self.policy.group_of(msg_id)
            hz = 0.0 if group is None else self.group_hz.get(group, 0.0)
        elif interval_us == -1:
            hz = 0.0
        elif interval_us < 0:
            return DENIED, ""
        else:
            interval_ms = 1 if interval_us < 1000 else min(interval_us, 60_000_000) // 1000
            if interval_ms < ARDUCOPTER_MIN_INTERVAL_MS:  # cap_message_interval
                return DENIED, (
                    f"Requested rate for message ID {msg_id} too fast. Increase SCHED_LOOP_RATE"
                )
            hz = 1000.0 / interval_ms
        self.set_hz(msg_id, hz, t_s)
        return ACCEPTED, ""

    def request_data_stream(
        self, stream_id: int, rate_hz: int, start_stop: int, t_s: float
    ) -> None:
        """REQUEST_DATA_STREAM on this link (ArduPilot); PX4 ignores it (no policy groups)."""
        groups = self.policy.groups
        if groups is None or start_stop not in (0, 1):
            return
        hz = float(rate_hz) if start_stop == 1 else 0.0
        # interval_ms = 1000 / rate in uint16 arithmetic: above 1000 Hz that is 0 = off
        if hz > 1000:
            hz = 0.0
        targets = list(groups) if stream_id == M.MAV_DATA_STREAM_ALL else [stream_id]
        for sid in targets:
            if sid not in groups:
                continue
            self.group_hz[sid] = hz
            for msg_id in groups[sid]:
                self.set_hz(msg_id, 1000.0 / (1000 // hz) if hz > 0 else 0.0, t_s)

    def get_message_interval(self, param1: float) -> tuple[int, int, int]:
        """MAV_CMD_GET_MESSAGE_INTERVAL: (MAV_RESULT, message id, MESSAGE_INTERVAL.interval_us).

        ArduPilot (``handle_command_get_message_interval``): an id above 16 bits or without an
        ``ap_message`` gets interval 0 and FAILED, a message not streamed -1. PX4
        (``MavlinkReceiver::get_message_interval``): the stream's interval, 0 without one."""
        msg_id = int(param1) if math.isfinite(param1) else 0
        iv = self.interval_s.get(msg_id)
        if self.policy.groups is None:
            return ACCEPTED, msg_id & 0xFFFF, 0 if iv is None else _interval_us(iv)
        if not 0 <= msg_id < 2**16 or not self.policy.known(msg_id):
            return FAILED, msg_id & 0xFFFF, 0
        return ACCEPTED, msg_id, -1 if iv is None else _interval_us(iv)


def _interval_us(interval_s: float) -> int:
    """MESSAGE_INTERVAL.interval_us is an int32: a slower stream (a huge requested interval)
    reports the longest interval it can carry (the autopilots keep intervals in C ints)."""
    return min(int(round(interval_s * 1e6)), 2**31 - 1)
