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
