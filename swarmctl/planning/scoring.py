"""Scores of candidate frontier targets, shared by the utility, CME, MinPos and GWO planners."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from swarmctl.planning.belief import BeliefMap
from swarmctl.planning.navigation import Goal


def footprint_radius(belief: BeliefMap) -> int:
    """Half-width in cells of the square a UAV senses around itself."""
    return max(1, math.ceil(belief.sensor.range_cells))


def information_gains(
    belief: BeliefMap, cells: Sequence[int], radius: int, covered_around: Iterable[int] = ()
) -> np.ndarray:
    """Per flat cell of ``cells``: the unknown cells of the ``(2 radius + 1)^2`` square around
    it, clipped to the map, not counting those of the squares around ``covered_around`` (the
    new cells a UAV could see there that no other UAV's target already shows)."""
    cols = belief.shape[1]
    side = 2 * radius + 1
    width = cols + 2 * radius
    unknown = belief.unknown_framed(radius)
    covered = list(covered_around)
    if covered:
        unknown = unknown.copy()
        for t in covered:
            tr, tc = divmod(t, cols)
            unknown[tr : tr + side, tc : tc + side] = False  # the square around t, padded frame
    window = (np.arange(side)[:, None] * width + np.arange(side)[None, :]).reshape(-1)
    r, c = np.divmod(np.asarray(cells, dtype=np.int64), cols)
    return unknown.reshape(-1)[(r * width + c)[:, None] + window].sum(axis=1)


def positions(belief: BeliefMap, flat: Iterable[int]) -> np.ndarray:
    """``(n, 2)`` float (row, col) of flat cells."""
    cols = belief.shape[1]
    rc = [divmod(i, cols) for i in flat]
    return np.array(rc, dtype=float) if rc else np.zeros((0, 2))


def crowding(points: np.ndarray, others: np.ndarray, radius_cells: float) -> np.ndarray:
    """Per point: sum over ``others`` of ``max(0, 1 - d / radius)`` (Euclidean, cells)."""
    if others.size == 0:
        return np.zeros(points.shape[0])
    d = np.sqrt(((points[:, None, :] - others[None, :, :]) ** 2).sum(axis=2))
    return np.clip(1.0 - d / radius_cells, 0.0, None).sum(axis=1)


def costs(goals: Sequence[Goal]) -> np.ndarray:
    """Path distances of the goals (steps to their approach cells)."""
    return np.array([g[1] for g in goals], dtype=float)
