"""Asking an autopilot for the telemetry the controller reads, and asking again when it stops.

ArduPilot streams nothing on a port but HEARTBEAT and a few status messages until a client asks:
its per-port stream rates (``MAVn_*`` parameters) default to 0 (measured on ArduCopter SITL,
docs/sitl.md). PX4 streams a default set per link mode and honours the same requests. So every
vehicle asks, message by message, with MAV_CMD_SET_MESSAGE_INTERVAL and checks the COMMAND_ACK;
where that is refused or never acknowledged it falls back to the legacy REQUEST_DATA_STREAM for
the stream group that carries the message (ArduPilot's ``STREAM_*`` groups in
``ArduCopter/GCS_Mavlink.cpp``). A message that stops arriving while the link is up is asked for
again: an autopilot reboot resets its rates, and a lost link may have lost the request. One
that arrives at more than ``TOO_FAST`` times its rate is asked again too (at most
``TOO_FAST_ASKS`` times per boot): its request was lost on the way while its ack seemed to
come, because COMMAND_ACK names only the command, so the late ack of an earlier
SET_MESSAGE_INTERVAL answers the next one (seen at 250 vehicles on one network, where 194 kept
EXTENDED_SYS_STATE at PX4's default 5 Hz after an "accepted" 2 Hz request).

Whatever else the autopilot streams and nobody on the link reads is asked to stop
(SET_MESSAGE_INTERVAL with interval -1: PX4 ``MavlinkReceiver::set_message_interval`` stops a
stream for any interval below 0, ArduPilot ``GCS_MAVLINK::set_message_interval`` for -1) once
``STOP_UNREAD_AFTER`` of its frames have arrived: PX4 sends dozens of streams unasked,
ATTITUDE and GLOBAL_POSITION_INT at up to 100 and 50 Hz, and each datagram costs the controller
a loop wake-up, a frame check and a tlog record even when it is never decoded (at 250 vehicles
they were most of its CPU: docs/fly.md, "Fleet scale"). Each is asked once per autopilot boot;
a refusal is recorded, not retried. On a link shared with another ground station, that station
loses those streams too (PX4 and ArduPilot keep rates per link, not per client).
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable, Mapping, Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.fleet.commands import MAV_CMD_SET_MESSAGE_INTERVAL, CommandError

#: REQUEST_DATA_STREAM groups (MAV_DATA_STREAM) as ArduPilot fills them
DATA_STREAM_EXTENDED_STATUS = mavlink.MAV_DATA_STREAM_EXTENDED_STATUS  # SYS_STATUS, ...
DATA_STREAM_POSITION = mavlink.MAV_DATA_STREAM_POSITION  # LOCAL_POSITION_NED, ...
DATA_STREAM_EXTRA3 = mavlink.MAV_DATA_STREAM_EXTRA3  # EKF_STATUS_REPORT, BATTERY_STATUS, ...
#: a stream counts as stopped after this many of its intervals without a message
STALE_INTERVALS = 5
#: an unread message is asked to stop after this many frames (a 50 Hz stream within 0.4 s, a
#: 1 Hz one within 20 s; a message sent now and then, never)
STOP_UNREAD_AFTER = 20
#: a message heard at more than this many times its rate since it was asked for is asked again
TOO_FAST = 2.0
#: ... at most this many times per autopilot boot (an autopilot that streams faster than
#: asked whatever it is told is left alone)
TOO_FAST_ASKS = 3
#: its rate is judged over at least this many of its intervals after the request
RATE_WINDOW_INTERVALS = 20


@dataclass(frozen=True)
class StreamRequest:
    """One message the controller reads, the rate it needs (vehicle time) and its legacy group;
    rate 0: a message it asks the autopilot to stop."""

    name: str
    rate_hz: float
    data_stream: int | None = None  # REQUEST_DATA_STREAM group; None: no legacy fallback

    @property
    def msg_id(self) -> int:
        return int(getattr(mavlink, f"MAVLINK_MSG_ID_{self.name}"))

    @property
    def interval_us(self) -> float:
        return 1e6 / self.rate_hz if self.rate_hz > 0 else -1.0


@dataclass
class StreamStatus:
    """What has been asked for one message and when it was last heard (wall monotonic)."""

    request: StreamRequest
    method: str | None = None  # "interval" / "data_stream" once asked
    result: str = ""  # the ack or the reason for the fallback
    asked_s: float | None = None
    last_seen_s: float | None = None
    asks: int = 0
    answered: bool = False  # a COMMAND_ACK came (accepted or refused)
    heard_since_ask: int = 0
    too_fast_asks: int = 0  # asked again for coming too fast, since the autopilot booted


class StreamKeeper:
    """Keeps one vehicle's requested messages flowing.

    ``command`` sends a COMMAND_LONG and returns on ACCEPTED (raises ``CommandError``);
    ``send_data_stream(group, rate_hz)`` sends REQUEST_DATA_STREAM. A message unheard for
    ``STALE_INTERVALS`` of its intervals (``time_scale`` vehicle seconds per wall second), and
    at least ``stale_s`` wall, while the link is up is asked for again, at most every
    ``retry_s``. ``unread()`` counts the autopilot's frames per message id that nobody reads;
    those past ``STOP_UNREAD_AFTER`` are asked to stop (``stopped``).
    """

    def __init__(
        self,
        requests: Sequence[StreamRequest],
        command: Callable[..., Awaitable[int]],
        send_data_stream: Callable[[int, int], None],
        stale_s: float,
        retry_s: float,
        on_request: Callable[[StreamStatus], None] | None = None,
        time_scale: float = 1.0,
        unread: Callable[[], Mapping[int, int]] | None = None,
    ) -> None:
        self.status: dict[int, StreamStatus] = {r.msg_id: StreamStatus(r) for r in requests}
        self._stale_s = {
            r.msg_id: max(stale_s, STALE_INTERVALS / r.rate_hz / time_scale) for r in requests
        }
        self._wall_hz = {r.msg_id: r.rate_hz * time_scale for r in requests}
        self._command = command
        self._send_data_stream = send_data_stream
        self.retry_s = retry_s
        self.on_request = on_request
        self._unread = unread
        #: unread messages asked to stop since the autopilot booted, by message id
        self.stopped: dict[int, StreamStatus] = {}
        self._wake = asyncio.Event()

    def heard(self, msg_id: int) -> None:
        """Note a message from the autopilot (called for every message: cheap)."""
        s = self.status.get(msg_id)
        if s is not None:
            s.last_seen_s = time.monotonic()
            s.heard_since_ask += 1

    def ask_again(self) -> None:
        """Ask for everything at the next check (after a link regain: the requests may have
        been lost with it; what was stopped stays stopped)."""
        for s in self.status.values():
            s.asked_s = None
        self._wake.set()

    def rebooted(self) -> None:
        """The autopilot restarted with its default rates: ask again, and stop again."""
        self.stopped.clear()
        for s in self.status.values():
            s.too_fast_asks = 0
        self.ask_again()

    def missing(self) -> list[str]:
        """Names of requested messages not heard within ``stale_s`` (never, or stopped)."""
        now = time.monotonic()
        return [
            s.request.name
            for msg_id, s in self.status.items()
            if s.last_seen_s is None or now - s.last_seen_s > self._stale_s[msg_id]
        ]

    def never_heard(self) -> list[str]:
        return [s.request.name for s in self.status.values() if s.last_seen_s is None]

    async def run(self, link_ok: Callable[[], bool], check_s: float) -> None:
        """Ask for every stream, then re-ask the stale ones while the link is up; forever."""
        while True:
            if link_ok():
                await self.check()
            self._wake.clear()
            try:  # asyncio.timeout: 3.11's wait_for can swallow a cancellation
                async with asyncio.timeout(check_s):
                    await self._wake.wait()
            except TimeoutError:
                pass

    async def check(self) -> None:
        """Ask for each message never asked, or unheard for ``stale_s`` and not asked lately."""
        now = time.monotonic()
        for msg_id, s in self.status.items():
            fresh = s.last_seen_s is not None and now - s.last_seen_s <= self._stale_s[msg_id]
            if s.asked_s is None or (not fresh and now - s.asked_s >= self.retry_s):
                await self._ask(s)
            elif self._too_fast(s, now):
                s.too_fast_asks += 1
                await self._ask(s)
        if self._unread is None:
            return
        for msg_id, frames in list(self._unread().items()):
            status = self.stopped.get(msg_id)
            if status is None:
                kind = mavlink.mavlink_map.get(msg_id)
                if frames < STOP_UNREAD_AFTER or kind is None:
                    continue
                status = self.stopped[msg_id] = StreamStatus(StreamRequest(kind.msgname, 0.0))
            elif status.answered or now - (status.asked_s or 0.0) < self.retry_s:
                continue  # stopped or refused; an unanswered request is asked again
            await self._ask(status)

    def _too_fast(self, s: StreamStatus, now: float) -> bool:
        """An accepted request the autopilot does not keep to: more than ``TOO_FAST`` times the
        rate over the time since it was asked (at least ``RATE_WINDOW_INTERVALS`` intervals)."""
        if s.result != "ACCEPTED" or s.asked_s is None or s.too_fast_asks >= TOO_FAST_ASKS:
            return False
        wall_hz = self._wall_hz[s.request.msg_id]
        elapsed = now - s.asked_s
        if elapsed < max(self.retry_s, RATE_WINDOW_INTERVALS / wall_hz):
            return False
        return s.heard_since_ask > TOO_FAST * wall_hz * elapsed

    async def _ask(self, s: StreamStatus) -> None:
        r = s.request
        s.asked_s = time.monotonic()
        s.asks += 1
        s.heard_since_ask = 0
        try:
            await self._command(
                MAV_CMD_SET_MESSAGE_INTERVAL,
                r.msg_id,
                r.interval_us,
                call=f"set_message_interval {r.name}",
            )
            s.method, s.result, s.answered = "interval", "ACCEPTED", True
        except CommandError as exc:
            s.result, s.answered = str(exc), exc.result is not None
            if r.data_stream is None:
                s.method = "interval"
            else:
                self._send_data_stream(r.data_stream, max(1, round(r.rate_hz)))
                s.method = "data_stream"
        if self.on_request is not None:
            self.on_request(s)
