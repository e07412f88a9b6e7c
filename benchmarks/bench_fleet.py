"""Fleet-scale cost of ``swarmctl fly``: N = 8, 32, 64 mock vehicles in a separate process.

For each N: a generated open tunnel hall with N start cells, ``sitl-mock --count N --mission M``
as a subprocess on per-vehicle ports (like SITL instances), and ``swarmctl fly`` in this process
for a bounded wall window (``--max-wall-s``). Printed per N: the controller's CPU share (process
time / wall) and peak RSS, setpoints per UAV per second and the p50/p99 interval between
consecutive setpoints to one UAV (from the send timestamps in the flight's tlog), and the
decision latency of ``engine.decide()``. Then, as reference, MAVSDK 4 with one ``Mavsdk``
instance per vehicle on the same N vehicles (idle position telemetry), in a subprocess because
MAVSDK aborts at exit with many instances: its CPU share, RSS and exit status.

Target: 64 UAVs at >= 10 Hz with p99 interval < 150 ms.

    python benchmarks/bench_fleet.py [--sizes 8,32,64] [--window-s 20]
"""

from __future__ import annotations

import argparse
import asyncio
import io
import os
import resource
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.ports import free_udp_port_block
from swarmctl.flight import FlyOptions, fly
from swarmctl.planning import engine as engine_module
from swarmctl.records import read_tlog
from swarmctl.world import save_movingai


