"""Coordinated exploration: the whole fleet's targets are assigned jointly on the shared belief
every decision (:mod:`swarmctl.planning.coordination`); each UAV follows its BFS route to the
assigned frontier cell with the navigator the other frontier planners use."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from swarmctl.planning.coordination import CoordinationParams, Coordinator
from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.navigation import Goal
from swarmctl.planning.view import PlannerView


@dataclass(frozen=True)
class CoordinatedParams(CoordinationParams):
    """Parameters of the fleet-wide assignment."""

    def __post_init__(self) -> None:
        self.check()


class Coordinated(FrontierPlanner):
    name = "coordinated"
    draws_from_seed = False
    candidates = 0
    slack = -1

    def __init__(self, params: CoordinatedParams, seed: int) -> None:
        super().__init__(params, seed)
        self.coordinator = Coordinator(params)

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        super().reset(shape, agents, n_victims)
        self.coordinator.reset()

    def propose(self, view: PlannerView) -> dict[str, int]:
        self.coordinator.assign(view, self.nav)
        return super().propose(view)

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        return self.coordinator.choose(agent, goals)
