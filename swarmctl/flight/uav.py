"""One fleet entry as the mission loop tracks it, and the abort the loop raises."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass, field
from typing import Any

from swarmctl.grid import Cell
from swarmctl.perception import PerceptionDecoder
from swarmctl.sensor import Observation


class MissionAborted(Exception):
    """The mission cannot go on (a vehicle refused preflight); the message says why."""


@dataclass
class Uav:
    """One fleet entry during the flight."""

    id: str
    start: Cell
    vehicle: Any
    decoder: PerceptionDecoder
    state: str = "connecting"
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
    pending: list[str] = field(default_factory=list)  # engine changes to apply between steps

    @property
    def flying(self) -> bool:
        return self.state in ("searching", "returning", "lost")
