"""The side tasks of one flight (re-engage offboard, land after a critical battery), owned by
one ``asyncio.TaskGroup`` (a ``swarmctl.wire.tasks.TaskOwner``).

The mission coroutine keeps the wall-clock pacing and every wait of its own; what runs beside it
is started here, cancelled when the flight ends, and awaited before the flight's records close.
A side task that crashes is logged with its traceback and fails the flight: the loop asks
``check()`` on every tick and aborts the mission, instead of the TaskGroup cancelling the
mission coroutine in the middle of a step. ``check()`` also raises what the fleet's own tasks
(links, heartbeats, stream keepers, the setpoint clock) raised, through ``watch(fleet.check)``.
It raises once, so the abort's emergency landing, which ticks too, still lands the fleet."""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from types import TracebackType

from swarmctl.flight.uav import MissionAborted
from swarmctl.wire.tasks import TaskFailed, TaskOwner


class FlightTasks:
    """``async with FlightTasks() as tasks``: ``tasks.spawn(name, coro)`` while inside."""

    def __init__(self) -> None:
        self._owner = TaskOwner("flight")
        self._checks: list[Callable[[], None]] = [self._owner.check]
        self._reported = False  # a flight fails once; later crashes are only logged

    async def __aenter__(self) -> FlightTasks:
        await self._owner.open()
        return self

    async def __aexit__(
        self,
        et: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        """The flight is over: cancel what still runs and wait for all of it."""
        await self._owner.aclose()

    def spawn(self, name: str, coro: Coroutine[object, object, None]) -> asyncio.Task[None]:
        if not self._owner.is_open:
            coro.close()
            raise RuntimeError(f"flight task {name!r} started outside the flight")
        return self._owner.spawn(name, coro)

    def watch(self, check: Callable[[], None]) -> None:
        """Fail the flight too when ``check()`` raises ``TaskFailed`` (the fleet's tasks)."""
        self._checks.append(check)

    def check(self) -> None:
        """Raise MissionAborted once after a side task or a watched task crashed."""
        if self._reported:
            return
        for check in self._checks:
            try:
                check()
            except TaskFailed as exc:
                self._reported = True
                f = exc.failure
                raise MissionAborted(f"a {f.owner} task failed: {f.task}: {f.error!r}") from exc
