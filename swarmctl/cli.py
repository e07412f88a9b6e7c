"""The ``swarmctl`` command line: ``fly``, ``bench``, ``replay``, ``train`` and ``sweep``.

Each subcommand lives in its own module exposing ``add_arguments(parser)`` and
``run(args) -> int``; this file only wires them and turns user errors into one line, exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from swarmctl import __version__
from swarmctl.errors import UserError

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "fly": (
        "swarmctl.flight.command",
        "fly a mission with MAVLink vehicles (embedded mock by default)",
    ),
    "bench": (
        "swarmctl.bench.command",
        "run planners headless on missions and print the paper's tables",
    ),
    "replay": (
        "swarmctl.debrief.command",
        "debrief a recorded flight: timeline, figures, re-broadcast",
    ),
    "train": (
        "swarmctl.training.command",
        "fly a learner over repeated missions, carrying its Q-tables",
    ),
    "sweep": ("swarmctl.bench.sweep", "run a grid of planner, map, fleet and sensor settings"),
    "drill": ("swarmctl.drill.command", "fly the fault drills and print their verdicts"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, like every user error
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; only the chosen subcommand's module is imported (``swarmctl --help`` and
    ``swarmctl replay`` need not load the planner, MAVSDK or matplotlib)."""
    argv = sys.argv[1:] if argv is None else argv
    chosen = next((a for a in argv if not a.startswith("-")), None)
    parser = _Parser(prog="swarmctl", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"swarmctl {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (module_name, help_text) in SUBCOMMANDS.items():
        sp = sub.add_parser(name, help=help_text, description=help_text)
        if name == chosen:
            module = importlib.import_module(module_name)
            module.add_arguments(sp)
            sp.set_defaults(_run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``swarmctl`` console script."""
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except UserError as exc:
        print(f"swarmctl {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file, folder or port named by the user cannot be used
        print(f"swarmctl {args.command}: error: {_os_error(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"swarmctl {args.command}: interrupted", file=sys.stderr)
        return 130


def _os_error(exc: OSError) -> str:
    """``path: reason`` of an OSError, on one line (as ``ls`` or ``cp`` would say it)."""
    reason = exc.strerror or str(exc)
    if exc.filename is None:
        return " ".join(reason.split())
    return f"{exc.filename}: {reason}"


if __name__ == "__main__":
    sys.exit(main())
