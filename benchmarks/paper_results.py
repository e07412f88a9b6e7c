"""Write ``docs/results.md`` from the JSON of the bench runs and sweeps in one folder, so every
number in it comes from those runs (the commands are in the document's header):

    swarmctl bench --suite paper --runs 20 --seed 0 --json benchmarks/results/paper.json
    swarmctl bench --suite paper --runs 20 --seed 0 --victims random \
        --json benchmarks/results/paper-random.json
    swarmctl bench --suite tunnels ... --json benchmarks/results/tunnels.json   (and -random)
    swarmctl sweep benchmarks/sweeps/gwo-weights.yaml --out OUT/gwo-weights --jobs 2
    swarmctl sweep benchmarks/sweeps/iql-constants.yaml --out OUT/iql-constants --jobs 2
    python benchmarks/paper_results.py benchmarks/results \
        --sweep gwo-weights=OUT/gwo-weights --sweep iql-constants=OUT/iql-constants

``--sweep NAME=DIR`` copies ``DIR/results.json`` to ``benchmarks/results/sweep-NAME.json``
without the resume keys (they hold this machine's paths). The tables are ``swarmctl bench``'s
own; the statements about the paper's ordering are computed from the same documents
(``beats``: reached the metric in more runs, or in as many runs with a better mean; marked
"within CI" when the two 95 % intervals overlap); issue 9's targets for ``coordinated`` by
:mod:`swarmctl.bench.targets`. The figures are written next to the document.
``tests/bench/test_published_results`` checks that the committed document is this script's
output for the committed JSON files.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from swarmctl.bench.figures import GridMeans, sensitivity_figure, steps_figure
from swarmctl.bench.output import markdown_tables
from swarmctl.bench.targets import METRICS as TARGET_METRICS
from swarmctl.bench.targets import metric_targets, suite_means, targets_table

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
        bound = " / ".join(
            "-" if v is None else f"{v:.0f}"
            for v in (lb["steps_to_all_victims"], lb["steps_to_full_map"])
        )
        cells = [cell(sc["results"][a]) for a in algs]
        lines.append(
            f"| {sc['name']} | {sc['agents']} | {sc['victims']} | {bound} | "
            + " | ".join(cells)
            + " |"
        )
    return lines


def ranking(docs: dict[str, dict[str, Any]]) -> list[str]:
    """Suite means of every planner per suite and metric, best first, and the planner that
    measures best over all of them (the default planner of a mission)."""
    lines = ["| suite | metric | planners by suite mean of steps (best first) |", "|---|---|---|"]
    for name, doc in docs.items():
        for metric in TARGET_METRICS:
            means = suite_means(doc, metric)
            order = sorted(means, key=means.get)
            text = ", ".join(f"{a} {means[a]:.0f}" for a in order)
            lines.append(f"| {name} | {metric.replace('_', ' ')} | {text} |")
    ranks = mean_ranks(docs)
    order = sorted(ranks, key=ranks.get)
    lines += [
        "",
        f"Mean rank over these {len(docs) * len(TARGET_METRICS)} lines (1 = the smallest "
        "suite mean): " + ", ".join(f"{a} {ranks[a]:.2f}" for a in order) + ". The planner "
        f"that measures best is the first, {order[0]}: a mission without `planner.algorithm` "
        "flies it.",
    ]
    return lines


def mean_ranks(docs: dict[str, dict[str, Any]]) -> dict[str, float]:
    """Per planner: its place (1 = smallest suite mean) averaged over every suite and metric
    of ``docs``, the files' and the drawn victims alike, so that no one placement of victims
    decides which planner is the default."""
    places: dict[str, list[int]] = {}
    for doc in docs.values():
        for metric in TARGET_METRICS:
            means = suite_means(doc, metric)
            for place, a in enumerate(sorted(means, key=means.get), start=1):
                places.setdefault(a, []).append(place)
    return {a: sum(p) / len(p) for a, p in places.items()}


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
- The files' victims are one placement per map, and the deterministic planners meet it in
  one run: a planner's figure for them says as much about where the file put the victims as
  about the planner. Drawn per run (the last two tables), the placements average out.
"""

BOUNDS_SLACK = """- Bounds: the relaxations let UAVs pass through each other and know the map, and the
  whole-map bound's best part, the covering flow, is a linear relaxation: fractional walks,
  split evenly over the fleet whatever its starts; so part of every ratio is the bounds'
  slack, and the brute-force tests show how close they are on small maps.
"""


