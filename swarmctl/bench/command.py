"""``swarmctl bench``: run the planners headless on missions and print the paper's tables.

``swarmctl bench --suite paper --runs 20 --seed 0`` reproduces Tables 1-2 on the bundled paper
analogues, ``--suite tunnels`` runs the 36 generated tunnel layouts; ``swarmctl bench
MISSION.yaml ...`` does the same on any missions. Outputs: Markdown
tables on stdout, ``--json`` summary, ``--csv`` one row per run, ``--figures`` coverage PNGs.
The document format is in ``docs/bench.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path
from typing import IO

from swarmctl.bench.executors import EXECUTORS, make_executor
from swarmctl.bench.runs import VICTIM_PLACEMENTS, BenchConfig, chosen_missions, run_bench
from swarmctl.errors import UserError
from swarmctl.planning.registry import ALGORITHMS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("missions", nargs="*", type=Path, metavar="MISSION.yaml")
    parser.add_argument("--suite", help="a bundled mission suite instead of files (paper, tunnels)")
    parser.add_argument("--runs", type=int, default=20, help="runs per mission and algorithm")
    parser.add_argument("--seed", type=int, default=0, help="seed of run 0; run r uses seed+r")
    parser.add_argument(
        "--algorithms", help=f"comma-separated planners (default all: {','.join(ALGORITHMS)})"
    )
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="worker processes")
    parser.add_argument("--max-steps", type=int, help="override every mission's step limit")
    parser.add_argument(
        "--victims",
        choices=VICTIM_PLACEMENTS,
        default="file",
        help="victims as the mission file places them, or drawn per run (same count)",
    )
    parser.add_argument("--json", type=Path, metavar="F", help="write the summary document")
    parser.add_argument("--csv", type=Path, metavar="F", help="write one row per run")
    parser.add_argument("--figures", type=Path, metavar="DIR", help="write coverage PNGs")
    add_executor_arguments(parser)
    parser.add_argument(
        "--qtables",
        type=Path,
        metavar="F.npz",
        help="learners start from these Q-tables (a file, or a directory from swarmctl train)",
    )


def add_executor_arguments(parser: argparse.ArgumentParser) -> None:
    """``--executor local|ray`` and ``--address`` (bench, sweep)."""
    parser.add_argument(
        "--executor", choices=EXECUTORS, default="local", help="where runs execute (default local)"
    )
    parser.add_argument(
        "--address", metavar="auto|HOST:PORT", help="Ray cluster to join (--executor ray)"
    )


def _algorithms(text: str | None) -> tuple[str, ...]:
    if text is None:
        return tuple(ALGORITHMS)
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in ALGORITHMS]
    if unknown or not names:
        raise UserError(
            f"--algorithms: unknown algorithm {unknown[0] if unknown else text!r} "
            f"(known: {', '.join(ALGORITHMS)})"
        )
    return tuple(dict.fromkeys(names))


def config_from_args(args: argparse.Namespace) -> BenchConfig:
    """Validate the flags into a :class:`BenchConfig`; every mistake is a one-line UserError."""
    missions = chosen_missions(args.suite, args.missions)
    for flag, value in (
        ("--runs", args.runs),
        ("--jobs", args.jobs),
        ("--max-steps", args.max_steps),
    ):
        if value is not None and value < 1:
            raise UserError(f"{flag}: must be at least 1, got {value}")
    if args.seed < 0:
        raise UserError(f"--seed: must be >= 0, got {args.seed}")
    for flag, path in (("--json", args.json), ("--csv", args.csv)):
        if path is not None and not path.resolve().parent.is_dir():
            raise UserError(f"{flag}: directory of {path} does not exist")
    if args.figures is not None and args.figures.exists() and not args.figures.is_dir():
        raise UserError(f"--figures: {args.figures} is not a directory")
    if args.qtables is not None and not args.qtables.exists():
        raise UserError(f"--qtables: {args.qtables}: no such file or directory")
    return BenchConfig(
        missions=missions,
        algorithms=_algorithms(args.algorithms),
        runs=args.runs,
        seed=args.seed,
        jobs=args.jobs,
        max_steps=args.max_steps,
        qtables=args.qtables,
        victims=args.victims,
    )


def command_line(args: argparse.Namespace) -> str:
    """The command that reproduces this run (output flags left out), for the JSON record."""
    words = ["swarmctl", "bench"]
    words += ["--suite", args.suite] if args.suite else [str(p) for p in args.missions]
    words += ["--runs", str(args.runs), "--seed", str(args.seed)]
    if args.algorithms:
        words += ["--algorithms", args.algorithms]
    if args.max_steps:
        words += ["--max-steps", str(args.max_steps)]
    if args.qtables:
        words += ["--qtables", str(args.qtables)]
    if args.victims != "file":
        words += ["--victims", args.victims]
    return shlex.join(words)


class Progress:
    """A progress bar on a TTY; otherwise one line per ~10 % (logs stay readable)."""

    def __init__(
        self, stream: IO[str], width: int = 30, label: str = "bench", unit: str = "runs"
    ) -> None:
        self.stream = stream
        self.label = label
        self.unit = unit
        self.width = width
        self.tty = stream.isatty()
        self.t0 = time.perf_counter()
        self._decile = -1

    def __call__(self, done: int, total: int) -> None:
        frac = done / total if total else 1.0
        elapsed = time.perf_counter() - self.t0
        if self.tty:
            filled = round(frac * self.width)
            bar = "#" * filled + "." * (self.width - filled)
            self.stream.write(f"\r[{bar}] {frac:4.0%} {done}/{total} {self.unit} {elapsed:.0f}s")
            if done >= total:
                self.stream.write("\n")
        elif int(frac * 10) > self._decile:
            self._decile = int(frac * 10)
            self.stream.write(
                f"{self.label}: {frac:.0%} ({done}/{total} {self.unit}, {elapsed:.0f}s)\n"
            )
        self.stream.flush()


def run(args: argparse.Namespace) -> int:
    from swarmctl.bench.output import markdown_tables, summary_doc, write_csv

    config = config_from_args(args)
    executor = make_executor(args.executor, config.jobs, args.address)
    try:
        result = run_bench(config, progress=Progress(sys.stderr), executor=executor)
    finally:
        executor.close()
    doc = summary_doc(result, command=command_line(args))
    sys.stdout.write(markdown_tables(doc))
    if args.json:
        args.json.write_text(json.dumps(doc, indent=1) + "\n")
    if args.csv:
        write_csv(result, args.csv)
    if args.figures:
        from swarmctl.bench.figures import write_figures

        write_figures(result, args.figures)
    print(
        f"bench: {len(result.scenarios)} missions x {len(config.algorithms)} algorithms x "
        f"{config.runs} runs in {result.wall_time_s:.1f}s "
        f"{'on Ray' if args.executor == 'ray' else f'with {config.jobs} jobs'}",
        file=sys.stderr,
    )
    return 0
