"""Write ``docs/results.md`` from the JSON of a paper-suite run and of a tunnel-suite run, so
every number in it comes from those runs:

    swarmctl bench --suite paper --runs 20 --seed 0 --json benchmarks/results/paper.json
    swarmctl bench --suite tunnels --runs 20 --seed 0 --json benchmarks/results/tunnels.json
    python benchmarks/paper_results.py benchmarks/results/paper.json \
        --tunnels benchmarks/results/tunnels.json [--out docs/results.md]

The tables are ``swarmctl bench``'s own; the statements about the paper's ordering are computed
from the same document (``beats``: reached the metric in more runs, or in as many runs with a
better mean; marked "within CI" when the two 95 % intervals overlap); issue 9's targets for
``coordinated`` by :mod:`swarmctl.bench.targets`. The figure of steps per planner over every
scenario is written next to the document (``--figure``). ``tests/bench/test_published_results``
checks that the committed document is this script's output for the committed JSON files.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from swarmctl.bench.output import markdown_tables
from swarmctl.bench.targets import METRICS as TARGET_METRICS
from swarmctl.bench.targets import suite_means, targets_table

OURS = "gwo-iql"
COORDINATED = "coordinated"
FIGURE = "img/steps-per-planner.png"
#: tunnel-suite bound targets of issue 9 (mean ÷ lower bound)
TUNNEL_BOUNDS = {"steps_to_all_victims": 1.5, "steps_to_full_map": 2.0}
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


def tunnel_table(doc: dict[str, Any]) -> list[str]:
    """One row per tunnel layout: the bounds and each planner's mean steps (victims / map)."""
    algs = doc["algorithms"]
    lines = [
        "| Layout | UAVs | Victims | bound | " + " | ".join(algs) + " |",
        "|---|---|---|---|" + "---|" * len(algs),
    ]

    def cell(res: dict[str, Any]) -> str:
        def one(m: dict[str, Any]) -> str:
            if m["mean"] is None:
                return "-"
            text = f"{m['mean']:.0f}"
            return text if m["runs"] == doc["runs"] else f"{text} ({m['runs']}/{doc['runs']})"

        return f"{one(res['steps_to_all_victims'])} / {one(res['steps_to_full_map'])}"

    for sc in doc["scenarios"]:
        lb = sc["lower_bound"]
        bound = f"{lb['steps_to_all_victims']} / {lb['steps_to_full_map']}"
        cells = [cell(sc["results"][a]) for a in algs]
        lines.append(
            f"| {sc['name']} | {sc['agents']} | {sc['victims']} | {bound} | "
            + " | ".join(cells)
            + " |"
        )
    return lines


def ranking(docs: dict[str, dict[str, Any]]) -> list[str]:
    """Suite means of every planner per suite and metric, best first."""
    lines = ["| suite | metric | planners by suite mean of steps (best first) |", "|---|---|---|"]
    for name, doc in docs.items():
        for metric in TARGET_METRICS:
            means = suite_means(doc, metric)
            order = sorted(means, key=means.get)
            text = ", ".join(f"{a} {means[a]:.0f}" for a in order)
            lines.append(f"| {name} | {metric.replace('_', ' ')} | {text} |")
    return lines


def bound_tightness(doc: dict[str, Any]) -> list[str]:
    """Per metric: the range over scenarios of (best planner's mean ÷ lower bound)."""
    lines = []
    for metric in TARGET_METRICS:
        ratios = []
        for sc in doc["scenarios"]:
            means = [r[metric]["mean"] for r in sc["results"].values()]
            best = min((m for m in means if m is not None), default=None)
            bound = sc["lower_bound"][metric]
            if best is not None and bound:
                ratios.append((best / bound, sc["name"]))
        if ratios:
            lo, hi = min(ratios), max(ratios)
            lines.append(
                f"- {metric.replace('_', ' ')}: the best planner's mean is "
                f"{lo[0]:.2f} ({lo[1]}) to {hi[0]:.2f} ({hi[1]}) times the lower bound."
            )
    return lines


WHY = """Why the targets are missed (what the runs show, read from the tables above):

- Steps to all victims on the single-UAV maze maps are decided by which branch a UAV takes
  first at each junction, a choice no planner can make well on a map it has not seen: the
  frontier baselines that share the navigator's tie-break order all take the same branches and
  find the victim early on these three maps, `coordinated` orders its clusters differently and
  takes branches that lead away from the victims. With one UAV there is nothing to coordinate,
  so the assignment cannot help there.
- On the tunnel suite and the road maps the joint assignment spreads the fleet, and
  `coordinated` has the smallest suite mean for all victims on the tunnels and for the whole
  map on the paper suite (next section), but by a few per cent, not 15 %: its targets are
  still chosen one cluster at a time (no ordered tour per UAV, `docs/algorithms.md`), so a UAV
  sent to a near cluster still leaves others behind for a long way back. The best of eight
  other planners per scenario is a strong reference besides: the stochastic ones (random,
  gwo, iql, gwo-iql) reach a good mean on some layouts, and each deterministic frontier planner
  wins the layouts whose geometry suits its rule, which gives the worst-scenario column.
- Bounds: the relaxation lets UAVs pass through each other and know the map, and the whole-map
  bound cannot see the re-crossing of street grids and wide tunnels (only one-cell corridors
  are bridges), so part of every ratio is the bounds' slack; the brute-force tests show how
  close they are on small maps.
"""