def drawn_lines(*suites: dict[str, Any] | None) -> list[str]:
    """What the victims drawn per run say about ``coordinated``'s steps to all victims."""
    lines = []
    for name, suite in zip(("paper", "tunnel"), suites, strict=True):
        if suite is None or COORDINATED not in suite["algorithms"]:
            continue
        t = metric_targets(suite, COORDINATED, "steps_to_all_victims")
        side = "fewer" if t.gain >= 0 else "more"
        lines.append(
            f"- Victims drawn per run, {name} suite: `coordinated` takes "
            f"{abs(100 * t.gain):.1f} % {side} steps to all victims than {t.best_other}, the "
            "best other planner there."
        )
    return lines


#: The paper's Tables 1-2 (Sci. Rep. 16:6226, 2026), rows "OUR", "GWO" and "Random search":
#: explored cells at the two checkpoints, steps for the goal(s), steps to the whole map. Our
#: maps are analogues of theirs (PAPER-NOTES: sizes and layouts are not published).
PAPER_TABLES: dict[str, dict[str, tuple[int, int, int, int]]] = {
    "maze-1": {"gwo-iql": (42, 85, 98, 785), "gwo": (39, 61, 127, 965),
               "random": (34, 57, 154, 989)},
    "maze-2": {"gwo-iql": (35, 72, 395, 961), "gwo": (26, 60, 456, 1287),
               "random": (21, 49, 537, 1334)},
    "maze-3": {"gwo-iql": (45, 91, 51, 673), "gwo": (43, 78, 81, 795),
               "random": (41, 89, 72, 782)},
    "road-1": {"gwo-iql": (265, 427, 798, 1358), "gwo": (218, 343, 950, 2032),
               "random": (190, 350, 876, 1938)},
    "road-2": {"gwo-iql": (209, 327, 734, 1402), "gwo": (158, 231, 965, 1581),
               "random": (133, 219, 1035, 1763)},
    "road-3": {"gwo-iql": (164, 238, 605, 1268), "gwo": (127, 191, 718, 1742),
               "random": (115, 202, 691, 1565)},
}  # fmt: skip
SENSITIVITY_FIGURE = "img/sensitivity.png"
#: the commit the training and the carried runs were made from: the commit of the header plus
#: a refactor of the mission loader's victim draw (the same draws, checked)
CARRIED_COMMIT = "5225938"
#: the tables the carried runs start from (not committed: a few MB; the command remakes them)
TRAIN_COMMAND = (
    "swarmctl train --suite paper --episodes 20 --learners 1 --algorithm gwo-iql --no-baseline "
    "--jobs 2 --out q-paper"
)
SWEEP_FILES = {"gwo-weights": "sweep-gwo-weights.json", "iql-constants": "sweep-iql-constants.json"}
#: the defaults of the swept parameters (swarmctl/planning/gwo_target.py, learner.py)
DEFAULTS = {"w_gain": 0.5, "w_crowd": 4.0, "alpha": 0.1, "gamma": 0.9, "epsilon_start": 0.2,
            "q_init": None, "consult": "per-target"}  # fmt: skip
SWEPT = (("steps_to_all_victims", "all victims"), ("steps_to_full_map", "whole map"))


@dataclass(frozen=True)
class Inputs:
    """The documents ``docs/results.md`` is computed from (None = that run is not there)."""

    paper: dict[str, Any]
    paper_drawn: dict[str, Any] | None = None
    tunnels: dict[str, Any] | None = None
    tunnels_drawn: dict[str, Any] | None = None
    sweeps: dict[str, dict[str, Any]] = field(default_factory=dict)
    carried: dict[str, Any] | None = None
    carried_drawn: dict[str, Any] | None = None


def load_inputs(folder: Path) -> Inputs:
    """The committed documents of ``folder`` (``benchmarks/results``)."""

    def read(name: str) -> dict[str, Any] | None:
        path = folder / name
        return json.loads(path.read_text()) if path.is_file() else None

    sweeps = {k: d for k, f in SWEEP_FILES.items() if (d := read(f)) is not None}
    paper = read("paper.json")
    if paper is None:
        raise SystemExit(f"{folder}: no paper.json")
    return Inputs(
        paper,
        read("paper-random.json"),
        read("tunnels.json"),
        read("tunnels-random.json"),
        sweeps,
        read("paper-carried.json"),
        read("paper-carried-random.json"),
    )


def keep_sweep(source: Path, target: Path) -> None:
    """``source`` (a sweep's results.json) without the resume keys, which hold local paths."""
    doc = json.loads(source.read_text())
    doc["runs"] = [{k: v for k, v in row.items() if k != "point"} for row in doc["runs"]]
    target.write_text(json.dumps(doc, indent=1) + "\n")


