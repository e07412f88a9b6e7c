"""The common skeleton of frontier-driven planners: each agent follows its route and, when it
needs a new target, the concrete planner picks one of its nearest reachable frontiers."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from swarmctl.planning.navigation import Goal, Navigator
from swarmctl.planning.planner import Planner
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import Cell, action_between


class FrontierPlanner(Planner):
    """Subclasses implement :meth:`choose`; the ``candidates`` nearest frontiers (0 = all) no
    more than ``slack`` steps beyond the nearest one are offered.

    ``params.candidates`` and ``params.slack_steps`` set those when the parameters have them;
    ``rngs`` holds one generator per agent, seeded ``[seed, agent index]`` at every reset.
    """

    candidates = 0
    slack = -1  # candidates at most this many steps beyond the nearest (-1 = any)

    def __init__(self, params: Any, seed: int) -> None:
        self.params = params
        self.seed = seed
        self.candidates = getattr(params, "candidates", self.candidates)
        self.slack = getattr(params, "slack_steps", self.slack)
        self.rngs: dict[str, np.random.Generator] = {}
        self.nav = Navigator()
        self._cols = 1

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        self.nav.reset()
        self._cols = shape[1]
        self.rngs = {a: np.random.default_rng([self.seed, i]) for i, a in enumerate(agents)}

    def choose(self, agent: str, view: PlannerView, goals: Sequence[Goal]) -> int | None:
        raise NotImplementedError

    def propose(self, view: PlannerView) -> dict[str, int]:
        out = {}
        for agent in view.order:
            here = view.positions[agent]
            nxt = self.nav.next_cell(agent, view, self.choose, self.candidates, self.slack)
            out[agent] = action_between(here, nxt)
        return out

    def remove(self, agent: str) -> None:
        self.nav.drop(agent)

    def route_of(self, agent: str) -> tuple[int, list[int]] | None:
        return self.nav.route_of(agent)

    def target_of(self, agent: str) -> Cell | None:
        return self.nav.target_of(self._cols, agent)
