"""``swarmctl drill [--all | NAME...]``: fly the fault drills and print their verdicts
(docs/reliability.md). Exit 0 only if every drill flown passed."""

from __future__ import annotations

import argparse
from pathlib import Path

from swarmctl.drill.catalog import DRILLS
from swarmctl.drill.run import DrillResult, run_drill
from swarmctl.drill.table import TABLE_END, TABLE_START, markdown, text
from swarmctl.errors import UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"drills: {', '.join(DRILLS)}")
    parser.add_argument("--all", action="store_true", help="every drill")
    parser.add_argument(
        "--logs", type=Path, default=Path("logs/drills"), help="where the records go"
    )
    parser.add_argument(
        "--markdown", action="store_true", help="the table as Markdown (docs/reliability.md)"
    )
    parser.add_argument(
        "--doc",
        type=Path,
        metavar="FILE.md",
        default=None,
        help="also put the Markdown table into FILE.md, between its drill table markers "
        "(docs/reliability.md)",
    )


def run(args: argparse.Namespace) -> int:
    if args.all == bool(args.names):
        raise UserError("drill: name the drills, or --all (not both)")
    unknown = [n for n in args.names if n not in DRILLS]
    if unknown:
        raise UserError(f"drill: no drill {unknown[0]!r}; the drills: {', '.join(DRILLS)}")
    names = list(DRILLS) if args.all else list(dict.fromkeys(args.names))
    if args.doc is not None:
        _around_table(args.doc)  # a page without the markers fails before anything flies
    results: list[DrillResult] = []
    for name in names:
        result = run_drill(DRILLS[name], args.logs)
        results.append(result)
        if not args.markdown:
            print(f"{name}: {'pass' if result.passed else 'FAIL'} ({result.records})", flush=True)
    print(markdown(results) if args.markdown else "\n" + text(results), end="", flush=True)
    if args.doc is not None:  # read again: the page may have changed while the drills flew
        head, tail = _around_table(args.doc)
        table = f"{TABLE_START}\n{markdown(results)}{TABLE_END}"
        args.doc.write_text(head + table + tail, encoding="utf-8")
    return 0 if all(r.passed for r in results) else 1


def _around_table(doc: Path) -> tuple[str, str]:
    """The page's text before and after its drill table."""
    text = doc.read_text(encoding="utf-8")
    if TABLE_START not in text or TABLE_END not in text:
        raise UserError(f"--doc {doc}: no {TABLE_START} ... {TABLE_END} markers")
    head, rest = text.split(TABLE_START, 1)
    return head, rest.split(TABLE_END, 1)[1]