def _stat(stat: dict[str, Any], digits: int = 0) -> str:
    if stat["mean"] is None:
        return "-"
    ci = f" ± {stat['ci95']:.{digits}f}" if stat["ci95"] is not None else ""
    return f"{stat['mean']:.{digits}f}{ci}"


def _order(sc: dict[str, Any], metric: str) -> list[str]:
    """Planners of one scenario, best mean first (unreached last)."""
    res = sc["results"]
    return sorted(res, key=lambda a: (res[a][metric]["mean"] is None, res[a][metric]["mean"] or 0))


def _clear_leaders(sc: dict[str, Any], metric: str) -> list[str]:
    """Planners no other planner clearly beats (disjoint 95 % intervals) on ``metric``."""
    res = sc["results"]
    return [
        a
        for a in res
        if not any(
            compare(res[b][metric], res[a][metric], False) == (True, "") for b in res if b != a
        )
    ]


def leader_counts(doc: dict[str, Any]) -> list[str]:
    """Per metric: on how many scenarios each planner is not clearly beaten (no other planner's
    95 % interval wholly below its own), most first."""
    lines = []
    n = len(doc["scenarios"])
    for metric, label in SWEPT:
        counts = {a: 0 for a in doc["algorithms"]}
        for sc in doc["scenarios"]:
            for a in _clear_leaders(sc, metric):
                counts[a] += 1
        order = sorted(counts, key=lambda a: -counts[a])
        lines.append(
            f"- Steps to {label}: not clearly beaten on (of {n} layouts, {doc['runs']} runs): "
            + ", ".join(f"{a} {counts[a]}" for a in order)
            + "."
        )
    return lines


def placement_section(fixed: dict[str, Any], drawn: dict[str, Any]) -> list[str]:
    """Steps to all victims per map and planner with the file's victims and with victims drawn
    per run, and which planners lead under each."""
    algs = fixed["algorithms"]
    metric = "steps_to_all_victims"
    lines = [
        "Mean ± 95 % CI steps to all victims (the one victim on maze maps), "
        f"{fixed['runs']} runs each; first line of a cell: the file's placement, second: "
        "drawn per run.",
        "",
        "| Map | " + " | ".join(algs) + " |",
        "|---|" + "---|" * len(algs),
    ]
    by_name = {sc["name"]: sc for sc in drawn["scenarios"]}
    for sc in fixed["scenarios"]:
        other = by_name[sc["name"]]
        cells = [
            f"{_stat(sc['results'][a][metric])}<br>{_stat(other['results'][a][metric])}"
            for a in algs
        ]
        lines.append(f"| {sc['name']} | " + " | ".join(cells) + " |")
    lines += ["", "Not clearly beaten (no planner's 95 % interval lies wholly below its own):", ""]
    for sc in fixed["scenarios"]:
        a, b = _clear_leaders(sc, metric), _clear_leaders(by_name[sc["name"]], metric)
        lines.append(
            f"- {sc['name']}: fixed {', '.join(a)} ({len(a)} of {len(algs)}); "
            f"drawn {', '.join(b)} ({len(b)} of {len(algs)})."
        )
    for name, doc in (("fixed", fixed), ("drawn", drawn)):
        means = suite_means(doc, metric)
        order = sorted(means, key=means.get)
        lines.append(
            f"- Suite mean over the six maps, {name} placement: "
            + ", ".join(f"{a} {means[a]:.0f}" for a in order)
            + "."
        )
    return lines


def _fit(paper: float, steps: float | None, moves: float | None) -> str:
    """Which of our two units is closer to the paper's number (ratio nearest 1)."""
    if steps is None or moves is None:
        return "-"
    off_steps, off_moves = abs(math.log(paper / steps)), abs(math.log(paper / moves))
    if math.isclose(steps, moves):
        return "either (1 UAV)"
    return "moves" if off_moves < off_steps else "joint steps"


