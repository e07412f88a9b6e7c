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


def coefficients(
    iterations: int, n: int, d: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """``A`` and ``C`` (Eq. 10-11) of every iteration, ``(iterations, 3, n, d)`` each, from one
    draw: per iteration ``r1`` then ``r2``, the order a draw per iteration would take."""
    r = rng.random((iterations, 2, 3, n, d))
    a = np.array([a_coefficient(it, iterations) for it in range(iterations)])[:, None, None, None]
    return 2.0 * a * r[:, 0] - a, 2.0 * r[:, 1]


def gwo_step(
    positions: np.ndarray, leaders: np.ndarray, big_a: np.ndarray, big_c: np.ndarray
) -> np.ndarray:
    """One GWO move (Eq. 9-11) of ``positions`` ``(n, d)`` toward ``leaders`` ``(3, d)``."""
    lead = leaders[:, None, :]
    dist = np.abs(big_c * lead - positions)  # Eq. 9
    moved = lead - big_a * dist  # Eq. 10
    return (moved[0] + moved[1] + moved[2]) / 3.0  # Eq. 11


@dataclass(frozen=True)
class GWOResult:
    best: np.ndarray
    best_fitness: float
    leaders: np.ndarray  # alpha, beta, delta positions at the end


def optimize(
    evaluate: Evaluate,
    initial: np.ndarray,
    iterations: int,
    rng: np.random.Generator,
    ceiling: float | None = None,
) -> GWOResult:
    """Run ``iterations`` GWO moves from the wolves ``initial`` ``(n, d)``, maximising.

    ``ceiling``, when given, is a fitness no point exceeds: once the alpha reaches it, later
    moves cannot replace it (a wolf only displaces a leader by being strictly better), so the
    search stops there with the same ``best``. The random draws are the same either way.
    """
    pos, fit = evaluate(np.asarray(initial, dtype=float))
    big_a, big_c = coefficients(iterations, pos.shape[0], pos.shape[1], rng)
    pool_pos, pool_fit = pos, fit
    for it in range(iterations):
        order = np.argsort(-pool_fit, kind="stable")[:3]
        if ceiling is not None and pool_fit[order[0]] >= ceiling:
            break
        if order.size < 3:  # fewer than three wolves: the best stands in for the missing ones
            order = order[[*range(order.size), 0, 0][:3]]
        leaders = pool_pos[order]
        pos, fit = evaluate(gwo_step(pos, leaders, big_a[it], big_c[it]))
        pool_pos = np.concatenate([leaders, pos])
        pool_fit = np.concatenate([pool_fit[order], fit])
    order = np.argsort(-pool_fit, kind="stable")[:3]
    return GWOResult(pool_pos[order[0]], float(pool_fit[order[0]]), pool_pos[order])
