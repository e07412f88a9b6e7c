"""Targets and routes, shared by every frontier-driven planner.

A UAV keeps its target frontier cell and the BFS path to the cell it is observed from (the
approach cell, edge-adjacent to it) until the target stops being a frontier (it was seen), is
blacklisted, or the next step is no longer admissible: hysteresis, so no planner oscillates.
A refused move (another UAV in the way) replans once around the other UAVs; a move the truth did
not execute (an unseen wall) blacklists the target.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from swarmctl.planning.paths import SearchResult
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import Cell

#: (frontier cell, path distance to its approach cell, approach cell), flat indices
Goal = tuple[int, int, int]
#: picks one of the offered goals (index into the list) or None to hold
Chooser = Callable[[str, PlannerView, Sequence[Goal]], "int | None"]


@dataclass
class Route:
    target: int
    path: list[int]  # cells still to enter, the last one being the approach cell


class Navigator:
    """Routes of all agents of one planner."""

    def __init__(self) -> None:
        self.routes: dict[str, Route] = {}

    def reset(self) -> None:
        self.routes.clear()

    def drop(self, agent: str) -> None:
        self.routes.pop(agent, None)

    def target_of(self, view_cols: int, agent: str) -> Cell | None:
        route = self.routes.get(agent)
        return None if route is None else divmod(route.target, view_cols)

    def route_of(self, agent: str) -> tuple[int, list[int]] | None:
        route = self.routes.get(agent)
        return None if route is None else (route.target, route.path)

    def other_targets(self, agent: str) -> list[int]:
        return [r.target for a, r in self.routes.items() if a != agent]

    def search(
        self, view: PlannerView, agent: str, k: int, slack: int = -1, avoid_others: bool = False
    ) -> SearchResult:
        """Nearest ``k`` (0 = all) reachable, non-blacklisted frontiers of ``agent``, no farther
        than ``slack`` steps beyond the nearest (-1 = any distance)."""
        belief = view.belief
        graph = belief.graph
        avoid: frozenset[int] = frozenset()
        if avoid_others:
            avoid = frozenset(graph.index(c) for c in view.others(agent))
        start = graph.index(view.positions[agent])
        return belief.paths.search(
            [start],
            belief.frontier.cells,
            k,
            avoid,
            belief.blacklist,
            slack=slack,
            goals_key=belief.frontier_key,
        )

    def _follow(self, agent: str, view: PlannerView) -> int | None:
        route = self.routes.get(agent)
        if route is None:
            return None
        belief = view.belief
        pos = view.positions[agent]
        here = belief.graph.index(pos)
        if route.path and route.path[0] == here:
            route.path.pop(0)
        ok = (
            route.path
            and route.target in belief.frontier.cells
            and route.target not in belief.blacklist
            and belief.move_allowed(pos, belief.graph.cell(route.path[0]))
        )
        if not ok:
            del self.routes[agent]
            return None
        return route.path[0]

    def next_cell(
        self, agent: str, view: PlannerView, choose: Chooser, k: int, slack: int = -1
    ) -> Cell:
        """The next cell toward the agent's target, choosing a new target when needed (hold
        when no reachable frontier is left)."""
        belief = view.belief
        pos = view.positions[agent]
        if agent in view.collided:
            route = self.routes.pop(agent, None)
            if route is not None:
                belief.blacklist.add(route.target)
        refused = agent in view.refused
        if refused:
            self.routes.pop(agent, None)
        nxt = self._follow(agent, view)
        if nxt is None:
            result = self.search(view, agent, k, slack, avoid_others=refused)
            goals = result.goals
            if not goals:
                return pos
            pick = choose(agent, view, goals)
            if pick is None:
                return pos
            goal = goals[pick]
            path = result.path_to(goal[2])
            self.routes[agent] = Route(goal[0], path)
            nxt = path[0]
        return belief.graph.cell(nxt)
