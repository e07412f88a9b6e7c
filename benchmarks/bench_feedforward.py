"""Overshoot past the target cells by velocity feed-forward taper: why ``DEFAULT_TAPER_M`` is 32 m
(docs/fly.md, "Feed-forward").

For each taper and each autopilot flavour, the bundled quickstart mission is flown with the
embedded mock (speedup 10, as ``swarmctl fly`` flies it) with ``FlyOptions(feed_forward_taper_m=
T)``; "position only" is an infinite taper (no feed-forward at all). Printed per flight: the
largest distance past a target along its move over both UAVs
(:func:`swarmctl.debrief.overshoot.max_overshoot_m`, read from the flight's tlog), the mission
time and the exit code. The arrival tolerance the tests hold flights to is 0.3 m.

    python benchmarks/bench_feedforward.py [--tapers inf,12,16,24,32] [--repeats 1]
"""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import math
import tempfile
from pathlib import Path

from swarmctl.bench.runs import suite_dir
from swarmctl.debrief.overshoot import max_overshoot_m
from swarmctl.flight import FlyOptions, fly

QUICKSTART = suite_dir() / "quickstart.yaml"


def fly_once(autopilot: str, taper_m: float, logs: Path) -> tuple[int, float, float]:
    """Exit code, the worst overshoot (m) and the mission time (s) of one quickstart flight."""
    options = FlyOptions(
        mission_path=QUICKSTART,
        autopilot=autopilot,
        logs_dir=logs,
        live=False,
        feed_forward_taper_m=taper_m,
        out=io.StringIO(),
    )
    code = asyncio.run(fly(options))
    (flight,) = list(logs.iterdir())
    report = json.loads((flight / "report.json").read_text())
    worst = max(max_overshoot_m(flight / "flight.tlog").values())
    return code, worst, report["mission_time_s"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tapers", default="inf,12,16,24,32", help="m; inf = position only")
    parser.add_argument("--repeats", type=int, default=1, help="flights per taper and flavour")
    args = parser.parse_args()
    tapers = [float(t) for t in args.tapers.split(",")]
    print("# bench_feedforward: quickstart, embedded mock, speedup 10")
    print("| taper | autopilot | exit | overshoot past target | mission time |")
    print("| --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for taper in tapers:
            label = "none (position only)" if math.isinf(taper) else f"{taper:g} m"
            for autopilot in ("px4", "ardupilot"):
                for k in range(args.repeats):
                    logs = Path(tmp) / f"{taper:g}-{autopilot}-{k}"
                    code, worst, mission_s = fly_once(autopilot, taper, logs)
                    print(
                        f"| {label} | {autopilot} | {code} | {worst:.2f} m | {mission_s:.1f} s |",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
