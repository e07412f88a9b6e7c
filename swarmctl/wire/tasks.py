"""An owner for background tasks: one ``asyncio.TaskGroup`` whose tasks cannot fail silently.

Links, transports, vehicles and stream clocks run loops beside the code that uses them (GCS
heartbeat, link monitor, stream keeper, setpoint clock, TCP reader). Each loop is spawned into
a ``TaskOwner``: a fleet has one for everything it opens, and a link or vehicle used alone makes
its own. A task that raises does not cancel its siblings (a TaskGroup would, and a mission in
the air must keep streaming to land): it is logged with its traceback and kept as the owner's
``failure``, which ``check()`` raises once, so the flight can abort and still land. Closing
cancels every task and waits a bounded time; a task that ignores its cancellation is named in
the log instead of hanging the close.
"""

from __future__ import annotations

import asyncio
import logging
from collections.abc import Coroutine, Iterable
from dataclasses import dataclass
from types import TracebackType

log = logging.getLogger(__name__)

#: wall seconds ``aclose`` waits for cancelled tasks to end
CLOSE_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class TaskFailure:
    """The first task of an owner that raised: its name and what it raised."""

    owner: str
    task: str
    error: BaseException


class TaskFailed(Exception):
    """A background task crashed; ``failure`` says which and with what."""

    def __init__(self, failure: TaskFailure) -> None:
        super().__init__(f"{failure.owner} task {failure.task} failed: {failure.error!r}")
        self.failure = failure


class TaskOwner:
    """``async with TaskOwner("fleet") as tasks``: ``tasks.spawn(name, coro)`` while inside."""

    def __init__(self, name: str, close_timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        self.name = name
        self.close_timeout_s = close_timeout_s
        self.failure: TaskFailure | None = None
        self._group: asyncio.TaskGroup | None = None
        self._running: set[asyncio.Task[None]] = set()
        self._raised = False  # check() raises once; later crashes are only logged

    async def open(self) -> TaskOwner:
        if self._group is None:
            group = asyncio.TaskGroup()
            await group.__aenter__()
            self._group = group
        return self

    @property
    def is_open(self) -> bool:
        return self._group is not None

    @property
    def running(self) -> int:
        """Tasks not finished yet (a soak checks the count stays flat)."""
        return len(self._running)

    def spawn(self, name: str, coro: Coroutine[object, object, None]) -> asyncio.Task[None]:
        """Run ``coro`` as a task of this owner; its crash becomes ``failure``."""
        if self._group is None:
            coro.close()
            raise RuntimeError(f"{self.name}: task {name!r} started while the owner is closed")
        task = self._group.create_task(self._guarded(name, coro), name=name)
        self._running.add(task)

        def finished(task: asyncio.Task[None]) -> None:
            self._running.discard(task)
            coro.close()  # a task cancelled before its first step never started ``coro``

        task.add_done_callback(finished)
        return task

    def check(self) -> None:
        """Raise ``TaskFailed`` once after a task crashed (the caller's abort then goes on)."""
        if self.failure is not None and not self._raised:
            self._raised = True
            raise TaskFailed(self.failure)

    async def cancel(self, tasks: Iterable[asyncio.Task[None] | None]) -> bool:
        """Cancel ``tasks`` (a part closing before its owner) and wait for them, at most
        ``close_timeout_s``; False (and the stuck ones named in the log) if some did not end."""
        pending = {t for t in tasks if t is not None and not t.done()}
        for task in pending:
            task.cancel()
        if not pending:
            return True
        _, stuck = await asyncio.wait(pending, timeout=self.close_timeout_s)
        if stuck:
            names = ", ".join(sorted(t.get_name() for t in stuck))
            log.error("%s: tasks did not stop when cancelled: %s", self.name, names)
        return not stuck

    async def aclose(self) -> None:
        """Cancel every task and wait for them, bounded; safe twice. With a stuck task the
        group is left unexited rather than hang the caller's shutdown."""
        group, self._group = self._group, None
        if group is not None and await self.cancel(list(self._running)):
            await group.__aexit__(None, None, None)

    async def __aenter__(self) -> TaskOwner:
        return await self.open()

    async def __aexit__(
        self,
        et: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.aclose()

    async def _guarded(self, name: str, coro: Coroutine[object, object, None]) -> None:
        try:
            await coro
        except Exception as exc:
            log.error("%s: task %s failed", self.name, name, exc_info=exc)
            if self.failure is None:
                self.failure = TaskFailure(self.name, name, exc)
