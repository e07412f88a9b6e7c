"""MinPos (Bautin et al. 2012): a UAV ranks its candidate frontiers by its position among the
UAVs (how many other UAVs are closer to the frontier by path), then by distance, and takes the
first: UAVs spread out without explicit assignment."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class MinPosParams:
    """MinPos parameters."""

    candidates: int = 16
    """Nearest reachable frontiers considered per choice (0 = all)."""
    slack_steps: int = 8
    """Only frontiers at most this many steps farther than the nearest one (-1 = any)."""

    def __post_init__(self) -> None:
        require(self.candidates >= 0, "candidates", "must be >= 0")
        require(self.slack_steps >= -1, "slack_steps", "must be >= -1")


class MinPos(FrontierPlanner):
    name = "minpos"
    draws_from_seed = False

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        belief = view.belief
        cols = belief.shape[1]
        rank = {g[0]: 0 for g in goals}
        mine = {g[0]: g[1] for g in goals}
        cells = {g: divmod(g, cols) for g in mine}
        for other in view.order:
            if other == agent:
                continue
            pos = view.positions[other]
            # the other UAV's distance to f (to a cell next to f) is at least the Chebyshev
            # distance minus one: only the frontiers that bound does not rule out are searched
            wanted = {
                g
                for g, (r, c) in cells.items()
                if max(abs(r - pos[0]), abs(c - pos[1])) - 1 < mine[g]
            }
            if not wanted:
                continue
            reach = max(mine[g] for g in wanted) - 1  # only strictly closer UAVs count
            start = belief.graph.index(pos)
            tree = belief.paths.search([start], wanted, len(wanted), max_dist=reach)
            for f, d, _ in tree.goals:
                if d < mine[f]:
                    rank[f] += 1
        best = min(range(len(goals)), key=lambda i: (rank[goals[i][0]], goals[i][1]))
        return best
