"""``swarmctl train``: fly a learner over repeated missions, carrying its Q-tables.

``swarmctl train MISSION.yaml --episodes 30 --algorithm gwo-iql --out q.npz`` writes the tables
(``bench --qtables q.npz`` and a mission's ``planner.qtable_in`` start from them), a learning-
curve PNG and a CSV of every episode; with ``--suite NAME`` or several files, ``--out`` is a
directory with one ``<mission>.npz`` each.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path
from statistics import mean

from swarmctl.bench.command import Progress
from swarmctl.bench.runs import chosen_missions
from swarmctl.errors import UserError
from swarmctl.planning.engine import STOP_WHEN
from swarmctl.training.episodes import LEARNING_ALGORITHMS, TrainConfig, TrainResult, train


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("missions", nargs="*", type=Path, metavar="MISSION.yaml")
    parser.add_argument("--suite", help="a bundled mission suite instead of files")
    parser.add_argument("--episodes", type=int, default=30, help="missions in a row per learner")
    parser.add_argument(
        "--algorithm", default="gwo-iql", help=f"the learner ({'|'.join(LEARNING_ALGORITHMS)})"
    )
    parser.add_argument("--learners", type=int, default=3, help="independent learners (band)")
    parser.add_argument("--seed", type=int, default=0, help="learner r, episode k: seed+1000r+k")
    parser.add_argument(
        "--stop-when", choices=STOP_WHEN, default="victims", help="when an episode ends"
    )
    parser.add_argument(
        "--no-baseline", action="store_true", help="skip the fresh-table runs at the same seeds"
    )
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument(
        "--out", type=Path, help="tables: F.npz (one mission) or DIR (several); default qtables"
    )
    parser.add_argument("--figure", type=Path, metavar="F.png", help="learning-curve figure")
    parser.add_argument("--csv", type=Path, metavar="F.csv", help="every episode, one row each")


def _outputs(args: argparse.Namespace, several: bool) -> tuple[Path, Path, Path]:
    out = args.out or Path("qtables" if several else "qtables.npz")
    if several and out.suffix == ".npz":
        raise UserError(f"--out: {out}: several missions need a directory, not a .npz file")
    if not several and out.suffix != ".npz":
        raise UserError(f"--out: {out}: expected a .npz file for one mission")
    if several and out.exists() and not out.is_dir():
        raise UserError(f"--out: {out} is not a directory")
    stem = out / "learning-curve" if several else out.with_suffix("")
    figure = args.figure or stem.with_name(stem.name + ".png")
    table = args.csv or stem.with_name(stem.name + ".csv")
    if not out.resolve().parent.is_dir():
        raise UserError(f"--out: directory of {out} does not exist")
    for flag, path in (("--figure", figure), ("--csv", table)):
        # the default ones go into the --out directory, which train creates
        if path.parent != out and not path.resolve().parent.is_dir():
            raise UserError(f"{flag}: directory of {path} does not exist")
    return out, figure, table


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    missions = chosen_missions(args.suite, args.missions)
    return TrainConfig(
        missions=missions,
        algorithm=args.algorithm,
        episodes=args.episodes,
        learners=args.learners,
        seed=args.seed,
        stop_when=args.stop_when,
        baseline=not args.no_baseline,
        jobs=args.jobs,
    )


def _window(values: list[list[int | None]], episodes: range) -> tuple[str, int, int]:
    got = [v for k in episodes for v in values[k] if v is not None]
    n = sum(len(values[k]) for k in episodes)
    return (f"{mean(got):.0f}" if got else "-"), len(got), n


def summary(result: TrainResult) -> str:
    """Markdown: per mission and mode, mean steps to all victims in the first and last five
    episodes (n/m = runs that found every victim)."""
    k = result.config.episodes
    w = min(5, k)
    lines = [
        f"| mission | tables | first {w} episodes | last {w} episodes |",
        "| --- | --- | --- | --- |",
    ]
    for name in result.names:
        for mode in result.config.modes:
            values = result.curve(name, mode)
            first = _window(values, range(w))
            last = _window(values, range(k - w, k))
            lines.append(
                f"| {name} | {mode} | {first[0]} ({first[1]}/{first[2]}) "
                f"| {last[0]} ({last[1]}/{last[2]}) |"
            )
    return "\n".join(lines) + "\n"


def write_csv(result: TrainResult, path: Path) -> None:
    fields = ["mission", "mode", "learner", "episode", "seed", "steps", "steps_to_all_victims"]
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(fields + ["done_reason"])
        for e in result.episodes:
            writer.writerow([getattr(e, k) for k in fields] + [e.done_reason])


def run(args: argparse.Namespace) -> int:
    from swarmctl.training.figure import learning_curve_figure

    config = config_from_args(args)
    out, figure, table = _outputs(args, len(config.missions) > 1)
    result = train(config, out, progress=Progress(sys.stderr, label="train", unit="episodes"))
    sys.stdout.write(summary(result))
    learning_curve_figure(result, figure)
    write_csv(result, table)
    print(
        f"train: {len(config.missions)} mission(s) x {config.learners} learners x "
        f"{config.episodes} episodes in {result.wall_time_s:.1f}s; tables {out}, "
        f"figure {figure}, episodes {table}",
        file=sys.stderr,
    )
    return 0
