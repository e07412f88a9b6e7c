"""``swarmctl fly MISSION.yaml``: fly a mission with MAVLink vehicles (docs/fly.md).

With no endpoints in the mission (no fleet ``connect:`` and no ``network:``) the embedded
``sitl_mock`` is started in-process on loopback; otherwise the controller connects to the
vehicles the mission names. The mission loop itself is in :mod:`swarmctl.flight`.
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from pathlib import Path

from swarmctl.errors import UserError
from swarmctl.flight import FlyOptions, fly
from swarmctl.flight.options import (
    EXTERNAL_CONNECT_TIMEOUT_S,
    EXTERNAL_READY_TIMEOUT_S,
    MOCK_CONNECT_TIMEOUT_S,
    MOCK_READY_TIMEOUT_S,
)
from swarmctl.flight.resume import read_record
from swarmctl.flight.sitl import parse_sitl

#: Default speedup of the embedded mock: a bundled mission flies in well under a minute.
DEFAULT_MOCK_SPEEDUP = 10.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "mission",
        type=Path,
        nargs="?",
        default=None,
        help="mission file (YAML); with --resume, the record's own by default",
    )
    parser.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        default=None,
        help="continue the mission of this record folder after its controller was killed: "
        "the vehicles are taken over again and the record is appended to (docs/fly.md)",
    )
    parser.add_argument(
        "--speedup",
        type=float,
        default=None,
        help="simulated seconds per wall second of the embedded mock "
        f"(default {DEFAULT_MOCK_SPEEDUP:g}; 1 for external vehicles)",
    )
    parser.add_argument(
        "--autopilot",
        choices=("px4", "ardupilot"),
        default="px4",
        help="flavour of the embedded mock's vehicles (external vehicles say what they are)",
    )
    parser.add_argument(
        "--logs", type=Path, default=Path("logs"), help="where the flight record goes (logs/)"
    )
    parser.add_argument("--no-live", action="store_true", help="plain line output, no live view")
    parser.add_argument(
        "--max-wall-s", type=float, default=None, help="stop the search after N wall seconds"
    )
    parser.add_argument(
        "--mock-faults",
        type=Path,
        default=None,
        help="fault schedule (YAML) for the embedded mock: a fault drill (docs/sitl_mock.md)",
    )
    parser.add_argument(
        "--connect-timeout-s",
        type=float,
        default=None,
        help="how long to wait for the vehicles' heartbeats (default "
        f"{MOCK_CONNECT_TIMEOUT_S:g} s with the mock, {EXTERNAL_CONNECT_TIMEOUT_S:g} s else)",
    )
    parser.add_argument(
        "--sitl",
        metavar="ardupilot=PATH|px4=DIR",
        default=None,
        help="start one real SITL instance per fleet entry (the arducopter binary, or the "
        "px4-sitl folder), attach the tunnel world's perception, fly, and stop them "
        "(docs/sitl.md); --speedup runs them faster than real time",
    )
    parser.add_argument(
        "--qtables",
        type=Path,
        metavar="F.npz",
        default=None,
        help="the learners start from these Q-tables (a file, or a directory from swarmctl "
        "train: <mission name>.npz in it), instead of the mission's planner.qtable_in",
    )
    parser.add_argument(
        "--ready-timeout-s",
        type=float,
        default=None,
        help="how long each vehicle may take to be ready to arm (default "
        f"{MOCK_READY_TIMEOUT_S:g} s with the mock, {EXTERNAL_READY_TIMEOUT_S:g} s else: "
        "a cold ArduPilot EKF takes about 40 s)",
    )


def run(args: argparse.Namespace) -> int:
    if args.speedup is not None and not 0 < args.speedup <= 1000:
        raise UserError(f"--speedup must be in (0, 1000], got {args.speedup:g}")
    if args.max_wall_s is not None and args.max_wall_s <= 0:
        raise UserError(f"--max-wall-s must be positive, got {args.max_wall_s:g}")
    for flag in ("connect_timeout_s", "ready_timeout_s"):
        value = getattr(args, flag)
        if value is not None and not value > 0:
            raise UserError(f"--{flag.replace('_', '-')} must be positive, got {value:g}")
    mission_path, speedup = args.mission, args.speedup
    if args.resume is not None:
        record = read_record(args.resume)
        mission_path = mission_path or record.mission_file
        speedup = speedup or record.speedup
    elif mission_path is None:
        raise UserError("fly: a mission file, or --resume DIR, is needed")
    sitl = parse_sitl(args.sitl) if args.sitl is not None else None
    if args.qtables is not None and not args.qtables.exists():
        raise UserError(f"--qtables: {args.qtables}: no such file or directory")
    options = FlyOptions(
        mission_path=mission_path,
        speedup=speedup,
        default_mock_speedup=DEFAULT_MOCK_SPEEDUP,
        autopilot=args.autopilot,
        logs_dir=args.logs,
        live=not args.no_live,
        max_wall_s=args.max_wall_s,
        connect_timeout_s=args.connect_timeout_s,
        ready_timeout_s=args.ready_timeout_s,
        mock_faults=args.mock_faults,
        sitl=sitl,
        qtables=args.qtables,
        out=sys.stdout,
        resume=args.resume,
    )
    return asyncio.run(fly(options))
