"""IQL without GWO (the ablation): epsilon-greedy with a uniformly random admissible action as
the exploratory move; greedy ties follow the nearest-frontier path so the map gets finished."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.learner import IQLParams, QLearningPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class PlainIQLParams(IQLParams):
    """IQL parameters (Q-learning and epsilon schedule)."""


class IQL(QLearningPlanner):
    name = "iql"
    candidates = 1

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        return 0

    def explore(self, agent: str, view: PlannerView, admissible: list[int], guide: int) -> int:
        return admissible[int(self.learning_rngs[agent].integers(len(admissible)))]
