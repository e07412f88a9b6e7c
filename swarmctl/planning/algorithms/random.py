"""Random search. Default ``mode: frontier``: a uniformly random reachable frontier, among those
at most ``slack_steps`` (2) farther than the nearest, is chosen and followed by the shortest
path until seen (random frontier search; drawing among all reachable frontiers oscillates
between the branches of a maze and exhausts the battery on every paper map). ``mode: walk`` is the
pure random walk over admissible moves (the issue's literal wording), which on a maze needs of
the order of n^2 steps, far from the paper's random-search numbers; see docs/algorithms.md."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import N_ACTIONS, apply_action


@dataclass(frozen=True)
class RandomParams:
    """Random search parameters."""

    mode: str = "frontier"
    """``frontier`` (random reachable frontier target) or ``walk`` (random admissible moves)."""
    candidates: int = 0
    """frontier mode: draw among at most this many nearest reachable frontiers (0 = all)."""
    slack_steps: int = 2
    """frontier mode: only frontiers at most this many steps farther than the nearest one
    (-1 = every reachable frontier)."""

    def __post_init__(self) -> None:
        require(
            self.mode in ("frontier", "walk"),
            "mode",
            f"expected frontier or walk, got {self.mode!r}",
        )


class RandomSearch(FrontierPlanner):
    name = "random"

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        return int(self.rngs[agent].integers(len(goals)))

    def propose(self, view: PlannerView) -> dict[str, int]:
        if self.params.mode == "frontier":
            return super().propose(view)
        out = {}
        for agent in view.order:
            here = view.positions[agent]
            moves = [
                a
                for a in range(1, N_ACTIONS)
                if view.belief.move_allowed(here, apply_action(here, a))
            ]
            out[agent] = int(self.rngs[agent].choice(moves)) if moves else 0
        return out