def units_section(doc: dict[str, Any]) -> list[str]:
    """Our gwo-iql, gwo and random in joint steps and in summed moves beside the paper's Tables
    1-2, and which unit each of the paper's columns fits."""
    lines = [
        "Paper = the paper's Table 1-2 value (its method); ours = gwo-iql's mean ± 95 % CI with "
        "victims drawn per run, in joint steps and in moves summed over the UAVs (explored: "
        "cells after that many joint steps / moves). Fits = the unit whose value is nearer the "
        "paper's (by ratio); with one UAV the two units differ only by holds. The count below "
        "the table takes the paper's gwo, random and gwo-iql rows against ours.",
        "",
        "| Map | Planner | column | paper | ours: joint steps | ours: moves | fits |",
        "|---|---|---|---|---|---|---|",
    ]
    tally: dict[str, dict[str, int]] = {}
    for sc in doc["scenarios"]:
        paper_rows = PAPER_TABLES.get(sc["name"])
        if paper_rows is None:
            continue
        marks = list(sc["results"][OURS]["explored_at"])
        for alg, values in paper_rows.items():
            res = sc["results"][alg]
            columns = [
                (f"explored @{marks[0]}", res["explored_at"][marks[0]],
                 res["explored_at_moves"][marks[0]]),
                (f"explored @{marks[1]}", res["explored_at"][marks[1]],
                 res["explored_at_moves"][marks[1]]),
                ("steps for goal(s)", res["steps_to_all_victims"], res["moves_to_all_victims"]),
                ("steps to whole map", res["steps_to_full_map"], res["moves_to_full_map"]),
            ]  # fmt: skip
            for (label, st, mv), paper in zip(columns, values, strict=True):
                fit = _fit(paper, st["mean"], mv["mean"])
                key = "Table 1" if sc["agents"] == 1 else "Table 2"
                tally.setdefault(f"{key}: {label.split(' @')[0]}", {}).setdefault(fit, 0)
                tally[f"{key}: {label.split(' @')[0]}"][fit] += 1
                if alg == OURS:
                    lines.append(
                        f"| {sc['name']} | {alg} | {label} | {paper} | {_stat(st)} | "
                        f"{_stat(mv)} | {fit} |"
                    )
    lines += ["", "Counted over the table's maps and planners:", ""]
    for key, fits in tally.items():
        text = ", ".join(f"{k} {v}" for k, v in sorted(fits.items(), key=lambda kv: -kv[1]))
        lines.append(f"- {key}: {text}.")
    return lines


def learning_section(drawn: dict[str, Any], constants: dict[str, Any] | None) -> list[str]:
    """gwo against gwo-iql (the same GWO draws, so the difference is the learner's), and the
    per-action reading of Algorithm 1 from the constants sweep."""
    lines = [
        "gwo and gwo-iql draw GWO's random numbers from the same stream and the learner from its "
        "own. With a fresh table the learner prefers no action until a move is refused (a "
        "victim's reward lands in a state the UAV then leaves for good, as the victim count is "
        "part of the state), so where no move is refused they make the same decisions run for "
        "run (one UAV: `tests/planning/test_gwo_qtable.py`); where UAVs meet, the learner's "
        "mask of occupied cells and the learned cost of refused moves make them differ. "
        f"Victims drawn per run, {drawn['runs']} runs:",
        "",
        "| Map | UAVs | metric | gwo | gwo-iql | gwo-iql - gwo | clear? |",
        "|---|---|---|---|---|---|---|",
    ]
    for sc in drawn["scenarios"]:
        for metric, label in SWEPT:
            a, b = sc["results"]["gwo"][metric], sc["results"][OURS][metric]
            beat, note = compare(b, a, False)
            diff = (
                "-" if a["mean"] is None or b["mean"] is None else f"{b['mean'] - a['mean']:+.0f}"
            )
            clear = "identical" if a == b else (f"no ({note})" if note else "yes")
            lines.append(
                f"| {sc['name']} | {sc['agents']} | {label} | {_stat(a)} | {_stat(b)} | {diff} "
                f"| {clear} |"
            )
    if constants is not None:
        lines += ["", *consult_lines(constants)]
    return lines


