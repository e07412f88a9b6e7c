"""The asyncio mission of ``swarmctl fly``: mission.yaml -> MAVLink setpoints (docs/fly.md).

Lock-step joint steps, like ``bench`` and the paper: every live UAV gets its next cell from
``MissionEngine.decide()``, flies there, and the first scan it publishes after arriving becomes
its Observation for ``engine.advance()``. With no faults and the same seed, fly therefore makes
exactly the decisions of ``simulate.run_mission`` (a test compares them).

One coroutine runs the mission and owns every wait: it polls the fleet at a fixed wall tick and
feeds each vehicle's setpoint watchdog on every iteration, so when it stalls, streaming stops and
the autopilots' own offboard-loss failsafes act. Faults (link loss, failures, battery) are read
from the vehicles' state on every tick and applied to the engine between steps."""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Awaitable
from pathlib import Path
from typing import Any, TypeVar

from swarmctl.feedforward import FeedForward
from swarmctl.flight.joint_step import JointSteps
from swarmctl.flight.options import FlyOptions, LoopTiming
from swarmctl.flight.preflight import Preflight
from swarmctl.flight.reactions import Reactions
from swarmctl.flight.recording import COVERAGE_MILESTONES, Recording, _stdout
from swarmctl.flight.tasks import FlightTasks
from swarmctl.flight.uav import MissionAborted, Uav
from swarmctl.grid import Cell
from swarmctl.liveview import LiveView
from swarmctl.perception import PerceptionDecoder
from swarmctl.records import EventLog

T = TypeVar("T")
log = logging.getLogger(__name__)


class MissionLoop(Preflight, JointSteps, Reactions, Recording):
    """Flies one mission with a connected fleet; ``run()`` returns the exit code."""

    def __init__(
        self,
        mission: Any,
        options: FlyOptions,
        speedup: float,
        timing: LoopTiming,
        records: Path,
        events: EventLog,
        vehicles: dict[str, Any],
    ) -> None:
        self.mission = mission
        self.options = options
        self.speedup = speedup
        self.timing = timing
        self.records = records
        self.events = events
        self.history: list[dict[str, Any]] = []
        shape = mission.world.shape
        self.uavs: dict[str, Uav] = {}
        for entry in mission.fleet:
            vehicle = vehicles[entry.id]
            uav = Uav(entry.id, tuple(entry.start), vehicle, None)  # type: ignore[arg-type]
            uav.decoder = PerceptionDecoder(
                entry.id, uav.start, mission.sensor, shape, on_bad=self._bad_packet
            )
            self.uavs[entry.id] = uav
        self.reachable_cells = int(
            mission.world.observable_cells(list(mission.starts.values()), mission.sensor).sum()
        )
        self.view = LiveView(options.out or _stdout(), tty=(options.tty if options.live else False))
        self.engine: Any = None
        self.feed_forward = FeedForward(mission.flight.speed_mps, options.feed_forward_taper_m)
        self._wall0 = time.monotonic()
        self._boot0: dict[str, float] = {}
        self._milestones: list[int] = list(COVERAGE_MILESTONES)
        self._victims_seen: set[Cell] = set()
        self._end_reason: str | None = None
        #: the side tasks of this flight (re-engage, land after critical); open while run() runs
        self.tasks = FlightTasks()

    async def run(self) -> int:
        """Preflight, search, homecoming and landing; records closed on every path."""
        code = 0
        try:
            async with self.tasks:  # cancels and awaits the side tasks on every path
                try:
                    await self._preflight()
                    await self._search()
                    await self._come_home()
                except asyncio.CancelledError:
                    self._end_reason = "interrupted"
                    code = 130
                    with contextlib.suppress(Exception, asyncio.CancelledError):
                        await asyncio.shield(self._emergency_land())
                    raise
                except MissionAborted as exc:
                    self._end_reason = self._end_reason or "aborted"
                    self.view.note(f"mission aborted: {exc}")
                    with contextlib.suppress(Exception):
                        await self._emergency_land()
                    code = 1
        finally:
            self._finish(code)
        return code

    async def _fed(self, aw: Awaitable[T]) -> T:
        """Await ``aw`` while the loop keeps ticking (watchdogs fed, faults watched)."""
        task = asyncio.ensure_future(aw)
        try:
            while True:
                self._tick()
                done, _ = await asyncio.wait({task}, timeout=self.timing.tick_s * 4)
                if done:
                    return task.result()
        finally:
            if not task.done():
                task.cancel()
