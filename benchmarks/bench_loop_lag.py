"""How long the controller's event loop is held: the largest lag of a probe in the flight's own
loop, per mission and speedup (docs/fly.md, "Stalls and the default speedup").

A probe task sleeps 5 ms again and again in the loop ``swarmctl fly`` runs in and keeps the
largest delay past each sleep: anything that holds the loop (an import, a collection, a long
computation) delays it, and every setpoint stream with it. Each bundled mission is flown with
the embedded mock (PX4 flavour) at each speedup. Printed per flight: the exit code, the victims
found (report), its wall time and the probe's largest and 99th-percentile lag.

    python benchmarks/bench_loop_lag.py [--missions quickstart,tunnel-fire,tunnel-collapse]
        [--speedups 10,20] [--autopilot px4]
"""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from swarmctl.bench.runs import suite_dir
from swarmctl.flight import FlyOptions, fly

MISSIONS = suite_dir()
PROBE_S = 0.005


async def flown_with_probe(options: FlyOptions) -> tuple[int, list[float]]:
    """The flight's exit code and every lag (s) of the probe beside it."""
    loop = asyncio.get_running_loop()
    lags: list[float] = []

    async def probe() -> None:
        while True:
            before = loop.time()
            await asyncio.sleep(PROBE_S)
            lags.append(loop.time() - before - PROBE_S)

    async with asyncio.TaskGroup() as tasks:
        watching = tasks.create_task(probe())
        try:
            code = await fly(options)
        finally:
            watching.cancel()
    return code, lags


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--missions", default="quickstart,tunnel-fire,tunnel-collapse")
    parser.add_argument("--speedups", default="10,20")
    parser.add_argument("--autopilot", default="px4", choices=("px4", "ardupilot"))
    args = parser.parse_args()
    print(
        f"# bench_loop_lag: embedded mock ({args.autopilot}), probe sleeping {PROBE_S * 1e3:g} ms"
    )
    print("| mission | speedup | exit | victims | wall | largest lag | p99 lag |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.missions.split(","):
            for speedup in (float(s) for s in args.speedups.split(",")):
                options = FlyOptions(
                    mission_path=MISSIONS / f"{name}.yaml",
                    autopilot=args.autopilot,
                    speedup=speedup,
                    logs_dir=Path(tmp) / f"{name}-{speedup:g}",
                    live=False,
                    out=io.StringIO(),
                )
                t0 = time.monotonic()
                code, lags = asyncio.run(flown_with_probe(options))
                wall = time.monotonic() - t0
                (record,) = list(options.logs_dir.iterdir())
                victims = json.loads((record / "report.json").read_text())["victims"]
                print(
                    f"| {name} | {speedup:g} | {code} | {victims['found']}/{victims['total']} "
                    f"| {wall:.1f} s | {max(lags) * 1e3:.0f} ms "
                    f"| {np.percentile(lags, 99) * 1e3:.1f} ms |",
                    flush=True,
                )


if __name__ == "__main__":
    main()
