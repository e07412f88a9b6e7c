"""GWO exploration without learning (the GWO + CME hybrid line): each UAV that needs a target
runs the GWO target search of :mod:`swarmctl.planning.gwo_target`, whose crowding term plays the
part of CME's utility discount around the other UAVs and their targets."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.gwo_target import GWOTargetParams, choose_gwo
from swarmctl.planning.navigation import Goal
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class GWOParams(GWOTargetParams):
    """GWO planner parameters (the GWO target search)."""

    def __post_init__(self) -> None:
        self.check()


class GWOPlanner(FrontierPlanner):
    name = "gwo"

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        targets = self.nav.other_targets(agent)
        return choose_gwo(self.params, view, agent, goals, targets, self.rngs[agent])