def write_mission(folder: Path, n: int) -> Path:
    """An open hall with a wall border, N starts on the first rows, victims far away."""
    rows, cols = 24, max(40, n + 8)
    blocked = np.zeros((rows, cols), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    save_movingai(folder / "hall.map", blocked)
    starts = [(1 + i // (cols - 2), 1 + i % (cols - 2)) for i in range(n)]
    fleet = "\n".join(f"  - {{id: u{i}, start: [{r}, {c}]}}" for i, (r, c) in enumerate(starts))
    path = folder / f"hall{n}.yaml"
    path.write_text(
        f"name: hall{n}\nworld:\n  map: hall.map\n  cell_size_m: 2.0\n"
        f"  victims: [[{rows - 2}, {cols - 2}]]\nfleet:\n{fleet}\n"
        "planner: {algorithm: nearest-frontier, seed: 0}\nlimits: {max_steps: 100000}\n"
    )
    return path


def with_endpoints(mission: Path, n: int, base_port: int) -> Path:
    text = mission.read_text()
    for i in range(n):
        text = text.replace(
            f"{{id: u{i}, start:", f"{{id: u{i}, connect: 'udpin:127.0.0.1:{base_port + i}', start:"
        )
    out = mission.with_name(mission.stem + "-ext.yaml")
    out.write_text(text)
    return out


def start_mock(mission: Path, n: int, base_port: int) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl_mock",
            "--count",
            str(n),
            "--mission",
            str(mission),
            "--base-port",
            str(base_port),
            "--autopilot",
            "px4",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def setpoint_intervals(tlog: Path) -> tuple[dict[int, list[float]], float]:
    """Send times of SET_POSITION_TARGET_LOCAL_NED per target system; and the span (s)."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    times: dict[int, list[float]] = {}
    for rec in read_tlog(tlog).records:
        msgs = parser.parse_buffer(rec.packet) or []
        for m in msgs:
            if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" and m.get_srcSystem() == 255:
                times.setdefault(m.target_system, []).append(rec.t_unix_s)
    span = 0.0
    for ts in times.values():
        span = max(span, ts[-1] - ts[0])
    return times, span


def run_controller(mission: Path, window_s: float, logs: Path) -> dict[str, float]:
    latencies: list[float] = []
    original = engine_module.MissionEngine.decide

    def timed(self):  # measure the planner decision only
        t0 = time.perf_counter()
        try:
            return original(self)
        finally:
            latencies.append(time.perf_counter() - t0)

    engine_module.MissionEngine.decide = timed
    r0, w0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
    try:
        code = asyncio.run(
            fly(
                FlyOptions(
                    mission_path=mission,
                    logs_dir=logs,
                    live=False,
                    max_wall_s=window_s,
                    connect_timeout_s=30.0,
                    out=io.StringIO(),
                )
            )
        )
    finally:
        engine_module.MissionEngine.decide = original
    r1, wall = resource.getrusage(resource.RUSAGE_SELF), time.monotonic() - w0
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    (flight,) = list(logs.iterdir())
    times, _ = setpoint_intervals(flight / "flight.tlog")
    gaps = np.concatenate([np.diff(ts) for ts in times.values() if len(ts) > 1])
    rates = [(len(ts) - 1) / (ts[-1] - ts[0]) for ts in times.values() if len(ts) > 1]
    return {
        "exit": code,
        "wall_s": wall,
        "cpu_share": cpu / wall,
        "rss_mib": r1.ru_maxrss / 1024,
        "uavs_streamed": len(times),
        "rate_hz_min": min(rates),
        "rate_hz_median": float(np.median(rates)),
        "p50_ms": float(np.percentile(gaps, 50) * 1e3),
        "p99_ms": float(np.percentile(gaps, 99) * 1e3),
        "decisions": len(latencies),
        "decide_p50_ms": float(np.percentile(latencies, 50) * 1e3) if latencies else float("nan"),
        "decide_p99_ms": float(np.percentile(latencies, 99) * 1e3) if latencies else float("nan"),
    }


MAVSDK_SCRIPT = textwrap.dedent(
    """
    import asyncio, resource, sys, time
    import mavsdk
    from mavsdk import ComponentType, Configuration
    from mavsdk.asyncio import Mavsdk
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    mavsdk.log_subscribe(lambda *a: True)
    base, n, window = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    async def main():
        insts, found, counts = [], 0, [0] * n
        for i in range(n):
            m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
            await m.add_any_connection(f"udpin://127.0.0.1:{base + i}")
            insts.append(m)
        systems = await asyncio.gather(*(m.first_autopilot(10.0) for m in insts))
        found = sum(s is not None for s in systems)
        async def watch(i, s):
            async for _ in TelemetryAsync(s).subscribe_position_velocity_ned():
                counts[i] += 1
        tasks = [asyncio.ensure_future(watch(i, s)) for i, s in enumerate(systems) if s]
        r0, w0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
        await asyncio.sleep(window)
        r1, wall = resource.getrusage(resource.RUSAGE_SELF), time.monotonic() - w0
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        for t in tasks:
            t.cancel()
        print(f"found={found} cpu_share={cpu / wall:.3f} rss_mib={r1.ru_maxrss / 1024:.1f} "
              f"position_hz_per_vehicle={sum(counts) / max(1, found) / wall:.1f}", flush=True)
        for m in insts:
            m.destroy()
    asyncio.run(main())
    """
)


def run_mavsdk(base_port: int, n: int, window_s: float) -> str:
    proc = subprocess.run(
        [sys.executable, "-c", MAVSDK_SCRIPT, str(base_port), str(n), str(window_s)],
        capture_output=True,
        text=True,
        timeout=window_s + 60,
    )
    line = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else "(no output)"
    return f"{line} exit={proc.returncode}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="8,32,64")
    parser.add_argument("--window-s", type=float, default=20.0)
    parser.add_argument("--no-mavsdk", action="store_true")
    args = parser.parse_args()
    print(f"# bench_fleet: window {args.window_s:g} s wall, mock in a subprocess, speedup 1")
    for n in (int(x) for x in args.sizes.split(",")):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
            mission = write_mission(folder, n)
            base = free_udp_port_block(n)
            mock = start_mock(mission, n, base)
            try:
                time.sleep(1.0)
                ours = run_controller(
                    with_endpoints(mission, n, base), args.window_s, folder / "logs"
                )
                print(
                    f"N={n:3d} swarmctl: exit {ours['exit']} cpu {100 * ours['cpu_share']:.1f} % "
                    f"rss {ours['rss_mib']:.0f} MiB | setpoints to {ours['uavs_streamed']} UAVs: "
                    f"median {ours['rate_hz_median']:.1f} Hz (min {ours['rate_hz_min']:.1f}), "
                    f"interval p50 {ours['p50_ms']:.1f} ms p99 {ours['p99_ms']:.1f} ms | "
                    f"decide() x{ours['decisions']}: p50 {ours['decide_p50_ms']:.2f} ms "
                    f"p99 {ours['decide_p99_ms']:.2f} ms",
                    flush=True,
                )
                if not args.no_mavsdk:
                    print(
                        f"N={n:3d} MAVSDK 4 (one Mavsdk per vehicle): "
                        f"{run_mavsdk(base, n, min(args.window_s, 10.0))}",
                        flush=True,
                    )
            finally:
                mock.terminate()
                try:
                    mock.wait(10)
                except subprocess.TimeoutExpired:
                    mock.kill()
    return 0


if __name__ == "__main__":
    sys.exit(main())
