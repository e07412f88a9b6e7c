"""Grey Wolf Optimizer (Eq. 9-11), generic: maximise any fitness over points in R^d.

Wolves are points; the three best seen so far are alpha, beta and delta (kept across
iterations, so the result never gets worse). Each iteration moves every wolf to the mean of the
three points ``X_k - A_k |C_k X_k - X|`` with ``A = 2 a r1 - a``, ``C = 2 r2`` and ``a`` falling
linearly from 2 to 0. ``evaluate`` may project the points (e.g. snap to feasible cells) and
returns the projected points with their fitness.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def a_coefficient(iteration: int, iterations: int) -> float:
    """``a`` at ``iteration`` of ``iterations`` (0-based): 2 at the start, linearly to 0."""
    return 2.0 * (1.0 - iteration / max(1, iterations))


def gwo_step(
    positions: np.ndarray, leaders: np.ndarray, a: float, rng: np.random.Generator
) -> np.ndarray:
    """One GWO move (Eq. 9-11) of ``positions`` ``(n, d)`` toward ``leaders`` ``(3, d)``."""
    n, d = positions.shape
    r1 = rng.random((3, n, d))
    r2 = rng.random((3, n, d))
    big_a = 2.0 * a * r1 - a
    big_c = 2.0 * r2
    lead = leaders[:, None, :]
    dist = np.abs(big_c * lead - positions[None, :, :])  # Eq. 9
    moved = lead - big_a * dist  # Eq. 10
    return moved.mean(axis=0)  # Eq. 11


@dataclass(frozen=True)
class GWOResult:
    best: np.ndarray
    best_fitness: float
    leaders: np.ndarray  # alpha, beta, delta positions at the end


def optimize(
    evaluate: Evaluate, initial: np.ndarray, iterations: int, rng: np.random.Generator
) -> GWOResult:
    """Run ``iterations`` GWO moves from the wolves ``initial`` ``(n, d)``, maximising."""
    pos, fit = evaluate(np.asarray(initial, dtype=float))
    pool_pos, pool_fit = pos, fit
    for it in range(iterations):
        order = np.argsort(-pool_fit, kind="stable")[:3]
        leaders = pool_pos[order]
        if leaders.shape[0] < 3:  # fewer than three wolves: repeat the best
            leaders = np.vstack([leaders, np.repeat(leaders[:1], 3 - leaders.shape[0], axis=0)])
        pos, fit = evaluate(gwo_step(pos, leaders, a_coefficient(it, iterations), rng))
        pool_pos = np.vstack([leaders, pos])
        pool_fit = np.concatenate([pool_fit[order], fit])
    order = np.argsort(-pool_fit, kind="stable")[:3]
    return GWOResult(pool_pos[order[0]], float(pool_fit[order[0]]), pool_pos[order])
