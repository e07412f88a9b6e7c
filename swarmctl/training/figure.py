"""The learning-curve figure of ``swarmctl train``: steps to all victims per episode.

One panel per mission; per mode (carried tables, fresh baseline) the mean over the learners
that found every victim in that episode, with a band from the lowest to the highest learner.
An episode in which no learner found every victim leaves a gap.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

if TYPE_CHECKING:
    from swarmctl.training.episodes import TrainResult

_STYLE = {"carried": ("tab:blue", "-", "carried Q-tables"), "fresh": ("tab:gray", "--", "fresh")}


def curve_stats(values: list[list[int | None]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per episode: mean, min and max over the learners that reached all victims (NaN if
    none did)."""
    arr = np.array([[np.nan if v is None else v for v in row] for row in values], dtype=float)
    reached = ~np.isnan(arr).all(axis=1)
    mean = np.full(len(arr), np.nan)
    low, high = mean.copy(), mean.copy()
    mean[reached] = np.nanmean(arr[reached], axis=1)
    low[reached] = np.nanmin(arr[reached], axis=1)
    high[reached] = np.nanmax(arr[reached], axis=1)
    return mean, low, high


def learning_curve_figure(result: TrainResult, path: Path) -> None:
    """Write the figure of every mission of ``result`` to ``path`` (PNG)."""
    n = len(result.names)
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 3.2 * n), dpi=110, squeeze=False)
    episodes = np.arange(result.config.episodes)
    for ax, name in zip(axes[:, 0], result.names, strict=True):
        for mode in result.config.modes:
            color, line, label = _STYLE[mode]
            mean, low, high = curve_stats(result.curve(name, mode))
            ax.plot(episodes, mean, line, color=color, label=f"{label} (mean)")
            ax.fill_between(episodes, low, high, color=color, alpha=0.2, linewidth=0)
        ax.set_title(
            f"{name}: {result.config.algorithm}, {result.config.learners} learners "
            "(band: lowest to highest)",
            fontsize=9,
        )
        ax.set_xlabel("episode")
        ax.set_ylabel("steps to all victims")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
