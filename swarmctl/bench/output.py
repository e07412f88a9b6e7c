"""Turn bench runs into the summary document (``--json``), the paper's tables and a per-run CSV.

The summary document is the one source for the tables, so a table can be re-rendered from a
saved JSON file. Its schema is in ``docs/bench.md``.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING, Any

from swarmctl.bench.stats import summarize

if TYPE_CHECKING:
    from swarmctl.bench.runs import BenchResult, RunRecord, ScenarioRuns

Doc = dict[str, Any]


def _ratio(value: int | None, bound: int | None) -> float | None:
    if value is None or not bound:
        return None
    return value / bound


def _algorithm_summary(scenario: ScenarioRuns, records: list[RunRecord]) -> Doc:
    lb = scenario.lower_bound
    dt = scenario.step_duration_s

    def s(values: list[Any]) -> Doc:
        return summarize(values).as_dict()

    def seconds(steps: list[int | None]) -> Doc:
        return s([None if v is None else v * dt for v in steps])

    all_victims = [r.steps_to_all_victims for r in records]
    full_map = [r.steps_to_full_map for r in records]
    victim_bounds = [_victim_bound(r, lb.steps_to_all_victims) for r in records]
    return {
        "steps_to_first_victim": s([r.steps_to_first_victim for r in records]),
        "steps_to_all_victims": s(all_victims),
        "steps_to_full_map": s(full_map),
        "moves_to_first_victim": s([r.moves_to_first_victim for r in records]),
        "moves_to_all_victims": s([r.moves_to_all_victims for r in records]),
        "moves_to_full_map": s([r.moves_to_full_map for r in records]),
        "explored_at": {
            str(mark): s([r.explored_at(mark) for r in records]) for mark in scenario.explored_marks
        },
        "explored_at_moves": {
            str(mark): s([r.explored_after_moves(mark) for r in records])
            for mark in scenario.explored_marks
        },
        "mission_time_s": {
            "to_all_victims": seconds(all_victims),
            "to_full_map": seconds(full_map),
        },
        "compute_time_s": s([r.compute_time_s for r in records]),
        "collisions": s([r.collisions for r in records]),
        "revisits": s([r.revisits for r in records]),
        "decisions": s([r.decisions for r in records]),
        "success_rate": sum(r.success for r in records) / len(records) if records else 0.0,
        "ratio_to_bound": {
            "steps_to_all_victims": s(
                [_ratio(v, b) for v, b in zip(all_victims, victim_bounds, strict=True)]
            ),
            "steps_to_full_map": s([_ratio(v, lb.steps_to_full_map) for v in full_map]),
        },
    }


def _victim_bound(record: RunRecord, scenario_bound: int | None) -> int | None:
    """The run's own bound when its victims were drawn for it, else the scenario's."""
    return scenario_bound if record.bound_all_victims is None else record.bound_all_victims


def _scenario_victim_bound(sc: ScenarioRuns) -> float | None:
    """The scenario's victim bound; for victims drawn per run, the mean of the runs' bounds
    (every algorithm's run ``r`` has the same victims, so one algorithm's runs suffice)."""
    if not sc.victims_drawn:
        return sc.lower_bound.steps_to_all_victims
    first = sc.records[0].algorithm if sc.records else None
    bounds = [r.bound_all_victims for r in sc.records if r.algorithm == first]
    known = [b for b in bounds if b is not None]
    return sum(known) / len(known) if known and len(known) == len(bounds) else None


def summary_doc(result: BenchResult, command: str) -> Doc:
    """The ``--json`` document: per scenario, per algorithm, mean/CI/runs of every metric."""
    config = result.config
    scenarios = []
    for sc in result.scenarios:
        scenarios.append(
            {
                "name": sc.name,
                "agents": sc.agents,
                "victims": sc.victims,
                "max_steps": sc.max_steps,
                "step_duration_s": sc.step_duration_s,
                "victims_placement": "drawn" if sc.victims_drawn else "fixed",
                "lower_bound": {
                    "steps_to_all_victims": _scenario_victim_bound(sc),
                    "steps_to_full_map": sc.lower_bound.steps_to_full_map,
                },
                "results": {
                    alg: _algorithm_summary(sc, sc.by_algorithm(alg)) for alg in config.algorithms
                },
            }
        )
    return {
        "command": command,
        "seed": config.seed,
        "runs": config.runs,
        "algorithms": list(config.algorithms),
        "max_steps": config.max_steps,
        "victims": config.victims,
        "wall_time_s": result.wall_time_s,
        "scenarios": scenarios,
    }


def _fmt(stat: Doc, total: int, digits: int = 0) -> str:
    """``mean ± ci`` and, when some runs did not reach the metric, ``(reached/total)``."""
    if stat["mean"] is None:
        return f"— (0/{total})"
    text = f"{stat['mean']:.{digits}f}"
    if stat["ci95"] is not None:
        text += f" ± {stat['ci95']:.{digits}f}"
    if stat["runs"] < total:
        text += f" ({stat['runs']}/{total})"
    return text


def _table(doc: Doc, scenarios: list[Doc], multi: bool) -> str:
    total = doc["runs"]
    marks = scenarios[0]["results"][doc["algorithms"][0]]["explored_at"].keys()
    goal = "Steps for all goals" if multi else "Steps for goal"
    goal_time = "Time to all goals (s)" if multi else "Time to goal (s)"
    goal_moves = "Moves for all goals" if multi else "Moves for goal"
    head = ["Map"] + (["Agents"] if multi else []) + ["Algorithm"]
    head += [f"Explored @{m}" for m in marks]
    head += [f"Explored @{m} moves" for m in marks] if multi else []
    head += [goal, "Steps to whole map", goal_moves, "Moves to whole map"]
    head += [goal_time, "Time to whole map (s)"]
    head += ["Compute (s)", "Collisions", "Goal ÷ bound", "Map ÷ bound", "Success"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def row(sc: Doc, cells: list[str]) -> None:
        lead = [sc["name"]] + ([str(sc["agents"])] if multi else [])
        lines.append("| " + " | ".join(lead + cells) + " |")

    for sc in scenarios:
        lb = sc["lower_bound"]
        dt = sc["step_duration_s"]

        def bound(v: int | None, scale: float = 1.0) -> str:
            return "—" if v is None else f"{v * scale:.0f}"

        row(
            sc,
            ["*lower bound*"]
            + [""] * len(marks) * (2 if multi else 1)
            + [bound(lb["steps_to_all_victims"]), bound(lb["steps_to_full_map"])]
            + ["", ""]
            + [bound(lb["steps_to_all_victims"], dt), bound(lb["steps_to_full_map"], dt)]
            + ["", "", "1.00", "1.00", ""],
        )
        for alg, res in sc["results"].items():
            row(
                sc,
                [alg]
                + [_fmt(res["explored_at"][m], total) for m in marks]
                + ([_fmt(res["explored_at_moves"][m], total) for m in marks] if multi else [])
                + [_fmt(res["steps_to_all_victims"], total), _fmt(res["steps_to_full_map"], total)]
                + [_fmt(res["moves_to_all_victims"], total), _fmt(res["moves_to_full_map"], total)]
                + [_fmt(res["mission_time_s"]["to_all_victims"], total)]
                + [_fmt(res["mission_time_s"]["to_full_map"], total)]
                + [_fmt(res["compute_time_s"], total, 2), _fmt(res["collisions"], total, 1)]
                + [_fmt(res["ratio_to_bound"]["steps_to_all_victims"], total, 2)]
                + [_fmt(res["ratio_to_bound"]["steps_to_full_map"], total, 2)]
                + [f"{res['success_rate']:.0%}"],
            )
    return "\n".join(lines)


def markdown_tables(doc: Doc) -> str:
    """Table 1 (single-agent scenarios) and Table 2 (multi-agent), in the paper's layout plus
    compute time, collisions, ratio to the oracle bound and success rate."""
    single = [s for s in doc["scenarios"] if s["agents"] == 1]
    multi = [s for s in doc["scenarios"] if s["agents"] > 1]
    drawn = doc.get("victims") == "random" or any(
        s.get("victims_placement") == "drawn" for s in doc["scenarios"]
    )
    note = (
        f"mean ± 95 % CI over {doc['runs']} runs (seed {doc['seed']}..); "
        "steps are joint steps, moves the UAVs' moves summed; "
        + ("victims drawn per run (the bound row: mean of the runs' bounds); " if drawn else "")
        + "(k/n) = only k of n runs reached it, the others are excluded from the mean; "
        "times are mission (flight) time"
    )
    parts = []
    if single:
        parts.append("Table 1: single agent, single goal\n\n" + _table(doc, single, multi=False))
    if multi:
        parts.append("Table 2: multi-agent, multiple goals\n\n" + _table(doc, multi, multi=True))
    return "\n\n".join(parts + [note]) + "\n"


CSV_FIELDS = (
    "scenario", "agents", "victims", "algorithm", "run", "seed", "steps",
    "steps_to_first_victim", "steps_to_all_victims", "steps_to_full_map",
    "moves_to_first_victim", "moves_to_all_victims", "moves_to_full_map", "bound_all_victims",
    "explored_at_50", "explored_at_100", "explored_at_200", "reachable_cells",
    "collisions", "revisits", "decisions", "compute_time_s", "mission_time_s",
    "success", "done_reason",
)  # fmt: skip


def write_csv(result: BenchResult, path: Path) -> None:
    """One row per run; empty cells for metrics the run did not reach."""
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for sc in result.scenarios:
            for r in sc.records:
                writer.writerow(
                    {
                        "scenario": sc.name,
                        "agents": sc.agents,
                        "victims": sc.victims,
                        "algorithm": r.algorithm,
                        "run": r.run,
                        "seed": r.seed,
                        "steps": r.steps,
                        "steps_to_first_victim": r.steps_to_first_victim,
                        "steps_to_all_victims": r.steps_to_all_victims,
                        "steps_to_full_map": r.steps_to_full_map,
                        "moves_to_first_victim": r.moves_to_first_victim,
                        "moves_to_all_victims": r.moves_to_all_victims,
                        "moves_to_full_map": r.moves_to_full_map,
                        "bound_all_victims": _victim_bound(r, sc.lower_bound.steps_to_all_victims),
                        "explored_at_50": r.explored_at(50),
                        "explored_at_100": r.explored_at(100),
                        "explored_at_200": r.explored_at(200),
                        "reachable_cells": r.reachable_cells,
                        "collisions": r.collisions,
                        "revisits": r.revisits,
                        "decisions": r.decisions,
                        "compute_time_s": f"{r.compute_time_s:.6f}",
                        "mission_time_s": r.mission_time_s,
                        "success": int(r.success),
                        "done_reason": r.done_reason,
                    }
                )
