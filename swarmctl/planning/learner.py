"""The independent Q-learner shared by ``iql`` and ``gwo-iql`` (Alg. 1).

Each UAV has its own :class:`~swarmctl.planning.qtable.QTable`. Per decision: with probability
epsilon (linear schedule over the UAV's own steps, carried in saved tables) take the exploratory
action, otherwise the greedy one: ``argmax_a Q(s, a)`` over admissible actions (known free, no
cut corner, not a cell another UAV occupies: Eq. 18's relative positions), ties broken toward the
guide route (the frontier path the navigator keeps). The exploratory action is what tells the
variants apart: a uniformly random admissible action (``iql``) or the first step toward the GWO
target (``gwo-iql``).

The learner draws from its own stream per UAV (``[seed, agent index, LEARNING_STREAM]``: the
epsilon draw, greedy ties, iql's random action), apart from the guide's ``[seed, agent index]``
that the GWO search draws from, so ``gwo`` and ``gwo-iql`` see the same GWO draws and differ
only by what the learner does.

Unseen pairs start at ``q_init``, by default ``-eta / (1 - gamma)``: the value of stepping
forever with the step penalty, which is a fixed point of Eq. 21 for the plain -1 steps. So the
table changes only where something informative happened (a victim, a refused move, a failure)
and the greedy choice follows the guide elsewhere, instead of wandering to untried actions as
a zero-initialised table would.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarmctl.errors import UserError
from swarmctl.planning.frontier_planner import FrontierPlanner
from swarmctl.planning.params import require
from swarmctl.planning.qtable import QTable, load_tables, save_tables
from swarmctl.planning.reward import RewardParams
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import N_ACTIONS, action_between, apply_action

#: third word of the learner's seed: "lrn" in ASCII
LEARNING_STREAM = 0x6C726E


@dataclass(frozen=True)
class IQLParams:
    """Q-learning parameters (Eq. 21 and the epsilon-greedy schedule)."""

    alpha: float = 0.1
    """Learning rate."""
    gamma: float = 0.9
    """Discount factor."""
    epsilon_start: float = 0.2
    """Exploration probability at a UAV's first step."""
    epsilon_end: float = 0.02
    """Exploration probability after ``epsilon_decay_steps`` steps."""
    epsilon_decay_steps: int = 1000
    """Steps of a UAV over which epsilon falls linearly (counted across missions)."""
    q_init: float | None = None
    """Value of unseen state-action pairs (None = -eta / (1 - gamma))."""

    def check_learning(self) -> None:
        require(0 < self.alpha <= 1, "alpha", "must be in (0, 1]")
        require(0 <= self.gamma < 1, "gamma", "must be in [0, 1)")
        for key in ("epsilon_start", "epsilon_end"):
            require(0 <= getattr(self, key) <= 1, key, "must be in [0, 1]")
        require(self.epsilon_decay_steps >= 1, "epsilon_decay_steps", "must be >= 1")


class QLearningPlanner(FrontierPlanner):
    """IQL over the engine's view; subclasses choose targets and the exploratory action."""

    def __init__(self, params: IQLParams, seed: int) -> None:
        params.check_learning()
        super().__init__(params, seed)
        self.tables: dict[str, QTable] = {}
        self.steps: dict[str, int] = {}
        self.learning_rngs: dict[str, np.random.Generator] = {}
        self._last: dict[str, tuple[int, int]] = {}
        self._loaded: tuple[str, dict[str, np.ndarray], dict[str, int]] | None = None

    @property
    def q_init(self) -> float:
        p = self.params
        return p.q_init if p.q_init is not None else -RewardParams().step / (1.0 - p.gamma)

    def reset(self, shape: tuple[int, int], agents: tuple[str, ...], n_victims: int) -> None:
        super().reset(shape, agents, n_victims)
        self.learning_rngs = {
            a: np.random.default_rng([self.seed, i, LEARNING_STREAM]) for i, a in enumerate(agents)
        }
        n_cells = shape[0] * shape[1]
        self._last.clear()
        old = dict(self.tables)
        self.tables = {}
        for a in agents:
            table = QTable(n_cells, n_victims, self.q_init)
            if a in old and old[a].q.shape == table.q.shape:
                table.q = old[a].q  # learning carries over repeated missions of one planner
            self.tables[a] = table
            self.steps.setdefault(a, 0)
        if self._loaded is not None:
            path, qs, steps = self._loaded
            self._loaded = None
            for a, q in qs.items():
                if a in self.tables:
                    if q.shape != self.tables[a].q.shape:
                        raise UserError(
                            f"{path}: Q-table of {a} has shape {q.shape}, this mission needs "
                            f"{self.tables[a].q.shape} (another map or victim count)"
                        )
                    self.tables[a].q = q
                    self.steps[a] = steps.get(a, 0)

    def epsilon(self, agent: str) -> float:
        p = self.params
        frac = min(1.0, self.steps[agent] / p.epsilon_decay_steps)
        return p.epsilon_start + (p.epsilon_end - p.epsilon_start) * frac

    def explore(self, agent: str, view: PlannerView, admissible: list[int], guide: int) -> int:
        raise NotImplementedError

    def propose(self, view: PlannerView) -> dict[str, int]:
        belief = view.belief
        found = len(view.found_victims)
        out = {}
        for agent in view.order:
            here = view.positions[agent]
            guide = action_between(
                here, self.nav.next_cell(agent, view, self.choose, self.candidates, self.slack)
            )
            occupied = set(view.others(agent))
            admissible = [0]
            for a in range(1, N_ACTIONS):
                c = apply_action(here, a)
                if c not in occupied and belief.move_allowed(here, c):
                    admissible.append(a)
            table = self.tables[agent]
            s = table.state(belief.graph.index(here), found)
            rng = self.learning_rngs[agent]
            if rng.random() < self.epsilon(agent):
                action = self.explore(agent, view, admissible, guide)
            else:
                best = table.best_actions(s, admissible)
                action = guide if guide in best else best[int(rng.integers(len(best)))]
            self._last[agent] = (s, action)
            self.steps[agent] += 1
            out[agent] = action
        return out

    def learn(
        self, view: PlannerView, rewards: Mapping[str, float], terminal: frozenset[str]
    ) -> None:
        found = len(view.found_victims)
        p = self.params
        for agent, r in rewards.items():
            last = self._last.get(agent)
            if last is None:
                continue
            table = self.tables[agent]
            s_next = None
            if agent not in terminal:
                s_next = table.state(view.belief.graph.index(view.positions[agent]), found)
            table.update(last[0], last[1], r, s_next, p.alpha, p.gamma)

    def save(self, path: str | Path) -> None:
        save_tables(path, self.tables, self.steps)

    def load(self, path: str | Path) -> None:
        qs, steps = load_tables(path)
        self._loaded = (str(path), qs, steps)
