"""The reward of Eq. 20, one value per agent and joint step.

Eq. 20 lists cases without saying what happens when several apply. Precedence used here (the
first that applies wins, so exactly one case gives the reward):

1. failed or battery depleted: ``-r_d`` (terminal);
2. found ``k >= 1`` new victims this step: ``+r_v * k``;
3. the move was refused (next cell occupied by another agent or, on the truth, by a wall):
   ``-kappa`` (the UAV held);
4. moved into a cell some UAV had visited before: ``-lambda`` (a revisit of explored ground);
5. otherwise (a new cell, or a voluntary hold): ``-eta``.

"Explored" in case 4 means visited, since a UAV can only move into cells already known free.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RewardParams:
    """Eq. 20 constants (paper values)."""

    victim: float = 10.0
    """r_v: reward per newly found victim."""
    failure: float = 20.0
    """r_d: penalty when the agent fails or its battery is depleted."""
    revisit: float = 1.0
    """lambda: penalty for moving into an already visited cell."""
    occupied: float = 3.0
    """kappa: penalty when the next cell is occupied (move refused)."""
    step: float = 1.0
    """eta: penalty of any other step."""


def step_reward(
    params: RewardParams, *, failed: bool, new_victims: int, refused: bool, revisit: bool
) -> float:
    """Eq. 20 with the precedence in the module docstring."""
    if failed:
        return -params.failure
    if new_victims > 0:
        return params.victim * new_victims
    if refused:
        return -params.occupied
    if revisit:
        return -params.revisit
    return -params.step
