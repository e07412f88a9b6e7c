"""What one flight's parts share: the mission, the UAVs, the engine, the pacing and the records'
running figures, declared in one place and passed to each part explicitly."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from swarmctl.flight.feedforward import FeedForward
from swarmctl.flight.liveview import LiveView
from swarmctl.flight.options import FlyOptions, LoopTiming
from swarmctl.flight.tasks import FlightTasks
from swarmctl.flight.uav import Uav
from swarmctl.mission import Mission
from swarmctl.planning.engine import MissionEngine
from swarmctl.records import EventLog
from swarmctl.wire.grid import Cell

#: coverage milestones reported as events (percent of the mission map's reachable cells)
COVERAGE_MILESTONES = (25, 50, 75, 100)


@dataclass
class FlightState:
    """One flight, from preflight to the report.

    ``engine`` is None until preflight has every UAV's first scan; ``planning`` is the engine
    for the parts that only run after that."""

    mission: Mission
    options: FlyOptions
    speedup: float
    timing: LoopTiming
    records: Path
    events: EventLog
    uavs: dict[str, Uav]
    view: LiveView
    #: cells the fleet can observe from its starts: the 100 % of coverage
    reachable_cells: int
    feed_forward: FeedForward
    tasks: FlightTasks = field(default_factory=FlightTasks)
    engine: MissionEngine | None = None
    #: every event written, as written (the report is built from it)
    history: list[dict[str, object]] = field(default_factory=list)
    wall0: float = field(default_factory=time.monotonic)
    #: each UAV's boot time when the search started: mission time 0
    boot0: dict[str, float] = field(default_factory=dict)
    milestones: list[int] = field(default_factory=lambda: list(COVERAGE_MILESTONES))
    victims_seen: set[Cell] = field(default_factory=set)
    end_reason: str | None = None

    @property
    def planning(self) -> MissionEngine:
        if self.engine is None:
            raise RuntimeError("the planning engine starts at the end of preflight")
        return self.engine
