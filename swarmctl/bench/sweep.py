"""``swarmctl sweep SWEEP.yaml``: every run of a grid, on this machine or on Ray (docs/sweep.md).

Each finished run is appended to ``OUT/runs.jsonl`` at once, so an interrupted sweep loses
only the runs in flight: started again with the same file and ``--out``, it runs only what is
missing. At the end: ``OUT/results.json`` (every run and the summary), ``OUT/results.csv``
(every run) and the summary table on stdout. Run ``r`` of a point uses seed ``seed + r``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path
from typing import Any

from swarmctl.bench.command import Progress, add_executor_arguments
from swarmctl.bench.executors import make_executor
from swarmctl.bench.simulate import run_mission
from swarmctl.bench.stats import summarize
from swarmctl.bench.sweepspec import Point, SweepSpec, load_sweep
from swarmctl.errors import UserError
from swarmctl.mission import Mission, load_mission

METRICS = (
    "steps",
    "steps_to_first_victim",
    "steps_to_all_victims",
    "steps_to_full_map",
    "moves_to_first_victim",
    "moves_to_all_victims",
    "moves_to_full_map",
    "collisions",
    "revisits",
    "success",
    "done_reason",
)


@lru_cache(maxsize=64)
def _base_mission(world: str, kind: str, agents: int | None, victims: int) -> Mission:
    if kind == "mission":
        return load_mission(world)
    from swarmctl.envs.worlds import world_mission

    source: Any = json.loads(world) if kind == "generate" else world
    return world_mission(source, agents=agents or 4, victims=victims)


def point_mission(
    point: Point, victims: int, max_steps: int | None, placement: str = "file"
) -> Mission:
    """The mission of a grid point: fleet cut to ``agents`` UAVs, sensor range replaced,
    victims drawn per run when ``placement`` is ``random``."""
    world = point.world if isinstance(point.world, str) else json.dumps(point.world, sort_keys=True)
    try:
        mission = _base_mission(world, point.world_kind, point.agents, victims)
    except ValueError as exc:
        raise UserError(f"world {world}: {exc}") from None
    if point.world_kind == "mission" and point.agents is not None:
        if point.agents > len(mission.fleet):
            raise UserError(
                f"fleet_sizes: {point.agents} UAVs, but {mission.name} has {len(mission.fleet)}"
            )
        mission = dataclasses.replace(mission, fleet=mission.fleet[: point.agents])
    if point.sensor_range is not None:
        sensor = dataclasses.replace(mission.sensor, range_cells=point.sensor_range)
        mission = dataclasses.replace(mission, sensor=sensor)
    if max_steps is not None:
        limits = dataclasses.replace(mission.limits, max_steps=max_steps)
        mission = dataclasses.replace(mission, limits=limits)
    if placement == "random":
        try:
            mission = mission.with_random_victims()
        except ValueError as exc:
            raise UserError(f"victim_placement: {mission.name}: {exc}") from None
    return mission


def sweep_run(
    point: Point,
    victims: int,
    max_steps: int | None,
    stop_when: str,
    seed: int,
    placement: str = "file",
) -> dict[str, Any]:
    """Worker entry point: one run of one grid point."""
    mission = point_mission(point, victims, max_steps, placement)
    own = mission.planner.params if point.algorithm == mission.planner.algorithm else {}
    params = {**own, **point.params}  # as bench: a mission's own planner keeps its parameters
    r = run_mission(mission, point.algorithm, seed, params, stop_when=stop_when)
    return {k: getattr(r, k) for k in METRICS}


def _read_done(runs_file: Path, digest: str) -> dict[tuple[str, int], dict[str, Any]]:
    done: dict[tuple[str, int], dict[str, Any]] = {}
    if not runs_file.exists():
        return done
    lines = runs_file.read_text(encoding="utf-8").splitlines()
    for n, line in enumerate(lines, 1):
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            if n == len(lines):
                break  # a line cut by the interruption: that run is simply run again
            raise UserError(f"{runs_file}:{n}: not a run record") from None
        if row.get("sweep") != digest:
            raise UserError(
                f"{runs_file}: written by another sweep (the sweep file changed?): give a new --out"
            )
        done[(row["point"], row["run"])] = row
    return done


def run_sweep(
    spec: SweepSpec, out: Path, executor: Any, progress: Any = None
) -> list[dict[str, Any]]:
    """Run what ``out/runs.jsonl`` does not hold yet; every run's row, in grid order."""
    out.mkdir(parents=True, exist_ok=True)
    runs_file = out / "runs.jsonl"
    done = _read_done(runs_file, spec.digest)
    for point in spec.points:  # every mistake in the grid shows here, before any run
        point_mission(point, spec.victims, spec.max_steps, spec.victim_placement)
    todo = [(p, r) for p in spec.points for r in range(spec.runs) if (p.key, r) not in done]
    if done and progress is not None:
        print(
            f"sweep: resuming, {len(done)} of {spec.total_runs} runs already done", file=sys.stderr
        )
    tasks = [
        (
            sweep_run,
            (p, spec.victims, spec.max_steps, spec.stop_when, spec.seed + r, spec.victim_placement),
        )
        for p, r in todo
    ]
    with runs_file.open("a", encoding="utf-8") as f:
        for i, metrics in executor.run(tasks):
            point, r = todo[i]
            row = {"sweep": spec.digest, "point": point.key, "run": r, "seed": spec.seed + r}
            row.update(point.label())
            row.update(metrics)
            f.write(json.dumps(row) + "\n")
            f.flush()
            done[(point.key, r)] = row
            if progress is not None:
                progress(len(done), spec.total_runs)
    return [done[(p.key, r)] for p in spec.points for r in range(spec.runs)]


