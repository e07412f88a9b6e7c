"""What a planner may read of the engine: a read-only snapshot handed to every call."""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from swarmctl.planning.belief import BeliefMap
from swarmctl.wire.grid import Cell


class PlannerView(NamedTuple):
    """The engine's state at one decision (Eq. 18's observation, for every live agent).

    Immutable; a named tuple because the engine builds two per joint step and a frozen
    dataclass costs several times as much to build.

    Attributes:
        belief: the shared map (planners may only add to ``belief.blacklist``).
        order: live agents in fleet order (the priority of reservations).
        positions: cell of every live agent.
        found_victims: victim cell -> (agent, step) found so far.
        n_victims: victims in the mission (the hidden part of the state, Eq. 16).
        step: joint steps done.
        refused: agents whose last proposal was refused (occupied next cell).
        collided: agents whose last move was not executed by the truth (wall).
    """

    belief: BeliefMap
    order: tuple[str, ...]
    positions: Mapping[str, Cell]
    found_victims: Mapping[Cell, tuple[str, int]]
    n_victims: int
    step: int
    refused: frozenset[str] = frozenset()
    collided: frozenset[str] = frozenset()

    def others(self, agent: str) -> list[Cell]:
        """Cells of the other live agents (relative positions of Eq. 18)."""
        return [c for a, c in self.positions.items() if a != agent]
