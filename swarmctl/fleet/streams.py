"""Asking an autopilot for the telemetry the controller reads, and asking again when it stops.

ArduPilot streams nothing on a port but HEARTBEAT and a few status messages until a client asks:
its per-port stream rates (``MAVn_*`` parameters) default to 0 (measured on ArduCopter SITL,
docs/sitl.md). PX4 streams a default set per link mode and honours the same requests. So every
vehicle asks, message by message, with MAV_CMD_SET_MESSAGE_INTERVAL and checks the COMMAND_ACK;
where that is refused or never acknowledged it falls back to the legacy REQUEST_DATA_STREAM for
the stream group that carries the message (ArduPilot's ``STREAM_*`` groups in
``ArduCopter/GCS_Mavlink.cpp``). A message that stops arriving while the link is up is asked for
again: an autopilot reboot resets its rates, and a lost link may have lost the request.

A request at 0 Hz asks the autopilot to stop a stream the controller never reads (interval -1:
PX4 ``MavlinkReceiver::set_message_interval`` stops a stream for any interval below 0). PX4 sends
dozens of them unasked, ATTITUDE and GLOBAL_POSITION_INT at up to 100 and 50 Hz, and every
datagram costs the controller a loop wake-up, a frame check and a tlog record even when it is
never decoded: at 250 vehicles they were most of its CPU (docs/fly.md, "Fleet scale"). A stopped
stream is asked once per connection (again after a reboot or a regained link, like the others)
and never counts as missing.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Awaitable, Callable, Sequence
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.fleet.commands import MAV_CMD_SET_MESSAGE_INTERVAL, CommandError

#: REQUEST_DATA_STREAM groups (MAV_DATA_STREAM) as ArduPilot fills them
DATA_STREAM_EXTENDED_STATUS = mavlink.MAV_DATA_STREAM_EXTENDED_STATUS  # SYS_STATUS, ...
DATA_STREAM_POSITION = mavlink.MAV_DATA_STREAM_POSITION  # LOCAL_POSITION_NED, ...
DATA_STREAM_EXTRA3 = mavlink.MAV_DATA_STREAM_EXTRA3  # EKF_STATUS_REPORT, BATTERY_STATUS, ...
#: a stream counts as stopped after this many of its intervals without a message
STALE_INTERVALS = 5


@dataclass(frozen=True)
class StreamRequest:
    """One message the controller reads, the rate it needs (vehicle time) and its legacy group;
    a rate of 0 asks the autopilot to stop sending it."""

    name: str
    rate_hz: float
    data_stream: int | None = None  # REQUEST_DATA_STREAM group; None: no legacy fallback

    @property
    def msg_id(self) -> int:
        return int(getattr(mavlink, f"MAVLINK_MSG_ID_{self.name}"))

    @property
    def wanted(self) -> bool:
        """True for a message the controller reads; False for one it asks to stop."""
        return self.rate_hz > 0

    @property
    def interval_us(self) -> float:
        return 1e6 / self.rate_hz if self.wanted else -1.0


@dataclass
class StreamStatus:
    """What has been asked for one message and when it was last heard (wall monotonic)."""

    request: StreamRequest
    method: str | None = None  # "interval" / "data_stream" once asked
    result: str = ""  # the ack or the reason for the fallback
    asked_s: float | None = None
    last_seen_s: float | None = None
    asks: int = 0


class StreamKeeper:
    """Keeps one vehicle's requested messages flowing.

    ``command`` sends a COMMAND_LONG and returns on ACCEPTED (raises ``CommandError``);
    ``send_data_stream(group, rate_hz)`` sends REQUEST_DATA_STREAM. A message unheard for
    ``STALE_INTERVALS`` of its intervals (``time_scale`` vehicle seconds per wall second), and
    at least ``stale_s`` wall, while the link is up is asked for again, at most every
    ``retry_s``.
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
    ) -> None:
        self.status: dict[int, StreamStatus] = {r.msg_id: StreamStatus(r) for r in requests}
        self._stale_s = {
            r.msg_id: max(stale_s, STALE_INTERVALS / r.rate_hz / time_scale)
            for r in requests
            if r.wanted
        }
        self._command = command
        self._send_data_stream = send_data_stream
        self.retry_s = retry_s
        self.on_request = on_request
        self._wake = asyncio.Event()

    def heard(self, msg_id: int) -> None:
        """Note a message from the autopilot (called for every message: cheap)."""
        s = self.status.get(msg_id)
        if s is not None:
            s.last_seen_s = time.monotonic()

    def ask_again(self) -> None:
        """Ask for everything at the next check (after a link regain or a reboot)."""
        for s in self.status.values():
            s.asked_s = None
        self._wake.set()

    def missing(self) -> list[str]:
        """Names of requested messages not heard within ``stale_s`` (never, or stopped)."""
        now = time.monotonic()
        return [
            self.status[msg_id].request.name
            for msg_id, stale_s in self._stale_s.items()
            if (seen := self.status[msg_id].last_seen_s) is None or now - seen > stale_s
        ]

    def never_heard(self) -> list[str]:
        return [
            s.request.name
            for s in self.status.values()
            if s.request.wanted and s.last_seen_s is None
        ]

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
        """Ask for each message never asked, or unheard for ``stale_s`` and not asked lately;
        a stream to stop only when never asked."""
        now = time.monotonic()
        for msg_id, s in self.status.items():
            if s.asked_s is None:
                await self._ask(s)
            elif msg_id in self._stale_s and now - s.asked_s >= self.retry_s:
                seen = s.last_seen_s
                if seen is None or now - seen > self._stale_s[msg_id]:
                    await self._ask(s)

    async def _ask(self, s: StreamStatus) -> None:
        r = s.request
        s.asked_s = time.monotonic()
        s.asks += 1
        try:
            await self._command(
                MAV_CMD_SET_MESSAGE_INTERVAL,
                r.msg_id,
                r.interval_us,
                call=f"set_message_interval {r.name}",
            )
            s.method, s.result = "interval", "ACCEPTED"
        except CommandError as exc:
            s.result = str(exc)
            if r.data_stream is None:
                s.method = "interval"
            else:
                self._send_data_stream(r.data_stream, max(1, round(r.rate_hz)))
                s.method = "data_stream"
        if self.on_request is not None:
            self.on_request(s)