def render(
    doc: dict[str, Any],
    date: str,
    commit: str | None = None,
    tunnels: dict[str, Any] | None = None,
) -> str:
    command = [doc["command"] + " --json benchmarks/results/paper.json"]
    args = "benchmarks/results/paper.json"
    if tunnels is not None:
        command.append(tunnels["command"] + " --json benchmarks/results/tunnels.json")
        args += " --tunnels benchmarks/results/tunnels.json"
    parts = [
        "# Results: the paper suite and the tunnel suite",
        "",
        f"Produced by (on a shared {os.cpu_count()}-CPU machine; compute times are indicative):",
        "",
        "```",
        *command,
        f"python benchmarks/paper_results.py {args}"
        + (f" --commit {commit}" if commit else "")
        + f"   # {date}",
        "```",
        "",
        (f"Code: commit `{commit}` with no uncommitted changes. " if commit else "")
        + f"Wall time of the paper run: {doc['wall_time_s']:.0f} s"
        + (f", of the tunnel run: {tunnels['wall_time_s']:.0f} s" if tunnels else "")
        + ". See `docs/bench.md` for the metrics. "
        "Learning is online: every run starts gwo-iql and iql from fresh Q-tables (carrying "
        "tables over missions is measured in `docs/learning.md`). The lower bounds are the "
        "oracle's (`docs/algorithms.md`, Oracle bounds).",
        "",
    ]
    if COORDINATED in doc["algorithms"]:
        parts += ["## `coordinated` against issue 9's targets", ""]
        parts += [
            "Gain = fewer steps than the other planner of smallest suite mean (the mean over "
            "scenarios of the per-scenario means); worst = the largest per-scenario ratio of "
            "`coordinated`'s mean to the best other planner's mean on that scenario; the bound "
            "column is the suite mean of `coordinated`'s mean ÷ the scenario's lower bound.",
            "",
            "Paper suite:",
            "",
        ]
        parts += targets_table(doc, COORDINATED, None)
        if tunnels is not None:
            parts += ["", "Tunnel suite:", ""]
            parts += targets_table(tunnels, COORDINATED, TUNNEL_BOUNDS)
        parts += ["", WHY]
    figure_docs = {"paper": doc} | ({"tunnels": tunnels} if tunnels else {})
    parts += ["## Which planner measures best", ""] + ranking(figure_docs) + [""]
    parts += [
        "## Steps per planner over all scenarios",
        "",
        f"![steps per planner]({FIGURE})",
        "",
        "Each box: one planner's mean steps ÷ the scenario's lower bound over the scenarios of "
        f"a suite ({', '.join(figure_docs)}); log scale, 1 = the bound.",
        "",
        "How tight the bounds are (best planner's mean ÷ bound):",
        "",
    ]
    for name, d in figure_docs.items():
        parts += [f"{name}:", ""] + bound_tightness(d) + [""]
    parts += ["## The paper suite", "", markdown_tables(doc)]
    parts += [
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
    if tunnels is not None:
        parts += [
            "",
            "## The tunnel suite",
            "",
            f"Mean steps to all victims / to the whole map over {tunnels['runs']} runs (seed "
            f"{tunnels['seed']}..); (k/n) = only k of n runs reached it. Layouts: "
            "`missions/README.md`.",
            "",
        ]
        parts += tunnel_table(tunnels)
    return "\n".join(parts) + "\n"


def write_all(
    paper: dict[str, Any],
    tunnels: dict[str, Any] | None,
    out: Path,
    date: str,
    commit: str | None,
    figure: bool = True,
) -> None:
    """The document and, next to it, its figure."""
    out.write_text(render(paper, date, commit, tunnels))
    if figure:
        from swarmctl.bench.figures import steps_figure

        path = out.parent / FIGURE
        path.parent.mkdir(parents=True, exist_ok=True)
        steps_figure({"paper": paper} | ({"tunnels": tunnels} if tunnels else {}), path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", type=Path, help="summary of the paper-suite run")
    parser.add_argument("--tunnels", type=Path, help="summary of the tunnel-suite run")
    parser.add_argument("--out", type=Path, default=Path("docs/results.md"))
    parser.add_argument("--commit", help="the commit the run was made from, for the record")
    parser.add_argument("--date", help="the date to record (default: now, UTC)")
    args = parser.parse_args(argv)
    doc = json.loads(args.json.read_text())
    tunnels = json.loads(args.tunnels.read_text()) if args.tunnels else None
    date = args.date or datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    write_all(doc, tunnels, args.out, date, args.commit)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
