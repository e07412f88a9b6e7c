"""The side tasks of one flight (re-engage offboard, land after a critical battery), owned by
one ``asyncio.TaskGroup``.

The mission coroutine keeps the wall-clock pacing and every wait of its own; what runs beside it
is started here, cancelled when the flight ends, and awaited before the flight's records close.
A side task that crashes is logged with its traceback and fails the flight: the loop asks
``check()`` on every tick and aborts the mission, instead of the TaskGroup cancelling the
mission coroutine in the middle of a step. ``check()`` raises once, so the abort's emergency
landing, which ticks too, still lands the fleet."""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Coroutine
from types import TracebackType

from swarmctl.flight.uav import MissionAborted

log = logging.getLogger(__name__)


class FlightTasks:
    """``async with FlightTasks() as tasks``: ``tasks.spawn(name, coro)`` while inside."""

    def __init__(self) -> None:
        self._group: asyncio.TaskGroup | None = None
        self._running: set[asyncio.Task[None]] = set()
        self._failure: tuple[str, Exception] | None = None
        self._reported = False  # a flight fails once; later crashes are only logged

    async def __aenter__(self) -> FlightTasks:
        self._group = asyncio.TaskGroup()
        await self._group.__aenter__()
        return self

    async def __aexit__(
        self,
        et: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """The flight is over: cancel what still runs and wait for all of it."""
        assert self._group is not None
        for task in self._running:
            task.cancel()
        group, self._group = self._group, None
        await group.__aexit__(et, exc, tb)

    def spawn(self, name: str, coro: Coroutine[object, object, None]) -> asyncio.Task[None]:
        if self._group is None:
            coro.close()
            raise RuntimeError(f"flight task {name!r} started outside the flight")
        task = self._group.create_task(self._guarded(name, coro), name=name)
        self._running.add(task)
        return task

    def check(self) -> None:
        """Raise MissionAborted once after a side task crashed."""
        if self._failure is not None:
            (name, exc), self._failure = self._failure, None
            self._reported = True
            raise MissionAborted(f"a flight task failed: {name}: {exc!r}")

    async def _guarded(self, name: str, coro: Coroutine[object, object, None]) -> None:
        try:
            await coro
        except Exception as exc:
            log.error("flight task %s failed", name, exc_info=exc)
            if self._failure is None and not self._reported:
                self._failure = (name, exc)
        finally:
            task = asyncio.current_task()
            if task is not None:
                self._running.discard(task)
