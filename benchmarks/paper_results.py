"""Write ``docs/results.md`` from the JSON of a paper-suite run, so every number in it comes from
that run:

    swarmctl bench --suite paper --runs 20 --seed 0 --json results.json
    python benchmarks/paper_results.py results.json [--out docs/results.md]

The tables are ``swarmctl bench``'s own; the statements about the paper's ordering are computed
from the same document (``beats``: reached the metric in more runs, or in as many runs with a
better mean; marked "within CI" when the two 95 % intervals overlap).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from swarmctl.benchout import markdown_tables

OURS = "gwo-iql"
#: (label, key path in a result, True when larger is better)
METRICS: tuple[tuple[str, tuple[str, ...], bool], ...] = (
    ("steps to all victims (the one victim on maze maps)", ("steps_to_all_victims",), False),
    ("steps to the whole map", ("steps_to_full_map",), False),
)


def _get(result: dict[str, Any], path: tuple[str, ...]) -> dict[str, Any]:
    for key in path:
        result = result[key]
    return result


def _explored_path(scenario: dict[str, Any]) -> tuple[str, ...]:
    marks = list(scenario["results"][OURS]["explored_at"])
    return ("explored_at", marks[-1])


def compare(a: dict[str, Any], b: dict[str, Any], larger_better: bool) -> tuple[bool, str]:
    """(a beats b, a note: "" when the 95 % intervals are disjoint, else why it is not clear)."""
    if a["runs"] != b["runs"]:
        return a["runs"] > b["runs"], f"reached in {a['runs']} vs {b['runs']} runs"
    if a["mean"] is None:
        return False, "neither reached it"
    better = a["mean"] > b["mean"] if larger_better else a["mean"] < b["mean"]
    clear = abs(a["mean"] - b["mean"]) > (a["ci95"] or 0.0) + (b["ci95"] or 0.0)
    return better, "" if clear else "within CI"


def _metrics(sc: dict[str, Any]) -> list[tuple[str, tuple[str, ...], bool]]:
    explored = ("explored cells @100 (1 UAV) / @200", _explored_path(sc), True)
    return list(METRICS) + [explored]


def rank_table(doc: dict[str, Any]) -> list[str]:
    """Rank of gwo-iql per scenario and metric: 1 + how many algorithms beat it."""
    n = len(doc["algorithms"])
    lines = [
        "| Map | " + " | ".join(label for label, _, _ in _metrics(doc["scenarios"][0])) + " |",
        "|---|" + "---|" * len(_metrics(doc["scenarios"][0])),
    ]
    for sc in doc["scenarios"]:
        cells = []
        for _, path, larger in _metrics(sc):
            ours = _get(sc["results"][OURS], path)
            better = [
                a
                for a in doc["algorithms"]
                if a != OURS and compare(_get(sc["results"][a], path), ours, larger)[0]
            ]
            cells.append(
                f"{1 + len(better)} of {n}" + (f" (behind {', '.join(better)})" if better else "")
            )
        lines.append(f"| {sc['name']} | " + " | ".join(cells) + " |")
    return lines


def summary(doc: dict[str, Any]) -> list[str]:
    """The short reading: where gwo-iql ranks first, whom it beats everywhere, what is not
    established, identical-run baselines and how tight the oracle bound is."""
    scenarios = doc["scenarios"]
    baselines = [a for a in doc["algorithms"] if a != OURS]
    lines = []
    for i, (label, _, larger) in enumerate(_metrics(scenarios[0])):

        def res(sc: dict[str, Any], alg: str, i: int = i) -> dict[str, Any]:
            return _get(sc["results"][alg], _metrics(sc)[i][1])  # checkpoint per scenario

        first, always, never = [], [], []
        for sc in scenarios:
            ours = res(sc, OURS)
            if not any(compare(res(sc, a), ours, larger)[0] for a in baselines):
                first.append(sc["name"])
        for base in baselines:
            outcomes = [compare(res(sc, OURS), res(sc, base), larger) for sc in scenarios]
            if all(beat and not note for beat, note in outcomes):
                always.append(base)
            if not any(beat and not note for beat, note in outcomes):
                never.append(base)
        lines.append(
            f"- {label}: {OURS} is first of {len(doc['algorithms'])} on "
            f"{len(first)}/{len(scenarios)} maps{' (' + ', '.join(first) + ')' if first else ''}; "
            f"it is clearly ahead on all {len(scenarios)} of: {', '.join(always) or 'none'}; "
            f"it is never clearly ahead of: {', '.join(never) or 'none'}."
        )
    fixed = [
        a
        for a in doc["algorithms"]
        if all(sc["results"][a]["steps_to_full_map"]["ci95"] == 0.0 for sc in scenarios)
    ]
    if fixed:
        lines.append(
            f"- {', '.join(fixed)} gave the same whole-map step count in every run on every map "
            "(the seed did not change them), so their interval is 0."
        )
    ratios = []
    for sc in scenarios:
        means = [r["steps_to_full_map"]["mean"] for r in sc["results"].values()]
        best = min((m for m in means if m is not None), default=None)
        bound = sc["lower_bound"]["steps_to_full_map"]
        if best is not None and bound:
            ratios.append(best / bound)
    if ratios:
        lines.append(
            f"- The oracle's whole-map lower bound is {min(ratios):.1f}-{max(ratios):.1f} times "
            "below the best algorithm's mean, so the ratios to it measure the bound's slack as "
            "much as the planners."
        )
    return lines


def ordering_statements(doc: dict[str, Any]) -> list[str]:
    """One line per baseline and metric: where gwo-iql beats it and where it does not."""
    scenarios = doc["scenarios"]
    lines = []
    baselines = [a for a in doc["algorithms"] if a != OURS]
    metrics = list(METRICS) + [("explored cells at the last checkpoint", (), True)]
    for label, path, larger in metrics:
        lines.append(f"\n**{label}**\n")
        for base in baselines:
            wins, losses = [], []
            for sc in scenarios:
                p = path or _explored_path(sc)
                beat, note = compare(
                    _get(sc["results"][OURS], p), _get(sc["results"][base], p), larger
                )
                tag = sc["name"] + (f" ({note})" if note else "")
                (wins if beat else losses).append(tag)
            text = f"- vs {base}: {OURS} beats it on {len(wins)}/{len(scenarios)}"
            text += f" ({', '.join(wins)})" if wins else ""
            text += f"; it does not on {', '.join(losses)}" if losses else ""
            lines.append(text + ".")
    return lines


def render(doc: dict[str, Any], date: str, commit: str | None = None) -> str:
    parts = [
        "# Results: the paper suite",
        "",
        f"Produced by (on a shared {os.cpu_count()}-CPU machine; compute times are indicative):",
        "",
        "```",
        doc["command"] + " --json results.json",
        "python benchmarks/paper_results.py results.json"
        + (f" --commit {commit}" if commit else "")
        + f"   # {date}",
        "```",
        "",
        (f"Code: commit `{commit}` with no uncommitted changes. " if commit else "")
        + f"Wall time of the run: {doc['wall_time_s']:.0f} s. See `docs/bench.md` for the metrics. "
        "Learning is online: every run starts gwo-iql and iql from fresh Q-tables (carrying "
        "tables over missions is measured in `docs/learning.md`).",
        "",
        markdown_tables(doc),
        "## Where the paper's ordering holds",
        "",
        f"The paper reports its method ({OURS}) ahead of every baseline on every map. Here, "
        "per baseline and metric (beats = reached the metric in more runs, or in as many runs "
        'with a better mean; "within CI" = the two 95 % intervals overlap, so the order is '
        "not established by 20 runs):",
    ]
    parts += ["", "In short:", ""]
    parts += summary(doc)
    parts += ["", f"Rank of {OURS} among all algorithms (1 = best):", ""]
    parts += rank_table(doc)
    parts += ["", "Per baseline:"]
    parts += ordering_statements(doc)
    return "\n".join(parts) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results.md"))
    parser.add_argument("--commit", help="the commit the run was made from, for the record")
    args = parser.parse_args(argv)
    doc = json.loads(args.json.read_text())
    date = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    args.out.write_text(render(doc, date, args.commit))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
