"""GWO-guided IQL (the paper, Alg. 1): the independent Q-learner whose exploratory action is the
first step toward the target found by the GWO target search, which also breaks greedy ties."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.gwo_target import GWOTargetParams, choose_gwo
from swarmctl.planning.learner import IQLParams, QLearningPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class GWOIQLParams(IQLParams, GWOTargetParams):
    """Q-learning parameters plus the GWO target search parameters."""

    def __post_init__(self) -> None:
        self.check()


class GWOIQL(QLearningPlanner):
    name = "gwo-iql"

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        targets = self.nav.other_targets(agent)
        return choose_gwo(self.params, view, agent, goals, targets, self.rngs[agent])

    def explore(self, agent: str, admissible: list[int], guide: int) -> int:
        return guide
