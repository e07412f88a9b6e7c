"""Issue 9's targets, computed from a ``swarmctl bench`` summary document.

For a planner ``ours`` and a step metric (all victims, whole map):

* ``gain``: ``1 - suite mean of ours / suite mean of the best other planner`` (the suite mean
  of a planner is the mean over scenarios of its per-scenario mean; the best other planner is
  the one of smallest suite mean); the target is ``gain >= 0.15``.
* ``worst``: the largest per-scenario ``mean of ours / best per-scenario mean of the others``;
  the target is ``worst <= 1.05``.
* ``bound``: the suite mean of ``mean of ours / the scenario's lower bound``; the targets are
  1.5 (victims) and 2 (whole map) on the tunnel suite.

Scenarios where some planner has no mean (no run reached the metric) are left out of that
metric and counted in ``skipped``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

METRICS = ("steps_to_all_victims", "steps_to_full_map")


@dataclass(frozen=True)
class MetricTargets:
    metric: str
    best_other: str
    gain: float
    worst: float
    worst_scenario: str
    bound_ratio: float | None
    per_scenario: dict[str, float]  # ours / best other, per scenario
    skipped: int


def _mean(doc_result: dict[str, Any], metric: str) -> float | None:
    return doc_result[metric]["mean"]


def _usable(doc: dict[str, Any], metric: str) -> tuple[list[dict[str, Any]], int]:
    """Scenarios where every planner has a mean for ``metric``, and how many were left out."""
    used = [
        sc
        for sc in doc["scenarios"]
        if all(_mean(sc["results"][a], metric) is not None for a in doc["algorithms"])
    ]
    return used, len(doc["scenarios"]) - len(used)


def suite_means(doc: dict[str, Any], metric: str) -> dict[str, float]:
    """Per planner: the mean over scenarios of its per-scenario mean of ``metric`` (over the
    scenarios where every planner has a mean)."""
    used, _ = _usable(doc, metric)
    if not used:
        return {}
    return {
        a: sum(_mean(sc["results"][a], metric) for sc in used) / len(used)
        for a in doc["algorithms"]
    }


def metric_targets(doc: dict[str, Any], ours: str, metric: str) -> MetricTargets:
    """The figures above for ``metric`` (a key of a result, e.g. ``steps_to_all_victims``)."""
    others = [a for a in doc["algorithms"] if a != ours]
    used, skipped = _usable(doc, metric)
    suite = suite_means(doc, metric)
    best_other = min(others, key=lambda a: suite[a]) if used else ""
    per = {}
    ratios = []
    for sc in used:
        res = sc["results"]
        best = min(_mean(res[a], metric) for a in others)
        per[sc["name"]] = _mean(res[ours], metric) / best
        bound = sc["lower_bound"][metric]
        if bound:
            ratios.append(_mean(res[ours], metric) / bound)
    worst_name = max(per, key=per.get) if per else ""
    return MetricTargets(
        metric=metric,
        best_other=best_other,
        gain=1.0 - suite[ours] / suite[best_other] if used else float("nan"),
        worst=per[worst_name] if per else float("nan"),
        worst_scenario=worst_name,
        bound_ratio=sum(ratios) / len(ratios) if ratios else None,
        per_scenario=per,
        skipped=skipped,
    )


def targets_table(doc: dict[str, Any], ours: str, bounds: dict[str, float] | None) -> list[str]:
    """Markdown lines: one row per metric with the figures, the targets and met / missed."""
    lines = [
        f"| metric | best other (suite mean) | {ours} fewer steps (target >= 15 %) | worst "
        "scenario vs best other (target <= 1.05) | mean ÷ lower bound"
        + (" (target)" if bounds else "")
        + " |",
        "|---|---|---|---|---|",
    ]
    for metric in METRICS:
        t = metric_targets(doc, ours, metric)
        met = "met" if t.gain >= 0.15 else f"missed by {100 * (0.15 - t.gain):.1f} points"
        worst = "met" if t.worst <= 1.05 else f"missed by {100 * (t.worst - 1.05):.1f} points"
        bound = "" if t.bound_ratio is None else f"{t.bound_ratio:.2f}"
        if bounds and t.bound_ratio is not None:
            goal = bounds[metric]
            ok = "met" if t.bound_ratio <= goal else f"missed by {t.bound_ratio - goal:.2f}"
            bound += f" (<= {goal}: {ok})"
        skipped = f"; {t.skipped} scenarios left out (unreached)" if t.skipped else ""
        lines.append(
            f"| {metric.replace('_', ' ')} | {t.best_other} | {100 * t.gain:.1f} % ({met}) | "
            f"{t.worst:.2f} on {t.worst_scenario} ({worst}{skipped}) | {bound} |"
        )
    return lines
