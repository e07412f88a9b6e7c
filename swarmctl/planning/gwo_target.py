"""Our reading of "GWO-guided exploration" (PAPER-NOTES, left open): a GWO over target points.

Candidates are the UAV's nearest reachable frontier cells. Fitness of a frontier ``f`` for UAV
``p``::

    F(f) = w_gain * gain(f) - w_cost * steps(p, f) - w_crowd * crowd(f)

with ``gain`` the unknown cells of the sensor footprint around ``f``, ``steps`` the path length
to its approach cell, and ``crowd`` the proximity (``1 - d / crowd_radius``, summed) of the other
UAVs and of their targets. Wolves start on random candidates; each GWO move (Eq. 9-11) yields a
point that snaps to the nearest candidate (the "best reachable frontier near it"); the final
alpha is the target. Used by ``gwo`` (no learning) and ``gwo-iql`` (as its exploratory move and
as the tie-break of its greedy move).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarmctl.planning.grey_wolf import optimize
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.scoring import (
    costs,
    crowding,
    footprint_radius,
    information_gains,
    positions,
)
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class GWOTargetParams:
    """Parameters of the GWO target search (shared by gwo and gwo-iql)."""

    wolves: int = 6
    """Pack size (search agents per GWO run)."""
    iterations: int = 6
    """GWO iterations per target choice (``a`` falls from 2 to 0 over them)."""
    candidates: int = 16
    """Nearest reachable frontiers the pack searches over."""
    slack_steps: int = 8
    """Only frontiers at most this many steps farther than the nearest one (-1 = any)."""
    w_gain: float = 0.5
    """Weight of information gain (unknown cells around the frontier)."""
    w_cost: float = 1.0
    """Weight of path steps to the frontier."""
    w_crowd: float = 4.0
    """Weight of the crowding by other UAVs and their targets."""
    crowd_radius_cells: float = 6.0
    """Distance (cells) within which another UAV or its target crowds a frontier."""

    def check(self) -> None:
        require(self.wolves >= 1, "wolves", "must be >= 1")
        require(self.iterations >= 0, "iterations", "must be >= 0")
        require(self.candidates >= 1, "candidates", "must be >= 1")
        require(self.slack_steps >= -1, "slack_steps", "must be >= -1")
        require(self.crowd_radius_cells > 0, "crowd_radius_cells", "must be > 0")
        for key in ("w_gain", "w_cost", "w_crowd"):
            require(getattr(self, key) >= 0, key, "must be >= 0")


def fitness(
    p: GWOTargetParams,
    view: PlannerView,
    agent: str,
    goals: Sequence[Goal],
    targets: list[int],
    pts: np.ndarray,
) -> np.ndarray:
    """``F(f)`` of every candidate (see module docstring); ``pts`` are their (row, col)."""
    belief = view.belief
    radius = footprint_radius(belief)
    gain = information_gains(belief, [g[0] for g in goals], radius)
    others = [belief.graph.index(c) for c in view.others(agent)] + targets
    crowd = crowding(pts, positions(belief, others), p.crowd_radius_cells)
    return p.w_gain * gain - p.w_cost * costs(goals) - p.w_crowd * crowd


def choose_gwo(
    p: GWOTargetParams,
    view: PlannerView,
    agent: str,
    goals: Sequence[Goal],
    targets: list[int],
    rng: np.random.Generator,
) -> int:
    """Index of the goal the GWO pack settles on."""
    if len(goals) == 1:
        return 0
    pts = positions(view.belief, (g[0] for g in goals))
    f = fitness(p, view, agent, goals, targets, pts)

    def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d2 = ((x[:, None, :] - pts[None, :, :]) ** 2).sum(axis=2)
        idx = d2.argmin(axis=1)
        return pts[idx], f[idx]

    start = rng.choice(len(goals), size=min(p.wolves, len(goals)), replace=False)
    result = optimize(evaluate, pts[start], p.iterations, rng, ceiling=float(f.max()))
    return int(np.flatnonzero((pts == result.best).all(axis=1))[0])
