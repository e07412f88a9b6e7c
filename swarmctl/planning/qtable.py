"""Tabular Q-learning (Eq. 8 / 21), one table per UAV (independent Q-learning, 3.6).

State (Eq. 15-17): the UAV's cell (``s1``) and, for the hidden victim part (``s2``), the number
of victims the fleet has found so far (capped at the mission's count): the victims' positions
are unknown until found, and the count is what changes the value of the map once one is found.
Index ``cell * (n_victims + 1) + found``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from swarmctl.errors import UserError
from swarmctl.wire.grid import N_ACTIONS


class QTable:
    """``Q[s, a]`` with the Eq. 21 update; ``init`` is the value of unseen pairs."""

    def __init__(self, n_cells: int, n_victims: int, init: float) -> None:
        self.n_cells = n_cells
        self.n_victims = n_victims
        self.q = np.full((n_cells * (n_victims + 1), N_ACTIONS), float(init))

    def state(self, cell_index: int, found: int) -> int:
        return cell_index * (self.n_victims + 1) + min(found, self.n_victims)

    def update(
        self, s: int, a: int, reward: float, s_next: int | None, alpha: float, gamma: float
    ) -> float:
        """Eq. 21: ``Q(s,a) += alpha [r + gamma max_a' Q(s',a') - Q(s,a)]``; a terminal step
        (``s_next`` None) has no bootstrap term. Returns the new value."""
        q = self.q
        future = 0.0 if s_next is None else gamma * float(q[s_next].max())
        old = float(q[s, a])
        new = old + alpha * (reward + future - old)
        q[s, a] = new
        return new

    def best_actions(self, s: int, actions: list[int]) -> list[int]:
        """The admissible ``actions`` of maximal value in state ``s``."""
        row = self.q[s]
        values = [float(row[a]) for a in actions]
        top = max(values)
        return [a for a, v in zip(actions, values, strict=True) if v == top]


def save_tables(path: str | Path, tables: dict[str, QTable], steps: dict[str, int]) -> None:
    """Write every agent's table (and its epsilon-schedule step count) to one ``.npz``."""
    arrays: dict[str, np.ndarray] = {}
    for agent, table in tables.items():
        arrays[f"q/{agent}"] = table.q
        arrays[f"steps/{agent}"] = np.array(steps.get(agent, 0))
    np.savez_compressed(Path(path), **arrays)


def load_tables(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, int]]:
    """Tables and step counts saved by :func:`save_tables`, by agent id."""
    try:
        with np.load(Path(path)) as data:
            qs = {k[2:]: data[k].copy() for k in data.files if k.startswith("q/")}
            steps = {k[6:]: int(data[k]) for k in data.files if k.startswith("steps/")}
    except (OSError, KeyError, ValueError) as exc:
        raise UserError(f"{path}: not a Q-table file ({exc})") from None
    if not qs:
        raise UserError(f"{path}: no Q-tables in the file")
    return qs, steps