def carried_lines(pairs: list[tuple[str, dict[str, Any], dict[str, Any]]]) -> list[str]:
    """gwo-iql from fresh tables against gwo-iql from the tables of 20 carried missions (on the
    files' victims), per placement: what the table learns that one mission cannot."""
    runs = pairs[0][2]["runs"]
    lines = [
        "Over carried missions: gwo-iql starting from the tables one learner carried over 20 "
        "missions of each map (`swarmctl train`, episodes ending at the last victim, the files' "
        f"victims) against fresh tables, {runs} runs (`bench --qtables q-paper`; trained and run "
        f"at commit `{CARRIED_COMMIT}`):",
        "",
        "| Map | placement | metric | fresh | carried | carried - fresh | clear? |",
        "|---|---|---|---|---|---|---|",
    ]
    for placement, fresh_doc, carried_doc in pairs:
        fresh = {sc["name"]: sc for sc in fresh_doc["scenarios"]}
        for sc in carried_doc["scenarios"]:
            for metric, label in SWEPT:
                a, b = fresh[sc["name"]]["results"][OURS][metric], sc["results"][OURS][metric]
                known = a["mean"] is not None and b["mean"] is not None
                diff = f"{b['mean'] - a['mean']:+.0f}" if known else "-"
                _, note = compare(b, a, False)
                clear = "identical" if a == b else (f"no ({note})" if note else "yes")
                lines.append(
                    f"| {sc['name']} | {placement} | {label} | {_stat(a)} | {_stat(b)} | {diff} "
                    f"| {clear} |"
                )
    lines.append("")
    for placement, fresh_doc, carried_doc in pairs:
        fresh = {sc["name"]: sc for sc in fresh_doc["scenarios"]}
        rates = ", ".join(
            f"{sc['name']} {fresh[sc['name']]['results'][OURS]['success_rate']:.0%} -> "
            f"{sc['results'][OURS]['success_rate']:.0%}"
            for sc in carried_doc["scenarios"]
        )
        lines.append(f"- Runs that found every victim, {placement} placement, fresh -> carried: "
                     f"{rates}.")  # fmt: skip
    return lines


def _grid_points(sweep: dict[str, Any]) -> list[tuple[str, str, dict[str, Any], dict[str, Any]]]:
    """(map, planner, parameters, summary entry) of every point of a sweep."""
    return [
        (e["world"], e["algorithm"], json.loads(e["params"]) if e["params"] else {}, e)
        for e in sweep["summary"]
    ]


def consult_lines(constants: dict[str, Any]) -> list[str]:
    """Per map: gwo-iql with GWO consulted per target vs per exploratory action, the other
    constants at their defaults."""
    runs = constants["summary"][0]["runs"]
    lines = [
        "GWO consulted per target (our reading) or at every exploratory action (Algorithm 1, "
        f"line 6, read literally), other constants at their defaults, {runs} runs per point "
        "(`iql-constants` sweep):",
        "",
        "| Map | metric | per-target | per-action |",
        "|---|---|---|---|",
    ]
    rows: dict[tuple[str, str], dict[str, str]] = {}
    for world, _, params, entry in _grid_points(constants):
        rest = {k: v for k, v in params.items() if k != "consult"}
        if any(DEFAULTS.get(k) != v for k, v in rest.items()):
            continue
        for metric, label in SWEPT:
            rows.setdefault((world, label), {})[params.get("consult", "per-target")] = _stat(
                entry[metric]
            )
    for (world, label), cells in rows.items():
        lines.append(
            f"| {world} | {label} | {cells.get('per-target', '-')} | "
            f"{cells.get('per-action', '-')} |"
        )
    return lines


def grid_means(sweep: dict[str, Any], algorithm: str) -> GridMeans:
    """metric -> map -> the means of ``algorithm`` over the sweep's points."""
    out: GridMeans = {}
    for world, alg, _, entry in _grid_points(sweep):
        if alg != algorithm:
            continue
        for metric, _ in SWEPT:
            if entry[metric]["mean"] is not None:
                out.setdefault(metric, {}).setdefault(world, []).append(entry[metric]["mean"])
    return out


def _grids(inputs: Inputs) -> list[tuple[str, str, GridMeans]]:
    grids = []
    if "gwo-weights" in inputs.sweeps:
        for alg in ("gwo", OURS):
            grids.append(("GWO weights", alg, grid_means(inputs.sweeps["gwo-weights"], alg)))
    if "iql-constants" in inputs.sweeps:
        grids.append(
            ("Q-learning constants", OURS, grid_means(inputs.sweeps["iql-constants"], OURS))
        )
    return grids


def _mean_where(
    points: list[tuple[str, dict[str, Any], dict[str, Any]]],
    world: str,
    name: str,
    value: Any,
    metric: str,
) -> float | None:
    """Mean of ``metric`` over the points of ``world`` whose parameter ``name`` is ``value``."""
    xs = [
        e[metric]["mean"]
        for w, p, e in points
        if w == world and p[name] == value and e[metric]["mean"] is not None
    ]
    return sum(xs) / len(xs) if xs else None


