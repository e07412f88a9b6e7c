"""Coverage-versus-step figures (the paper's Fig. 5-6): one PNG per scenario.

Each algorithm is one line: the mean explored cells after each joint step over the runs, with a
95 % t-interval band. A run that ended early keeps its final value, as in the tables.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from swarmctl.bench.stats import mean_ci95  # noqa: E402

if TYPE_CHECKING:
    from swarmctl.bench.runs import BenchResult, RunRecord, ScenarioRuns

#: the paper's method, drawn thicker
HIGHLIGHT = "gwo-iql"


def _padded(records: list[RunRecord]) -> np.ndarray:
    """(runs, steps) explored cells, each curve held at its final value to the longest run."""
    length = max(len(r.explored_curve) for r in records)
    out = np.empty((len(records), length), dtype=float)
    for i, r in enumerate(records):
        c = r.explored_curve
        out[i, : len(c)] = c
        out[i, len(c) :] = c[-1]
    return out


def coverage_figure(scenario: ScenarioRuns, algorithms: tuple[str, ...], path: Path) -> None:
    """Write one scenario's coverage-vs-step PNG to ``path``."""
    fig, ax = plt.subplots(figsize=(7.0, 4.5), dpi=110)
    try:
        for alg in algorithms:
            records = scenario.by_algorithm(alg)
            if not records:
                continue
            mean, half = mean_ci95(_padded(records))
            steps = np.arange(len(mean))
            width = 2.4 if alg == HIGHLIGHT else 1.3
            (line,) = ax.plot(steps, mean, label=alg, linewidth=width)
            ax.fill_between(steps, mean - half, mean + half, color=line.get_color(), alpha=0.2)
        reachable = max(r.reachable_cells for r in scenario.records)
        ax.axhline(reachable, color="black", linestyle=":", linewidth=1, label="reachable cells")
        ax.set_xlabel("joint step")
        ax.set_ylabel("explored cells")
        runs = len(scenario.records) // max(1, len(algorithms))
        ax.set_title(f"{scenario.name}: {scenario.agents} UAV(s), mean and 95 % CI of {runs} runs")
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)


def write_figures(result: BenchResult, directory: Path) -> list[Path]:
    """One ``coverage-<scenario>.png`` per scenario in ``directory``; returns the paths."""
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for sc in result.scenarios:
        path = directory / f"coverage-{sc.name}.png"
        coverage_figure(sc, result.config.algorithms, path)
        paths.append(path)
    return paths


def steps_figure(docs: dict[str, dict], path: Path) -> None:
    """Steps per planner over every scenario of the summary documents ``docs`` (suite name ->
    ``swarmctl bench --json`` document): one box per planner of ``mean steps / the scenario's
    lower bound``, for all victims (left) and the whole map (right), suites side by side."""
    metrics = (("steps_to_all_victims", "all victims"), ("steps_to_full_map", "whole map"))
    algorithms = list(next(iter(docs.values()))["algorithms"])
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.8), dpi=110, sharey=True)
    try:
        for ax, (metric, label) in zip(axes, metrics, strict=True):
            width = 0.8 / len(docs)
            for s, (suite, doc) in enumerate(docs.items()):
                data = []
                for alg in algorithms:
                    ratios = [
                        sc["results"][alg][metric]["mean"] / sc["lower_bound"][metric]
                        for sc in doc["scenarios"]
                        if sc["results"][alg][metric]["mean"] is not None
                        and sc["lower_bound"][metric]
                    ]
                    data.append(ratios)
                pos = np.arange(len(algorithms)) + (s - (len(docs) - 1) / 2) * width
                box = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True)
                color = f"C{s}"
                for patch in box["boxes"]:
                    patch.set_facecolor(color)
                    patch.set_alpha(0.5)
                ax.plot(
                    [],
                    [],
                    color=color,
                    linewidth=6,
                    alpha=0.5,
                    label=f"{suite} ({len(doc['scenarios'])} scenarios)",
                )
            ax.set_xticks(np.arange(len(algorithms)), algorithms, rotation=40, ha="right")
            ax.set_yscale("log")
            ax.axhline(1.0, color="black", linestyle=":", linewidth=1)
            ax.set_title(f"steps to {label} / lower bound (mean of the runs)")
            ax.grid(alpha=0.3, axis="y")
            ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)


#: metric -> scenario name -> the means of one planner over the points of a parameter grid
GridMeans = dict[str, dict[str, list[float]]]


def sensitivity_figure(
    doc: dict, grids: list[tuple[str, str, GridMeans]], path: Path, metrics: tuple[str, ...]
) -> None:
    """Per scenario (columns) and metric (rows): every planner's mean and 95 % CI at its
    default parameters (``doc``, a ``swarmctl bench --json`` document), and beside gwo and
    gwo-iql the means of each parameter grid (``grids``: label, planner, means), so a reader
    sees whether the grid moves a planner more than the planners differ."""
    names = [sc["name"] for sc in doc["scenarios"]]
    algorithms = list(doc["algorithms"])
    labels = list(dict.fromkeys(label for label, _, _ in grids))
    fig, axes = plt.subplots(
        len(metrics), len(names), figsize=(3.0 * len(names), 3.3 * len(metrics)), dpi=100
    )
    axes = np.atleast_2d(axes)
    try:
        for row, metric in enumerate(metrics):
            for col, sc in enumerate(doc["scenarios"]):
                ax = axes[row, col]
                for x, alg in enumerate(algorithms):
                    stat = sc["results"][alg][metric]
                    if stat["mean"] is not None:
                        ax.errorbar(
                            x, stat["mean"], yerr=stat["ci95"] or 0.0, fmt="o", color="black",
                            markersize=4, capsize=2, zorder=3,
                        )  # fmt: skip
                for label, alg, means in grids:
                    values = means.get(metric, {}).get(sc["name"], [])
                    if alg not in algorithms or not values:
                        continue
                    k = labels.index(label)
                    x = algorithms.index(alg) + 0.2 + 0.15 * k
                    ax.scatter([x] * len(values), values, s=9, color=f"C{k}", alpha=0.7)
                ax.set_xticks(range(len(algorithms)), algorithms, rotation=70, fontsize=7)
                ax.tick_params(axis="y", labelsize=7)
                ax.grid(alpha=0.3, axis="y")
                if row == 0:
                    ax.set_title(sc["name"], fontsize=9)
                if col == 0:
                    ax.set_ylabel(metric.replace("_", " "), fontsize=8)
        for k, label in enumerate(labels):
            axes[0, 0].scatter([], [], s=9, color=f"C{k}", label=f"grid: {label}")
        axes[0, 0].errorbar([], [], yerr=[], fmt="o", color="black", label="defaults, 95 % CI")
        axes[0, 0].legend(fontsize=6, loc="upper left")
        fig.tight_layout()
        fig.savefig(path)
    finally:
        plt.close(fig)
