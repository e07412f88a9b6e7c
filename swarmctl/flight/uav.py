"""One fleet entry as the mission loop tracks it, its states, and the abort the loop raises."""

from __future__ import annotations

import asyncio
import enum
from dataclasses import dataclass, field

from swarmctl.fleet.vehicle import Vehicle
from swarmctl.flight.perception import PerceptionDecoder
from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import Observation


class MissionAborted(Exception):
    """The mission cannot go on (a vehicle refused preflight); the message says why."""


class UavState(enum.StrEnum):
    """Where a UAV is in the flight; the values are the ``state`` event's strings
    (docs/records.md)."""

    CONNECTING = "connecting"
    PREFLIGHT = "preflight"
    ARMED = "armed"
    TAKEOFF = "takeoff"
    SEARCHING = "searching"
    RETURNING = "returning"
    LANDING = "landing"
    LANDED = "landed"
    LOST = "lost"
    FAILED = "failed"


#: states in which the UAV is in the air under the controller's setpoints
FLYING = frozenset({UavState.SEARCHING, UavState.RETURNING, UavState.LOST})
#: states from which no landing is started again
DOWN_OR_GOING = frozenset({UavState.LANDING, UavState.LANDED, UavState.FAILED})


@dataclass(frozen=True)
class Fail:
    """Pending engine change: the UAV leaves the search (``engine.fail``) for ``reason``."""

    reason: str


@dataclass(frozen=True)
class Lose:
    """Pending engine change: the UAV's link is lost (``engine.lose``)."""


#: an engine change decided during a joint step, applied between steps
PendingChange = Fail | Lose


@dataclass
class Uav:
    """One fleet entry during the flight."""

    id: str
    start: Cell
    vehicle: Vehicle
    decoder: PerceptionDecoder
    state: UavState = UavState.CONNECTING
    target: Cell | None = None
    move: tuple[tuple[float, float], tuple[float, float]] | None = None  # local NE start, target
    arrived: bool = False
    capture_after_us: int | None = None
    observation: Observation | None = None
    distance_m: float = 0.0
    last_ned: tuple[float, float, float] | None = None
    battery_level: str | None = None
    link_ok: bool = True
    failed: str | None = None
    statustext: str = ""
    waiting_for: str | None = None  # what preflight last said it waits for
    reengage: asyncio.Task[None] | None = None
    pending: list[PendingChange] = field(default_factory=list)  # applied between steps

    @property
    def flying(self) -> bool:
        return self.state in FLYING