def main_effects(sweep: dict[str, Any], algorithm: str) -> list[str]:
    """Per swept parameter and metric: the mean over maps of (mean over the points with one
    value - mean over the points with the other), the other parameters averaged out."""
    points = [(w, p, e) for w, a, p, e in _grid_points(sweep) if a == algorithm]
    names = sorted({k for _, p, _ in points for k in p})
    lines = [
        "| parameter | values | " + " | ".join(f"effect on {label}" for _, label in SWEPT) + " |",
        "|---|---|" + "---|" * len(SWEPT),
    ]
    for name in names:
        values = list(dict.fromkeys(p[name] for _, p, _ in points))
        if len(values) < 2:
            continue
        lo, hi = values[0], values[-1]
        cells = []
        for metric, _ in SWEPT:
            per_map = []
            for world in dict.fromkeys(w for w, _, _ in points):
                a = _mean_where(points, world, name, lo, metric)
                b = _mean_where(points, world, name, hi, metric)
                if a is not None and b is not None:
                    per_map.append(b - a)
            if per_map:
                cells.append(
                    f"{sum(per_map) / len(per_map):+.0f} (maps {min(per_map):+.0f} to "
                    f"{max(per_map):+.0f})"
                )
            else:
                cells.append("-")
        lines.append(f"| {name} | {lo} → {hi} | " + " | ".join(cells) + " |")
    return lines


def sensitivity_section(inputs: Inputs) -> list[str]:
    """How far the swept parameters move gwo and gwo-iql, against how far the planners at their
    defaults are apart."""
    drawn = inputs.paper_drawn
    assert drawn is not None
    grids = _grids(inputs)
    runs = {k: s["summary"][0]["runs"] for k, s in inputs.sweeps.items()}
    lines = [
        f"![sensitivity]({SENSITIVITY_FIGURE})",
        "",
        "Black: every planner at its defaults (victims drawn per run, "
        f"{drawn['runs']} runs, mean and 95 % CI). Dots: the mean of each grid point "
        + ", ".join(f"`{k}`: {n} runs per point" for k, n in runs.items())
        + " (`benchmarks/sweeps/*.yaml`, the same drawn victims for the same seed).",
        "",
        "Per map and metric: the span of a planner's means over a grid (max - min) against the "
        "span of the planners' means at their defaults (random left out, it is far behind "
        "everywhere), and where the best grid point of gwo-iql would rank among the others:",
        "",
        "| Map | metric | planners' span (best, worst) | "
        + " | ".join(f"{alg} over {label}" for label, alg, _ in grids)
        + " | best gwo-iql point ranks |",
        "|---|---|---|" + "---|" * len(grids) + "---|",
    ]
    spans: dict[str, list[float]] = {}
    for sc in drawn["scenarios"]:
        for metric, label in SWEPT:
            res = {a: r[metric]["mean"] for a, r in sc["results"].items() if a != "random"}
            known = {a: m for a, m in res.items() if m is not None}
            if not known:
                continue
            best, worst = min(known, key=known.get), max(known, key=known.get)
            span = known[worst] - known[best]
            cells = []
            best_ours = None
            for label_g, alg, means in grids:
                values = means.get(metric, {}).get(sc["name"], [])
                if not values:
                    cells.append("-")
                    continue
                width = max(values) - min(values)
                spans.setdefault(f"{alg} over {label_g}", []).append(width / span if span else 0)
                cells.append(f"{width:.0f} ({min(values):.0f}-{max(values):.0f})")
                if alg == OURS:
                    best_ours = min(values) if best_ours is None else min(best_ours, min(values))
            rank = "-"
            if best_ours is not None:
                others = [m for a, m in known.items() if a not in (OURS,)]
                rank = f"{1 + sum(m < best_ours for m in others)} of {len(others) + 1}"
            lines.append(
                f"| {sc['name']} | {label} | {span:.0f} ({best} {known[best]:.0f}, "
                f"{worst} {known[worst]:.0f}) | " + " | ".join(cells) + f" | {rank} |"
            )
    lines += ["", "In short:", ""]
    for key, ratios in spans.items():
        ratios = sorted(ratios)
        lines.append(
            f"- {key}: its span is {ratios[len(ratios) // 2]:.2f} of the planners' span at the "
            f"median map-metric (from {ratios[0]:.2f} to {ratios[-1]:.2f})."
        )
    for metric, label in SWEPT:
        halves = sorted(
            e[metric]["ci95"]
            for sweep in inputs.sweeps.values()
            for e in sweep["summary"]
            if e[metric]["ci95"] is not None
        )
        if halves:
            lines.append(
                f"- Noise: the median 95 % half-width of one grid point's mean is "
                f"{halves[len(halves) // 2]:.0f} steps to {label}, so two points closer than "
                "about that are not told apart, and part of every span above is noise."
            )
    lines.append(
        "- The best gwo-iql point is picked after the fact from few runs per point, so its rank "
        "flatters the method: it is the most the weights could give, not a tuned result."
    )
    for name, alg in (("gwo-weights", OURS), ("iql-constants", OURS)):
        if name in inputs.sweeps:
            lines += ["", f"Main effects on {alg} (`{name}`; mean over maps, steps):", ""]
            lines += main_effects(inputs.sweeps[name], alg)
    return lines


