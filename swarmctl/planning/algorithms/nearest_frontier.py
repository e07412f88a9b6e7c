"""Nearest frontier (Yamauchi 1998): every UAV heads for its closest reachable frontier by path
length, with no coordination (UAVs share only the map)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class NearestFrontierParams:
    """Nearest frontier has no parameters."""


class NearestFrontier(FrontierPlanner):
    name = "nearest-frontier"
    draws_from_seed = False
    candidates = 1

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        return 0
