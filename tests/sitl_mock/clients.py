"""Helpers for the sitl_mock tests: bounded waits and real pymavlink/MAVSDK clients."""

from __future__ import annotations

import asyncio
import os
import time
from collections.abc import Awaitable, Callable
from typing import Any

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as M  # noqa: E402

from sitl_mock import MockConfig, MockFleet  # noqa: E402


async def until(pred: Callable[[], Any], timeout_s: float, what: str, poll_s: float = 0.05) -> Any:
    """Poll ``pred`` (sync or async) until truthy; fail the test after ``timeout_s`` wall."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = pred()
        if isinstance(value, Awaitable):
            value = await value
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")
        await asyncio.sleep(poll_s)


def fleet(autopilot: str, **kw: Any) -> MockFleet:
    kw.setdefault("base_port", 0)
    kw.setdefault("speedup", 5.0)
    return MockFleet(MockConfig(autopilot=autopilot, **kw))


def port_of(endpoint: str) -> int:
    return int(endpoint.rsplit(":", 1)[1])


class Pymav:
    """A pymavlink GCS on one endpoint, driven from a thread so the mock's loop keeps running."""

    def __init__(self, endpoint: str, **kw: Any) -> None:
        # the dialect named, not mavutil's global choice (another test may have switched it)
        kw.setdefault("dialect", "ardupilotmega")
        self.conn = mavutil.mavlink_connection(endpoint, source_system=255, **kw)

    async def heartbeat(self, timeout_s: float = 5.0) -> Any:
        hb = await asyncio.to_thread(self.conn.wait_heartbeat, timeout=timeout_s)
        assert hb is not None, "no heartbeat"
        return hb

    async def recv(
        self,
        kinds: str | list[str],
        timeout_s: float = 3.0,
        cond: Callable[[Any], bool] | None = None,
    ) -> Any:
        """The next message of ``kinds`` satisfying ``cond`` within ``timeout_s`` (or None)."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            m = await asyncio.to_thread(
                self.conn.recv_match, type=kinds, blocking=True, timeout=min(left, 0.25)
            )
            if m is not None and (cond is None or cond(m)):
                return m
        return None

    async def command(
        self, command: int, *params: float, timeout_s: float = 3.0, attempts: int = 3
    ) -> int | None:
        """Send COMMAND_LONG and return the result of the ACK for that command id.

        Like a real GCS (MAVSDK: 3 tries), it resends with the confirmation field counting up
        when no ACK comes back, so one datagram lost on a loaded machine is not a test failure.
        """
        p = list(params) + [0.0] * (7 - len(params))
        for confirmation in range(attempts):
            self.conn.mav.command_long_send(self.conn.target_system, 1, command, confirmation, *p)
            ack = await self.recv(
                "COMMAND_ACK", timeout_s / attempts, lambda m: m.command == command
            )
            if ack is not None:
                return ack.result
        return None

    async def ask(self, rates_hz: dict[int, float]) -> dict[int, int | None]:
        """SET_MESSAGE_INTERVAL for each message id (what every real client of ArduPilot must
        do: it streams nothing unasked); returns each COMMAND_ACK result."""
        results = {}
        for msg_id, hz in rates_hz.items():
            results[msg_id] = await self.command(
                M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz if hz > 0 else -1
            )
        return results

    async def ask_all(self, rates_hz: dict[int, float]) -> None:
        """``ask``, failing the test unless every request was accepted."""
        results = await self.ask(rates_hz)
        assert all(r == M.MAV_RESULT_ACCEPTED for r in results.values()), results

    def setpoint(
        self,
        n: float,
        e: float,
        d: float,
        mask: int = 0x0FF8,
        frame: int = 1,
        vel: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        c = self.conn
        c.mav.set_position_target_local_ned_send(
            0, c.target_system, 1, frame, mask, n, e, d, *vel, 0, 0, 0, 0, 0
        )

    def close(self) -> None:
        self.conn.close()
