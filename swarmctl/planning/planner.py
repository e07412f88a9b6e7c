"""The planner interface the engine drives (one object plans for the whole fleet)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from swarmctl.errors import UserError
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import Cell


class Planner:
    """Base class: propose one action (``grid.ACTIONS`` index) per live agent.

    The engine enforces admissibility and reservations, so a planner may propose anything; a
    learning planner gets its rewards through :meth:`learn`.
    """

    name = "planner"
    #: the decisions depend on the seed (a random draw somewhere); False: the same for every
    #: seed, so ``bench`` computes one run of it per scenario and repeats it for the others
    #: (tests/bench/test_seed_free.py checks each planner declared so against two seeds)
    draws_from_seed = True

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        """Called by the engine before the first decision of a mission."""

    def propose(self, view: PlannerView) -> dict[str, int]:
        raise NotImplementedError

    def learn(
        self, view: PlannerView, rewards: Mapping[str, float], terminal: frozenset[str]
    ) -> None:
        """Rewards (Eq. 20) of the last joint step, ``view`` being the state after it."""

    def remove(self, agent: str) -> None:
        """The agent left the fleet (failed or link lost): release what it held."""

    def target_of(self, agent: str) -> Cell | None:
        """The frontier cell the agent is heading for, if any (live view, debrief)."""
        return None

    def route_of(self, agent: str) -> tuple[int, list[int]] | None:
        """``(target, path)`` in flat cells the agent follows, if any: the engine uses it as a
        cheap proof that a frontier is still reachable."""
        return None

    def save(self, path: str | Path) -> None:
        """Write the learned tables (.npz); only learning planners have any."""
        raise UserError(f"planner.qtable_out: algorithm {self.name!r} learns no Q-table")

    def load(self, path: str | Path) -> None:
        """Continue from tables saved by :meth:`save` (learning carried across missions)."""
        raise UserError(f"planner.qtable_in: algorithm {self.name!r} learns no Q-table")
