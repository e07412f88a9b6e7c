"""COMMAND_LONG with retries and acknowledgements matched by command id.

Acknowledgements are matched by command id only: an ack for a command that is not pending
(a stale reply to an earlier retry, another GCS's command) is ignored. Retries carry an
increasing ``confirmation``. ``MAV_RESULT_IN_PROGRESS`` extends the wait without resending.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink

MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_CMD_DO_SET_MODE = 176
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_CMD_SET_MESSAGE_INTERVAL = 511
MAV_CMD_REQUEST_MESSAGE = 512

MAV_RESULT_ACCEPTED = 0
MAV_RESULT_IN_PROGRESS = 5
RESULT_NAMES = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
}


class CommandError(Exception):
    """A command was refused or never acknowledged: ``result`` (None: no ack) and ``call``."""

    def __init__(self, result: int | None, call: str, detail: str = "") -> None:
        if result is None:
            what = detail or "no COMMAND_ACK"
        else:
            what = RESULT_NAMES.get(result, f"result {result}") + (f" ({detail})" if detail else "")
        super().__init__(f"{call}: {what}")
        self.result = result
        self.call = call


class Commander:
    """Sends COMMAND_LONG to one component and resolves the matching COMMAND_ACK."""

    def __init__(
        self,
        mav: mavlink.MAVLink,
        send: Callable[[mavlink.MAVLink_message], None],
        target: Callable[[], tuple[int, int]],
    ) -> None:
        self._mav = mav
        self._send = send
        self._target = target
        self._pending: dict[int, asyncio.Queue[int]] = {}
        self._locks: dict[int, asyncio.Lock] = {}
        self.stale_acks = 0

    def on_ack(self, msg: mavlink.MAVLink_message) -> None:
        """Feed a COMMAND_ACK from the target system. PX4 and ArduPilot address an ack to the
        system that sent the command (MAVLink 2 ``target_system``; 0 in MAVLink 1): one
        addressed to another ground station on the link (a QGroundControl beside us) answers
        its command, not ours, and is counted stale like an ack of a command not pending."""
        queue = self._pending.get(msg.command)
        if queue is None or getattr(msg, "target_system", 0) not in (0, self._mav.srcSystem):
            self.stale_acks += 1
        else:
            queue.put_nowait(msg.result)

    async def command(
        self,
        command_id: int,
        *params: float,
        timeout_s: float = 0.5,
        retries: int = 3,
        call: str | None = None,
        effective: Callable[[], bool] | None = None,
    ) -> int:
        """Send ``command_id`` (up to 1 + ``retries`` times, ``timeout_s`` each) and return the
        MAV_RESULT when accepted.

        ``effective``: the command's effect is seen in the telemetry, so a lost ack is not
        resent but taken as ACCEPTED. Neither autopilot treats a resent command (a higher
        ``confirmation``) as a duplicate: a second NAV_TAKEOFF while PX4 climbs makes it climb
        on past the takeoff altitude (seen on PX4 SIH under load: 3.2 m for 1.5 m), and
        ArduPilot refuses it in the air.

        Raises:
            CommandError: refused (any result but ACCEPTED) or no ack after every attempt.
        """
        name = call or f"command {command_id}"
        padded = (tuple(float(p) for p in params) + (0.0,) * 7)[:7]
        lock = self._locks.setdefault(command_id, asyncio.Lock())
        async with lock:
            queue: asyncio.Queue[int] = asyncio.Queue()
            self._pending[command_id] = queue
            try:
                result = await self._exchange(
                    command_id, padded, queue, timeout_s, retries, effective
                )
            finally:
                del self._pending[command_id]
        if result is None or result != MAV_RESULT_ACCEPTED:
            raise CommandError(result, name)
        return result

    async def _exchange(
        self,
        command_id: int,
        params: tuple[float, ...],
        queue: asyncio.Queue[int],
        timeout_s: float,
        retries: int,
        effective: Callable[[], bool] | None,
    ) -> int | None:
        for confirmation in range(retries + 1):
            if confirmation and effective is not None and effective():
                return MAV_RESULT_ACCEPTED  # it went through, its ack did not
            system, component = self._target()
            self._send(
                self._mav.command_long_encode(
                    system, component, command_id, confirmation % 256, *params
                )
            )
            while True:
                try:
                    # asyncio.timeout: 3.11's wait_for can swallow a cancellation
                    async with asyncio.timeout(timeout_s):
                        result = await queue.get()
                except TimeoutError:
                    break  # resend
                if result != MAV_RESULT_IN_PROGRESS:
                    return result
        return None