def summary_rows(spec: SweepSpec, rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per grid point: runs, successes, mean (95 % CI) steps to all victims and to the map."""
    by_point: dict[str, list[dict[str, Any]]] = {}
    for row in rows:
        by_point.setdefault(row["point"], []).append(row)
    out = []
    for p in spec.points:
        runs = by_point.get(p.key, [])
        entry = dict(p.label())
        entry["runs"] = len(runs)
        entry["success"] = sum(bool(r["success"]) for r in runs)
        for metric in ("steps_to_all_victims", "steps_to_full_map", "collisions"):
            entry[metric] = summarize(r[metric] for r in runs).as_dict()
        out.append(entry)
    return out


def _cell(s: dict[str, Any]) -> str:
    if s["mean"] is None:
        return "-"
    ci = f" ± {s['ci95']:.0f}" if s["ci95"] is not None else ""
    return f"{s['mean']:.0f}{ci} ({s['runs']})"


def markdown(summary: list[dict[str, Any]]) -> str:
    head = "| world | algorithm | params | UAVs | sensor | success | to all victims | to map |"
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for s in summary:
        lines.append(
            f"| {s['world']} | {s['algorithm']} | {s['params'] or '-'} "
            f"| {s['agents'] or '-'} | {s['sensor_range'] or '-'} | {s['success']}/{s['runs']} "
            f"| {_cell(s['steps_to_all_victims'])} | {_cell(s['steps_to_full_map'])} |"
        )
    return "\n".join(lines) + "\n"


def _write_outputs(out: Path, spec: SweepSpec, rows: list[dict[str, Any]]) -> str:
    summary = summary_rows(spec, rows)
    doc = {"sweep": spec.name, "digest": spec.digest, "runs": rows, "summary": summary}
    (out / "results.json").write_text(json.dumps(doc, indent=1) + "\n")
    fields = ["run", "seed", "world", "algorithm", "params", "agents", "sensor_range", *METRICS]
    with (out / "results.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return markdown(summary)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep", type=Path, metavar="SWEEP.yaml")
    parser.add_argument(
        "--out", type=Path, help="results directory (default: SWEEP-results next to the file)"
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes (local executor)")
    add_executor_arguments(parser)


def run(args: argparse.Namespace) -> int:
    spec = load_sweep(args.sweep)
    out = args.out or args.sweep.with_name(f"{args.sweep.stem}-results")
    if out.exists() and not out.is_dir():
        raise UserError(f"--out: {out} is not a directory")
    if not out.resolve().parent.is_dir():
        raise UserError(f"--out: directory of {out} does not exist")
    executor = make_executor(args.executor, args.jobs, args.address)
    try:
        rows = run_sweep(spec, out, executor, Progress(sys.stderr, label="sweep", unit="runs"))
    finally:
        executor.close()
    sys.stdout.write(_write_outputs(out, spec, rows))
    print(f"sweep: {spec.total_runs} runs of {len(spec.points)} points in {out}", file=sys.stderr)
    return 0