def _header(inputs: Inputs, date: str, commit: str | None) -> list[str]:
    docs = [
        ("paper.json", inputs.paper),
        ("paper-random.json", inputs.paper_drawn),
        ("tunnels.json", inputs.tunnels),
        ("tunnels-random.json", inputs.tunnels_drawn),
        ("paper-carried.json", inputs.carried),
        ("paper-carried-random.json", inputs.carried_drawn),
    ]
    command = [TRAIN_COMMAND] if inputs.carried or inputs.carried_drawn else []
    command += [
        f"{d['command']} --json benchmarks/results/{name}" for name, d in docs if d is not None
    ]
    command += ["mkdir -p OUT"] if inputs.sweeps else []  # sweep --out wants its folder's parent
    command += [
        f"swarmctl sweep benchmarks/sweeps/{name}.yaml --out OUT/{name} --jobs 2"
        for name in inputs.sweeps
    ]
    sweeps = "".join(f" --sweep {name}=OUT/{name}" for name in inputs.sweeps)
    walls = ", ".join(
        f"{name.removesuffix('.json')} {d['wall_time_s']:.0f} s" for name, d in docs if d
    )
    return [
        "# Results: the paper suite and the tunnel suite",
        "",
        f"Produced by (on a shared {os.cpu_count()}-CPU machine; compute times are indicative):",
        "",
        "```",
        *command,
        "python benchmarks/paper_results.py benchmarks/results"
        + sweeps
        + (f" --commit {commit}" if commit else "")
        + f"   # {date}",
        "```",
        "",
        (f"Code: commit `{commit}` with no uncommitted changes. " if commit else "")
        + f"Wall time of the bench runs: {walls}. See `docs/bench.md` for the metrics and the "
        "two step units (joint steps, moves summed over the UAVs). Learning is online: every "
        "run starts gwo-iql and iql from fresh Q-tables (carrying tables over missions is "
        "measured in `docs/learning.md`). The lower bounds are the oracle's "
        "(`docs/algorithms.md`, Oracle bounds). Readings of what the paper leaves open, with "
        "the measured effect of the alternatives: `docs/algorithms.md`.",
        "",
    ]


def ordering_part(doc: dict[str, Any], title: str) -> list[str]:
    parts = [
        f"## Where the paper's ordering holds: {title}",
        "",
        f"The paper reports its method ({OURS}) ahead of every baseline on every map. Here, "
        "per baseline and metric (beats = reached the metric in more runs, or in as many runs "
        'with a better mean; "within CI" = the two 95 % intervals overlap, so the order is '
        f"not established by {doc['runs']} runs):",
        "",
        "In short:",
        "",
        *summary(doc),
        "",
        f"Rank of {OURS} among all algorithms (1 = best):",
        "",
        *rank_table(doc),
        "",
        "Per baseline:",
        *ordering_statements(doc),
    ]
    return parts


