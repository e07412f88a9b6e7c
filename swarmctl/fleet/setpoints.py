"""The setpoint streamer: sends the current target at a fixed rate while a watchdog is fed.

Failsafe honesty (DESIGN principle 6): the stream runs only while the mission loop keeps feeding
the watchdog. When a deadline passes unfed, the stream stops at once and ``on_watchdog`` fires,
so the autopilot's own offboard-loss failsafe acts instead of a stale setpoint being repeated.
Feeding again resumes the stream. Ticks follow an absolute schedule (no drift); after a stall
the schedule restarts instead of bursting to catch up.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

from swarmctl.wire.tasks import TaskOwner

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Target:
    """A local NED position (m) with a velocity feed-forward (m/s)."""

    north_m: float
    east_m: float
    down_m: float
    vn_mps: float = 0.0
    ve_mps: float = 0.0
    vd_mps: float = 0.0


class StreamClock:
    """One task that ticks every stream registered with it at ``rate_hz``.

    A fleet shares one clock: at 64 vehicles and 200 Hz one task sending a burst per tick costs
    less than one task per vehicle and keeps the rate (``benchmarks/bench_stream.py``). A vehicle
    without a shared clock gets its own. The clock sleeps while no stream is active. Its task
    runs in the owner given to ``start`` (the fleet's, or the lone vehicle's).
    """

    def __init__(self, rate_hz: float) -> None:
        self.rate_hz = rate_hz
        self._streams: list[SetpointStream] = []
        self._wake = asyncio.Event()
        self._task: asyncio.Task[None] | None = None
        self._owner: TaskOwner | None = None

    def add(self, stream: SetpointStream) -> None:
        self._streams.append(stream)

    def remove(self, stream: SetpointStream) -> None:
        with contextlib.suppress(ValueError):
            self._streams.remove(stream)

    def wake(self) -> None:
        self._wake.set()

    def start(self, name: str, tasks: TaskOwner) -> None:
        if self._task is None:
            self._owner = tasks
            self._task = tasks.spawn(name, self._run())

    async def aclose(self) -> None:
        if self._owner is not None:
            await self._owner.cancel([self._task])
        self._task = self._owner = None

    async def _run(self) -> None:
        next_s = time.monotonic()
        while True:
            if not any(s.active for s in self._streams):
                self._wake.clear()
                await self._wake.wait()
                next_s = time.monotonic()
                continue
            now = time.monotonic()
            for stream in list(self._streams):
                stream.tick(now)
            period = 1.0 / self.rate_hz
            next_s += period
            if next_s < now - period:
                next_s = now
            await asyncio.sleep(max(0.0, next_s - time.monotonic()))


class SetpointStream:
    """One vehicle's stream on a clock; ``send(target)`` puts one setpoint on the wire."""

    def __init__(
        self,
        send: Callable[[Target], None],
        clock: StreamClock,
        on_watchdog: Callable[[], None] | None = None,
    ) -> None:
        self._send = send
        self.clock = clock
        self.on_watchdog = on_watchdog
        self.target: Target | None = None
        self.sent = 0
        self.watchdog_trips = 0
        self._deadline_s: float | None = None  # monotonic time the stream must be fed again by
        clock.add(self)

    @property
    def active(self) -> bool:
        """True while setpoints are going out (target set and watchdog fed)."""
        return self.target is not None and self._deadline_s is not None

    def feed(self, deadline_s: float) -> None:
        """Keep streaming for ``deadline_s`` seconds from now (extends, never shortens)."""
        until = time.monotonic() + deadline_s
        if self._deadline_s is None or until > self._deadline_s:
            self._deadline_s = until
        self.clock.wake()

    def set_target(self, target: Target) -> None:
        self.target = target
        self.clock.wake()

    def stop(self) -> None:
        """Stop sending until a new target and a feed (no watchdog event: deliberate)."""
        self.target = None
        self._deadline_s = None

    def detach(self) -> None:
        self.stop()
        self.clock.remove(self)

    def tick(self, now: float) -> None:
        """Send one setpoint, or trip the watchdog when its deadline has passed."""
        if not self.active:
            return
        assert self._deadline_s is not None and self.target is not None
        if now > self._deadline_s:
            self._deadline_s = None
            self.watchdog_trips += 1
            if self.on_watchdog is not None:
                try:
                    self.on_watchdog()
                except Exception:
                    log.exception("watchdog callback failed")
            return
        self._send(self.target)
        self.sent += 1
