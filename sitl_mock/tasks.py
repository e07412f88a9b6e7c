"""The owner of the mock's asyncio tasks: one ``asyncio.TaskGroup`` opened when the mock
(``MockFleet``, ``Attachment``) is entered and closed when it is left.

A task that crashes is logged and makes the group cancel the task that entered the mock (a
test, ``sitl-mock``'s serve, ``swarmctl fly``); leaving then raises ``MockCrashed``, so a dead
tick loop ends the run with an error instead of leaving vehicles silently frozen.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable, Coroutine
from types import TracebackType

_log = logging.getLogger("sitl_mock")


class MockCrashed(RuntimeError):
    """A task of the mock died with an exception (the cause is chained)."""


class OwnedTasks:
    """Start tasks only between ``open`` and ``close``; ``close`` cancels and awaits them all.

    ``on_crash(task_name, exc)`` is called before a crash propagates (the mock's own log).
    """

    def __init__(self, on_crash: Callable[[str, BaseException], None] | None = None) -> None:
        self._on_crash = on_crash
        self._exit: contextlib.AsyncExitStack | None = None
        self._group: asyncio.TaskGroup | None = None
        self._tasks: list[asyncio.Task[None]] = []

    async def open(self) -> None:
        """Open the group in the calling task (which the group cancels on a crash)."""
        self._exit = contextlib.AsyncExitStack()
        self._group = await self._exit.enter_async_context(asyncio.TaskGroup())

    def start(self, coro: Coroutine[object, object, None], name: str) -> asyncio.Task[None]:
        """Run ``coro`` as a task of the group."""
        if self._group is None:
            coro.close()
            raise RuntimeError(f"{name}: the mock's tasks are not open")
        task = self._group.create_task(self._guarded(coro, name), name=name)
        self._tasks.append(task)
        return task

    @property
    def running(self) -> bool:
        """True while every task started is still running."""
        return bool(self._tasks) and not any(t.done() for t in self._tasks)

    async def close(
        self,
        exc_type: type[BaseException] | None = None,
        exc: BaseException | None = None,
        tb: TracebackType | None = None,
    ) -> None:
        """Cancel every task and wait for them; raise ``MockCrashed`` if one had crashed.
        Pass the exception leaving the owner's ``async with``: the group's cancellation of the
        owner after a crash arrives as a CancelledError and becomes ``MockCrashed``."""
        exit_stack, self._exit, self._group = self._exit, None, None
        if exit_stack is None:
            return
        for task in self._tasks:
            task.cancel()
        self._tasks = []
        if not isinstance(exc, asyncio.CancelledError):
            # the owner's own error (a failed assertion, Ctrl-C) goes on unchanged after the
            # tasks are stopped; only the cancellation a crash caused is the group's business
            exc_type, exc, tb = None, None, None
        try:
            await exit_stack.__aexit__(exc_type, exc, tb)
        except BaseExceptionGroup as group:
            crashes = [e for e in group.exceptions if not isinstance(e, asyncio.CancelledError)]
            if not crashes:
                raise
            raise MockCrashed(f"a task of the mock crashed: {crashes[0]!r}") from crashes[0]

    async def _guarded(self, coro: Coroutine[object, object, None], name: str) -> None:
        try:
            await coro
        except Exception as exc:
            _log.exception("sitl_mock task %r crashed", name)
            if self._on_crash is not None:
                self._on_crash(name, exc)
            raise
