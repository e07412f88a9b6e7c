"""The figures of docs/sitl.md: the quickstart flown on real SITL with ``swarmctl fly --sitl``.

python benchmarks/sitl_flights.py --ardupilot PATH/arducopter --px4 PATH/px4-sitl \
    [--speedup 1,5] [--runs 1]

For each autopilot and speedup it flies the bundled quickstart (2 UAVs) and prints one row:
wall time, time from start to both UAVs airborne (readiness, arming, takeoff), victims found,
whether every UAV landed and disarmed, failsafes, and whether the decisions equal bench's
(which the embedded mock's equal, tests/fly). Not part of run_all.py: it needs the builds.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
import time
from pathlib import Path

from swarmctl.bench.runs import suite_dir
from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main as swarmctl
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events

QUICKSTART = suite_dir() / "quickstart.yaml"


def fly(kind: str, build: str, speedup: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.monotonic()
        with contextlib.redirect_stdout(io.StringIO()):
            code = swarmctl(
                ["fly", str(QUICKSTART), "--sitl", f"{kind}={build}", "--speedup", speedup]
                + ["--logs", tmp, "--no-live"]
            )
        wall = time.monotonic() - t0
        (flight,) = list(Path(tmp).iterdir())
        scan = read_events(flight / "events.jsonl")
        events = scan.events
        report = json.loads((flight / "report.json").read_text())
    w0 = events[0]["wall"]
    airborne = [e["wall"] - w0 for e in events if e["type"] == "takeoff"]
    decisions = [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(scan, "decision")
    ]
    bench = run_mission(load_mission(QUICKSTART), stop_when="victims", keep_trace=True)
    same = decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in bench.trace]
    return {
        "autopilot": kind,
        "speedup": speedup,
        "exit": code,
        "wall_s": wall,
        "airborne_s": max(airborne) if len(airborne) == 2 else None,
        "victims": f"{report['victims']['found']}/{report['victims']['total']}",
        "touchdown": sorted({u["touchdown"] for u in report["uavs"]}),
        "failsafes": sum(len(u["failsafes"]) for u in report["uavs"]),
        "decisions_as_mock": same,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ardupilot", help="the arducopter SITL binary")
    p.add_argument("--px4", help="the extracted px4-sitl folder")
    p.add_argument("--speedup", default="1,5", help="comma-separated speedups (default 1,5)")
    p.add_argument("--runs", type=int, default=1)
    args = p.parse_args()
    builds = {k: v for k, v in (("ardupilot", args.ardupilot), ("px4", args.px4)) if v}
    if not builds:
        p.error("give --ardupilot and/or --px4")
    print(
        "| autopilot | speedup | exit | wall (s) | airborne after (s) | victims | touchdown "
        "| failsafes | decisions = mock |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for kind, build in builds.items():
        for speedup in args.speedup.split(","):
            for _ in range(args.runs):
                r = fly(kind, build, speedup)
                airborne = "-" if r["airborne_s"] is None else f"{r['airborne_s']:.1f}"
                print(
                    f"| {kind} | {speedup} | {r['exit']} | {r['wall_s']:.1f} | {airborne} "
                    f"| {r['victims']} | {', '.join(r['touchdown'])} | {r['failsafes']} "
                    f"| {'yes' if r['decisions_as_mock'] else 'no'} |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
