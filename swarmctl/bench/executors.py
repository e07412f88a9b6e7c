"""Where independent runs execute: this machine's process pool or a Ray cluster (docs/sweep.md).

Every task is a module-level function and its arguments; results come back as they finish,
tagged with the task's index, and callers put them back in order, so the numbers do not depend
on the executor, the number of workers or which run finished first. Ray is optional
(``pip install 'swarmctl[cluster]'``) and imported only when asked for.
"""

from __future__ import annotations

import signal
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from swarmctl.errors import UserError

EXECUTORS = ("local", "ray")

Task = tuple[Callable[..., Any], tuple[Any, ...]]


def _worker_init() -> None:
    """Ctrl-C ends a worker at once (instead of raising into its current run and going on
    with the queued ones), so an interrupted run stops promptly."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


class LocalExecutor:
    """``jobs`` worker processes on this machine (1 = in this process, no pool)."""

    name = "local"

    def __init__(self, jobs: int = 1) -> None:
        if jobs < 1:
            raise UserError(f"--jobs: must be at least 1, got {jobs}")
        self.jobs = jobs

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        """``(index, result)`` of every task, in completion order."""
        if self.jobs <= 1:
            for i, (fn, args) in enumerate(tasks):
                yield i, fn(*args)
            return
        with ProcessPoolExecutor(max_workers=self.jobs, initializer=_worker_init) as pool:
            futures = {pool.submit(fn, *args): i for i, (fn, args) in enumerate(tasks)}
            try:
                for future in as_completed(futures):
                    yield futures[future], future.result()
            except BaseException:  # Ctrl-C, a failed run or a caller that stopped early
                pool.shutdown(wait=False, cancel_futures=True)
                raise

    def close(self) -> None:
        """Nothing outlives :meth:`run`."""


class RayExecutor:
    """Tasks as Ray tasks on the cluster at ``address`` (``auto`` = the running cluster;
    ``local`` = start one on this machine, on 127.0.0.1, for this process only)."""

    name = "ray"

    def __init__(self, address: str = "auto", num_cpus: int | None = None) -> None:
        try:
            import ray
        except ModuleNotFoundError:
            raise UserError(
                "--executor ray: Ray is not installed (pip install 'swarmctl[cluster]')"
            ) from None
        self._ray = ray
        self._owned = not ray.is_initialized()
        if self._owned:
            kwargs: dict[str, Any] = {
                "include_dashboard": False,
                "log_to_driver": False,
                "configure_logging": False,
            }
            if address == "local":
                kwargs.update(address="local", _node_ip_address="127.0.0.1", num_cpus=num_cpus)
            else:
                kwargs["address"] = address
            try:
                ray.init(**kwargs)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                raise UserError(
                    f"--address {address}: cannot reach a Ray cluster ({first})"
                ) from None
        self._remote: dict[Callable[..., Any], Any] = {}

    def run(self, tasks: Sequence[Task]) -> Iterator[tuple[int, Any]]:
        """``(index, result)`` of every task, in completion order."""
        ray = self._ray
        refs = {}
        for i, (fn, args) in enumerate(tasks):
            remote = self._remote.get(fn)
            if remote is None:
                remote = self._remote[fn] = ray.remote(fn)
            refs[remote.remote(*args)] = i
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    yield refs[ref], ray.get(ref)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise

    def close(self) -> None:
        """Shut down the Ray runtime this executor started (a cluster it joined stays up)."""
        if self._owned and self._ray.is_initialized():
            self._ray.shutdown()


def make_executor(
    name: str, jobs: int = 1, address: str | None = None
) -> LocalExecutor | RayExecutor:
    """The executor a command line asked for (``--executor``, ``--jobs``, ``--address``)."""
    if name == "local":
        if address is not None:
            raise UserError("--address: only with --executor ray")
        return LocalExecutor(jobs)
    if name == "ray":
        return RayExecutor(address or "auto")
    raise UserError(f"--executor: unknown executor {name!r} (known: {', '.join(EXECUTORS)})")
