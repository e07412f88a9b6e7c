"""Scores of candidate frontier targets, shared by the utility, CME, MinPos and GWO planners."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from swarmctl.planning.belief import UNKNOWN, BeliefMap
from swarmctl.planning.navigation import Goal


def footprint_radius(belief: BeliefMap) -> int:
    """Half-width in cells of the square a UAV senses around itself."""
    return max(1, math.ceil(belief.sensor.range_cells))


def footprint(belief: BeliefMap, cell: int, radius: int) -> list[int]:
    """Flat cells of the ``(2 radius + 1)^2`` square around ``cell``, clipped to the map."""
    rows, cols = belief.shape
    r0, c0 = divmod(cell, cols)
    out = []
    for r in range(max(0, r0 - radius), min(rows, r0 + radius + 1)):
        base = r * cols
        out.extend(base + c for c in range(max(0, c0 - radius), min(cols, c0 + radius + 1)))
    return out


def information_gain(
    belief: BeliefMap, cell: int, radius: int, exclude: set[int] = frozenset()
) -> int:
    """Unknown cells in the footprint around ``cell`` (not counting ``exclude``): the new
    cells a UAV could see there."""
    cells = belief.cells
    return sum(
        1 for i in footprint(belief, cell, radius) if cells[i] == UNKNOWN and i not in exclude
    )


def positions(belief: BeliefMap, flat: Iterable[int]) -> np.ndarray:
    """``(n, 2)`` float (row, col) of flat cells."""
    idx = np.fromiter(flat, dtype=np.int64)
    return np.stack(np.divmod(idx, belief.shape[1]), axis=1).astype(float)


def crowding(points: np.ndarray, others: np.ndarray, radius_cells: float) -> np.ndarray:
    """Per point: sum over ``others`` of ``max(0, 1 - d / radius)`` (Euclidean, cells)."""
    if others.size == 0:
        return np.zeros(points.shape[0])
    d = np.sqrt(((points[:, None, :] - others[None, :, :]) ** 2).sum(axis=2))
    return np.clip(1.0 - d / radius_cells, 0.0, None).sum(axis=1)


def costs(goals: Sequence[Goal]) -> np.ndarray:
    """Path distances of the goals (steps to their approach cells)."""
    return np.array([g[1] for g in goals], dtype=float)
