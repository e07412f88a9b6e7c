"""GWO-guided IQL (the paper, Alg. 1): the independent Q-learner whose exploratory action is the
first step toward the target found by the GWO target search, which also breaks greedy ties.

``guide: coordinated`` replaces that target by the fleet-wide assignment of the
``coordinated`` planner (:mod:`swarmctl.planning.coordination`), so that the paper's learner
can be measured with a strong guide; the default ``gwo`` is the paper's method.

``consult`` says when the guide is asked. ``per-target`` (default): when the UAV's route ends
(its target seen, refused, blacklisted), so an exploratory action is the next step of the
route the guide chose then. ``per-action``: Algorithm 1, line 6 read literally: every
exploratory action asks the guide again from where the UAV is (a new GWO search), and the UAV
takes the first step toward that answer, which becomes its route.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.coordination import CoordinationParams, Coordinator
from swarmctl.planning.gwo_target import GWOTargetParams, choose_gwo
from swarmctl.planning.learner import IQLParams, QLearningPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.params import require
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import action_between

GUIDES = ("gwo", "coordinated")
CONSULTS = ("per-target", "per-action")


@dataclass(frozen=True)
class GWOIQLParams(IQLParams, GWOTargetParams):
    """Q-learning parameters plus the guide: the GWO target search (default, the paper) or the
    coordinated assignment (with its default parameters)."""

    guide: str = "gwo"
    """``gwo`` (the paper) or ``coordinated`` (the coordinated planner's targets)."""
    consult: str = "per-target"
    """``per-target`` (the guide picks a target when the route ends) or ``per-action`` (it is
    asked again at every exploratory action, Algorithm 1 line 6)."""

    def __post_init__(self) -> None:
        self.check()
        require(self.guide in GUIDES, "guide", f"expected gwo or coordinated, got {self.guide!r}")
        require(
            self.consult in CONSULTS,
            "consult",
            f"expected per-target or per-action, got {self.consult!r}",
        )


class GWOIQL(QLearningPlanner):
    name = "gwo-iql"

    def __init__(self, params: GWOIQLParams, seed: int) -> None:
        super().__init__(params, seed)
        self.coordinator: Coordinator | None = None
        if params.guide == "coordinated":
            self.coordinator = Coordinator(CoordinationParams())
            self.candidates, self.slack = 0, -1  # the assigned target may be any frontier

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        super().reset(shape, agents, n_victims)
        if self.coordinator is not None:
            self.coordinator.reset()

    def propose(self, view: PlannerView) -> dict[str, int]:
        if self.coordinator is not None:
            self.coordinator.assign(view, self.nav)
        return super().propose(view)

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        if self.coordinator is not None:
            return self.coordinator.choose(agent, goals)
        targets = self.nav.other_targets(agent)
        return choose_gwo(self.params, view, agent, goals, targets, self.rngs[agent])

    def explore(self, agent: str, view: PlannerView, admissible: list[int], guide: int) -> int:
        if self.params.consult == "per-target":
            return guide
        self.nav.drop(agent)
        here = view.positions[agent]
        return action_between(
            here, self.nav.next_cell(agent, view, self.choose, self.candidates, self.slack)
        )
