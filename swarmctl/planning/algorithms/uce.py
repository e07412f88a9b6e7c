"""Utility-based cooperative exploration (Simmons et al. 2000; Burgard et al. 2000): a UAV that
needs a target takes, among its nearest candidate frontiers, the one maximising
``utility - beta * cost``: utility = unknown cells it would see there that the other UAVs'
targets will not already show (greedy sequential assignment: UAVs already holding targets
were assigned first), cost = path steps."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.scoring import costs, footprint_radius, information_gains
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class UCEParams:
    """UCE parameters."""

    beta: float = 1.0
    """Weight of path cost (steps) against utility (cells)."""
    candidates: int = 16
    """Nearest reachable frontiers considered per choice (0 = all)."""
    slack_steps: int = 8
    """Only frontiers at most this many steps farther than the nearest one (-1 = any)."""

    def __post_init__(self) -> None:
        require(self.beta >= 0, "beta", "must be >= 0")
        require(self.candidates >= 0, "candidates", "must be >= 0")
        require(self.slack_steps >= -1, "slack_steps", "must be >= -1")


class UCE(FrontierPlanner):
    name = "uce"
    draws_from_seed = False

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        belief = view.belief
        radius = footprint_radius(belief)
        utility = information_gains(
            belief, [g[0] for g in goals], radius, self.nav.other_targets(agent)
        )
        return int(np.argmax(utility - self.params.beta * costs(goals)))
