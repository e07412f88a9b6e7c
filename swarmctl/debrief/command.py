"""``swarmctl replay FLIGHT``: debrief a recorded flight, or re-broadcast it to a ground station.

FLIGHT is a ``logs/<flight>/`` folder or a ``.tlog``. By default prints the debrief and writes
``debrief.md`` and the figures beside the records (or in ``--out``); ``--json`` prints the
debrief as JSON instead (schema in docs/replay.md); ``--to udpout:HOST:PORT`` re-broadcasts the
vehicles' packets instead of debriefing.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import sys
from pathlib import Path

from swarmctl.debrief import figures, flightlog, rebroadcast, render, summary
from swarmctl.errors import UserError

DEBRIEF_NAME = "debrief.md"
MAP_NAME = "map.png"
COVERAGE_NAME = "coverage.png"
ANIMATION_NAME = "flight.gif"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("flight", help="flight folder (logs/<flight>/) or a .tlog file")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="write debrief.md and figures here (default: beside the records)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the debrief as JSON on stdout instead of Markdown",
    )
    parser.add_argument("--no-figures", action="store_true", help="write no PNG/GIF figures")
    parser.add_argument(
        "--animate",
        action="store_true",
        help=f"also write an animated GIF of the flight ({ANIMATION_NAME})",
    )
    parser.add_argument(
        "--to",
        metavar="udpout:HOST:PORT",
        default=None,
        help="re-broadcast the vehicles' recorded packets to a ground station",
    )
    parser.add_argument(
        "--rate",
        type=float,
        default=1.0,
        help="re-broadcast speed: recorded spacing divided by this (default 1)",
    )


def run(args: argparse.Namespace) -> int:
    flight = flightlog.load_flight(args.flight)
    if args.to is not None:
        _warn(flight.notes)
        return _rebroadcast(flight, args.to, args.rate)
    d = summary.build_debrief(flight)
    _warn(d.notes)  # the reading notes, and where a record was cut off
    out = args.out if args.out is not None else flight.files.folder
    written = _write(d, out, figures_too=not args.no_figures, animate=args.animate)
    if args.json:
        doc = render.to_json(d)
        doc["written"] = [str(p) for p in written]
        print(json.dumps(doc, indent=2))
    else:
        print(render.to_markdown(d), end="")
        print("\nwrote " + ", ".join(str(p) for p in written))
    return 0


def _warn(notes: list[str]) -> None:
    for note in notes:
        print(f"swarmctl replay: warning: {note}", file=sys.stderr)


def _write(d: summary.Debrief, out: Path, figures_too: bool, animate: bool) -> list[Path]:
    try:
        out.mkdir(parents=True, exist_ok=True)
        path = out / DEBRIEF_NAME
        path.write_text(render.to_markdown(d), encoding="utf-8")
        written = [path]
        if figures_too:
            written.append(figures.map_png(d, out / MAP_NAME))
            cov = figures.coverage_png(d, out / COVERAGE_NAME)
            if cov is not None:
                written.append(cov)
            if animate:
                written.append(figures.animation_gif(d, out / ANIMATION_NAME))
    except OSError as exc:
        raise UserError(f"--out {out}: cannot write ({exc.strerror or exc})") from None
    return written


def _rebroadcast(flight: flightlog.Flight, to: str, rate: float) -> int:
    endpoint = rebroadcast.parse_endpoint(to)
    if not rate > 0:
        raise UserError(f"--rate: must be positive, got {rate}")
    packets = rebroadcast.vehicle_packets(flight)
    if not packets:
        raise UserError(f"{flight.files.folder}: no vehicle packets to re-broadcast")
    span = packets[-1].t_unix_s - packets[0].t_unix_s
    print(
        f"re-broadcasting {len(packets)} vehicle packets ({span:.1f} s of log) to {endpoint} "
        f"at x{rate:g}: about {span / rate:.1f} s",
        flush=True,
    )

    def show(p: rebroadcast.Progress) -> None:
        print(
            f"  {p.sent}/{p.total} packets, {p.log_s:.1f}/{p.log_total_s:.1f} s of log", flush=True
        )

    sent = asyncio.run(rebroadcast.rebroadcast(packets, endpoint, rate, show))
    print(f"done: {sent} packets sent to {endpoint}")
    return 0
