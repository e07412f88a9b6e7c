"""Coordinated multi-robot exploration (Burgard et al. 2005): every frontier starts with
utility 1; a target already assigned to another UAV at distance ``d`` discounts it by
``1 - P(d)``, ``P(d) = 1 - d / radius`` within ``radius`` (sensor-range based), and the UAV takes
the candidate maximising ``U - beta * V`` with ``V`` the path cost normalised by the largest
candidate cost."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.scoring import costs, footprint_radius, positions
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class CMEParams:
    """CME parameters."""

    beta: float = 1.0
    """Weight of the normalised path cost against the discounted utility."""
    radius_cells: float | None = None
    """Discount radius around assigned targets (None = 2 x sensor footprint + 1 cells)."""
    candidates: int = 16
    """Nearest reachable frontiers considered per choice (0 = all)."""
    slack_steps: int = 8
    """Only frontiers at most this many steps farther than the nearest one (-1 = any)."""

    def __post_init__(self) -> None:
        require(self.beta >= 0, "beta", "must be >= 0")
        require(self.radius_cells is None or self.radius_cells > 0, "radius_cells", "must be > 0")
        require(self.candidates >= 0, "candidates", "must be >= 0")
        require(self.slack_steps >= -1, "slack_steps", "must be >= -1")


def discounted_utility(points: np.ndarray, assigned: np.ndarray, radius: float) -> np.ndarray:
    """Burgard's utility: ``prod over assigned t' of (1 - P(|t - t'|))``.

    All pairs at once (one numpy call per step instead of one per assigned target: a UAV
    choosing among 16 candidates with 7 other targets paid more in calls than in arithmetic);
    the product runs over the assigned targets in their order, as the loop it replaces did."""
    if assigned.shape[0] == 0:
        return np.ones(points.shape[0])
    d = np.sqrt(((points[None, :, :] - assigned[:, None, :]) ** 2).sum(axis=2))
    return (1.0 - np.clip(1.0 - d / radius, 0.0, None)).prod(axis=0)


class CME(FrontierPlanner):
    name = "cme"
    draws_from_seed = False

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        belief = view.belief
        radius = self.params.radius_cells or 2.0 * footprint_radius(belief) + 1.0
        pts = positions(belief, (g[0] for g in goals))
        assigned = positions(belief, self.nav.other_targets(agent))
        u = discounted_utility(pts, assigned, radius)
        c = costs(goals)
        v = c / max(1.0, float(c.max()))
        return int(np.argmax(u - self.params.beta * v))