def render(inputs: Inputs, date: str, commit: str | None = None) -> str:
    doc, drawn, tunnels = inputs.paper, inputs.paper_drawn, inputs.tunnels
    parts = _header(inputs, date, commit)
    if drawn is not None:
        parts += ["## Victim placement decides the ordering", "", *placement_section(doc, drawn)]
        parts += ["", "## Two step units against the paper's tables", "", *units_section(drawn)]
        parts += ["", "## What learning changes: gwo against gwo-iql", ""]
        parts += learning_section(drawn, inputs.sweeps.get("iql-constants"))
        pairs = [
            (name, fresh, carried)
            for name, fresh, carried in (
                ("files'", doc, inputs.carried),
                ("drawn", drawn, inputs.carried_drawn),
            )
            if carried is not None
        ]
        if pairs:
            parts += ["", *carried_lines(pairs)]
        if inputs.sweeps:
            parts += ["", "## Sensitivity: the method or the weights", ""]
            parts += sensitivity_section(inputs)
        parts += [""]
    if COORDINATED in doc["algorithms"]:
        parts += ["## `coordinated` against issue 9's targets", ""]
        parts += [
            "Gain = fewer steps than the other planner of smallest suite mean (the mean over "
            "scenarios of the per-scenario means); worst = the largest per-scenario ratio of "
            "`coordinated`'s mean to the best other planner's mean on that scenario; the bound "
            "column is the suite mean of `coordinated`'s mean ÷ the scenario's lower bound. "
            "Victims as the mission files place them.",
            "",
            "Paper suite:",
            "",
        ]
        parts += targets_table(doc, COORDINATED, None)
        if tunnels is not None:
            parts += ["", "Tunnel suite:", ""]
            parts += targets_table(tunnels, COORDINATED, TUNNEL_BOUNDS)
        for title, suite, bounds in (
            ("Paper suite, victims drawn per run:", drawn, None),
            ("Tunnel suite, victims drawn per run:", inputs.tunnels_drawn, TUNNEL_BOUNDS),
        ):
            if suite is not None and COORDINATED in suite["algorithms"]:
                parts += ["", title, ""] + targets_table(suite, COORDINATED, bounds)
        parts += ["", WHY.rstrip("\n"), *drawn_lines(drawn, inputs.tunnels_drawn), BOUNDS_SLACK]
    figure_docs = {"paper": doc} | ({"tunnels": tunnels} if tunnels else {})
    ranked = figure_docs | ({"paper, drawn victims": drawn} if drawn else {})
    ranked |= {"tunnels, drawn victims": inputs.tunnels_drawn} if inputs.tunnels_drawn else {}
    parts += ["## Which planner measures best", ""] + ranking(ranked) + [""]
    parts += [
        "## Steps per planner over all scenarios",
        "",
        f"![steps per planner]({FIGURE})",
        "",
        "Each box: one planner's mean steps ÷ the scenario's lower bound over the scenarios of "
        f"a suite ({', '.join(figure_docs)}; victims as the files place them); log scale, "
        "1 = the bound.",
        "",
        "How tight the bounds are (best planner's mean ÷ bound):",
        "",
    ]
    for name, d in figure_docs.items():
        parts += [f"{name}:", ""] + bound_tightness(d) + [""]
    parts += ["## The paper suite, victims as the files place them", "", markdown_tables(doc)]
    if drawn is not None:
        parts += ["## The paper suite, victims drawn per run", "", markdown_tables(drawn)]
    parts += ordering_part(doc, "victims as the files place them")
    if drawn is not None:
        parts += ["", *ordering_part(drawn, "victims drawn per run")]
    for suite, title in ((tunnels, "files' victims"), (inputs.tunnels_drawn, "victims drawn")):
        if suite is None:
            continue
        parts += [
            "",
            f"## The tunnel suite, {title}",
            "",
            f"Mean steps to all victims / to the whole map over {suite['runs']} runs (seed "
            f"{suite['seed']}..); (k/n) = only k of n runs reached it. Layouts: "
            "`missions/README.md`.",
            "",
        ]
        parts += tunnel_table(suite)
        parts += ["", *leader_counts(suite)]
    return "\n".join(parts) + "\n"


def write_all(
    inputs: Inputs, out: Path, date: str, commit: str | None, figure: bool = True
) -> None:
    """The document and, next to it, its figures."""
    out.write_text(render(inputs, date, commit))
    if figure:
        path = out.parent / FIGURE
        path.parent.mkdir(parents=True, exist_ok=True)
        figure_docs = {"paper": inputs.paper} | (
            {"tunnels": inputs.tunnels} if inputs.tunnels else {}
        )
        steps_figure(figure_docs, path)
        if inputs.paper_drawn is not None and inputs.sweeps:
            metrics = tuple(m for m, _ in SWEPT)
            sensitivity_figure(
                inputs.paper_drawn, _grids(inputs), out.parent / SENSITIVITY_FIGURE, metrics
            )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="the JSON documents (benchmarks/results)")
    parser.add_argument(
        "--sweep",
        action="append",
        default=[],
        metavar="NAME=DIR",
        help=f"copy a sweep's results into the folder first ({', '.join(SWEEP_FILES)})",
    )
    parser.add_argument("--out", type=Path, default=Path("docs/results.md"))
    parser.add_argument("--commit", help="the commit the run was made from, for the record")
    parser.add_argument("--date", help="the date to record (default: now, UTC)")
    args = parser.parse_args(argv)
    for item in args.sweep:
        name, _, directory = item.partition("=")
        if name not in SWEEP_FILES or not directory:
            parser.error(f"--sweep {item}: expected NAME=DIR with NAME in {', '.join(SWEEP_FILES)}")
        keep_sweep(Path(directory) / "results.json", args.folder / SWEEP_FILES[name])
    inputs = load_inputs(args.folder)
    date = args.date or datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    write_all(inputs, args.out, date, args.commit)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
