"""Fleet-scale cost of ``swarmctl fly``: N mock vehicles in a separate process, on one shared UDP
network and on per-vehicle ports, at speedup 1 (issue 15.4).

For each N and each topology: a generated open hall with N start cells, ``sitl-mock --count N
--mission M`` as a subprocess (``--network udp:HOST:PORT``, or ``--base-port B`` with the
controller on B..B+N-1), and ``swarmctl fly`` in this process for a bounded simulated window
(``--window-s``; speedup 1, so wall = simulated). Ports are chosen below the kernel's ephemeral
range (``SITL_MOCK_PORT_RANGE``, sitl_mock/ports.py), so no socket bound to port 0 (the mock's
own senders) can take one of the controller's ports. Printed per run: the controller's CPU per
UAV (process time over the flight's wall time, per UAV, % of one core) and RSS (peak, per UAV),
the mock's CPU (% of one core, from /proc), setpoints per UAV per second and the p99 interval
between consecutive setpoints to one UAV (send timestamps in the flight's tlog), and the time
from ``mission_start`` to the last UAV in ``searching``. Then, in the same run, MAVSDK 4 flying
the same vehicles (arm, takeoff, offboard position setpoints at 20 Hz) with one ``Mavsdk`` on
the shared network, in a subprocess (MAVSDK aborts at exit with many systems), at growing sizes
until it breaks or reaches N: how many reached offboard, its CPU and RSS.

Targets: 250 UAVs at >= 10 Hz, p99 < 100 ms, all searching; <= 0.12 % of a core and <= 0.3 MiB
per UAV at 250. RSS per UAV is printed both ways: the whole process over N, and the slope of the
peak RSS between the smallest and the largest size (what one more vehicle costs).

    python benchmarks/bench_fleet.py [--sizes 64,128,250] [--window-s 40]
        [--topologies shared,ports] [--no-mavsdk]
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
from collections.abc import Coroutine
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
#: below the kernel's ephemeral ports (32768-60999 here): ports chosen there are never taken by
#: a socket bound to port 0 (sitl_mock/ports.py)
os.environ.setdefault("SITL_MOCK_PORT_RANGE", "20000-32000")

import numpy as np

from sitl_mock.ports import free_udp_port, free_udp_port_block
from swarmctl.drill.kill import stop_process
from swarmctl.flight import FlyOptions, fly
from swarmctl.records import read_events, read_tlog
from swarmctl.world import save_movingai

SET_POSITION_TARGET_LOCAL_NED = 84
CONTROLLER_SYSID = 255
#: MAVSDK sizes tried, up to the benchmark's N (each in its own process, bounded)
MAVSDK_STEPS = (8, 16, 32, 64, 128, 250)
#: wall seconds a flight may take beyond its search window, besides a homecoming as long as the
#: window: the fleet flies home along the cells it searched, so the way back takes about as long
#: as the way out, and the landings queue at the start rows (128 vehicles in the 40x40 hall:
#: 34 s home, then 22 s of touchdowns; a bound of window + 60 s cancelled that flight)
FLIGHT_MARGIN_S = 60.0


def write_mission(folder: Path, n: int) -> Path:
    """An open hall with a wall border, N starts on the first rows, one victim far away."""
    cols = min(max(40, n // 4 + 8), 120)
    rows = 40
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


def with_endpoints(mission: Path, n: int, network: str | None, base_port: int | None) -> Path:
    """The mission as the controller flies it: one shared ``network:`` or one port each."""
    text = mission.read_text()
    if network is not None:
        text += f"network: '{network}'\n"
    else:
        assert base_port is not None
        for i in range(n):
            text = text.replace(
                f"{{id: u{i}, start:",
                f"{{id: u{i}, connect: 'udpin:127.0.0.1:{base_port + i}', start:",
            )
    out = mission.with_name(mission.stem + "-ext.yaml")
    out.write_text(text)
    return out


def start_mock(mission: Path, n: int, where: list[str]) -> subprocess.Popen[bytes]:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl_mock",
            "--count",
            str(n),
            "--mission",
            str(mission),
            "--autopilot",
            "px4",
            "--speedup",
            "1",
            *where,
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def process_cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (/proc/PID/stat)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def setpoint_times(tlog: Path) -> dict[int, list[float]]:
    """Send times of SET_POSITION_TARGET_LOCAL_NED per target system, read from the raw MAVLink 2
    headers (message id, source) and the target byte, without decoding every packet."""
    times: dict[int, list[float]] = {}
    for rec in read_tlog(tlog).records:
        p = rec.packet
        if len(p) < 10 + 51 or p[0] != 0xFD or p[5] != CONTROLLER_SYSID:
            continue
        if int.from_bytes(p[7:10], "little") != SET_POSITION_TARGET_LOCAL_NED:
            continue
        # payload offset 50: target_system (after time_boot_ms, 11 floats, type_mask)
        times.setdefault(p[10 + 50], []).append(rec.t_unix_s)
    return times


def fleet_searching_s(events_path: Path) -> tuple[float | None, int]:
    """Wall seconds from mission_start to the last UAV entering searching; UAVs searching."""
    events = read_events(events_path).events
    start = next(e["wall"] for e in events if e["type"] == "mission_start")
    n = len(next(e["agents"] for e in events if e["type"] == "mission_start"))
    searching = [e["wall"] for e in events if e["type"] == "state" and e["to"] == "searching"]
    first = {}
    for e in events:
        if e["type"] == "state" and e["to"] == "searching":
            first.setdefault(e["uav"], e["wall"])
    done = max(first.values()) - start if len(first) == n else None
    return done, len(set(first)) if searching else 0


async def bounded(flight: Coroutine[object, object, int], limit_s: float) -> int:
    """The flight, cancelled after ``limit_s`` (its emergency landing still runs: exit 130)."""
    try:
        return await asyncio.wait_for(flight, limit_s)
    except TimeoutError:
        return 130


def peak_rss_mib() -> float:
    """This process's peak RSS since the last ``reset_peak_rss`` (VmHWM)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmHWM in /proc/self/status")


def reset_peak_rss() -> None:
    """Start the peak over (Linux ``clear_refs`` 5): each size's flight is measured alone, not
    with the previous size's flight or tlog analysis."""
    Path("/proc/self/clear_refs").write_text("5\n")


def run_controller(mission: Path, n: int, window_s: float, logs: Path) -> dict[str, float]:
    reset_peak_rss()
    rss0 = peak_rss_mib()
    r0, w0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
    code = asyncio.run(
        bounded(
            fly(
                FlyOptions(
                    mission_path=mission,
                    logs_dir=logs,
                    live=False,
                    max_wall_s=window_s,
                    connect_timeout_s=30.0,
                    speedup=1.0,
                    out=io.StringIO(),
                )
            ),
            2 * window_s + FLIGHT_MARGIN_S,
        )
    )
    r1, wall = resource.getrusage(resource.RUSAGE_SELF), time.monotonic() - w0
    rss = peak_rss_mib()
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    (flight,) = list(logs.iterdir())
    times = setpoint_times(flight / "flight.tlog")
    streams = [np.asarray(ts) for ts in times.values() if len(ts) > 1]
    gaps = np.concatenate([np.diff(ts) for ts in streams]) if streams else np.array([np.nan])
    rates = [(len(ts) - 1) / (ts[-1] - ts[0]) for ts in streams] or [float("nan")]
    searching_s, searching = fleet_searching_s(flight / "events.jsonl")
    return {
        "exit": code,
        "wall_s": wall,
        "cpu_pct_per_uav": 100.0 * cpu / wall / n,
        "cpu_pct": 100.0 * cpu / wall,
        "rss_mib": rss,
        "rss_mib_per_uav": rss / n,
        "rss_added_mib_per_uav": (rss - rss0) / n,  # over the process before the flight
        "uavs_streamed": len(times),
        "rate_hz_min": float(min(rates)),
        "rate_hz_median": float(np.median(rates)),
        "p99_ms": float(np.percentile(gaps, 99) * 1e3),
        "searching": searching,
        "searching_s": searching_s if searching_s is not None else float("nan"),
    }


MAVSDK_SCRIPT = textwrap.dedent(
    """
    import asyncio, resource, sys, time
    import mavsdk
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.offboard import OffboardAsync, PositionNedYaw
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync
    mavsdk.log_subscribe(lambda *a: True)
    port, n = int(sys.argv[1]), int(sys.argv[2])
    window, limit = float(sys.argv[3]), float(sys.argv[4])
    HOLD = PositionNedYaw(0.0, 0.0, -1.5, 0.0)
    async def retried(call, until):
        while True:
            try:
                return await call()
            except Exception:
                if time.monotonic() > until:
                    raise
                await asyncio.sleep(0.5)
    async def fly_one(system, until):
        tel, action, offboard = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)
        await retried(action.arm, until)  # a tunnel has no GPS: no health_all_ok to wait for
        await retried(action.takeoff, until)
        while not await tel.in_air():
            if time.monotonic() > until:
                raise TimeoutError("in_air")
            await asyncio.sleep(0.5)
        await offboard.set_position_ned(HOLD)
        await retried(offboard.start, until)
        return True
    async def stream(system, stop):
        # MAVSDK 4 sent no setpoint of its own after offboard.start() here (the mock's log:
        # offboard lost 1 s later), so the script streams them, 20 Hz, as a mission would
        offboard = OffboardAsync(system)
        while time.monotonic() < stop:
            await offboard.set_position_ned(HOLD)
            await asyncio.sleep(0.05)
    async def main():
        t0 = time.monotonic()
        until = t0 + limit
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        await m.add_any_connection(f"udpin://127.0.0.1:{port}")
        systems = []
        while len(systems) < n and time.monotonic() < until:
            await asyncio.sleep(0.5)
            systems = [s for s in await m.get_systems() if await s.has_autopilot()]
        results = await asyncio.gather(*(fly_one(s, until) for s in systems),
                                       return_exceptions=True)
        flying = sum(r is True for r in results)
        errors = sorted({type(r).__name__ + ": " + str(r)[:50] for r in results if r is not True})
        r0, w0 = resource.getrusage(resource.RUSAGE_SELF), time.monotonic()
        flown = [s for s, r in zip(systems, results) if r is True]
        await asyncio.gather(*(stream(s, w0 + window) for s in flown))
        r1, wall = resource.getrusage(resource.RUSAGE_SELF), time.monotonic() - w0
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        modes = await asyncio.gather(*(TelemetryAsync(s).flight_mode() for s in systems),
                                     return_exceptions=True)
        still = sum(x == FlightMode.OFFBOARD for x in modes)
        print(f"found={len(systems)} offboard={flying} still_offboard={still} "
              f"cpu_pct={100 * cpu / wall:.1f} "
              f"rss_mib={r1.ru_maxrss / 1024:.0f} setup_s={w0 - t0:.1f} "
              f"errors={errors[:2]}", flush=True)
    asyncio.run(main())
    """
)


def run_mavsdk(n: int, window_s: float, limit_s: float) -> tuple[str, bool]:
    """MAVSDK 4 flying N fresh mock vehicles on one shared network; (its line, all offboard)."""
    with tempfile.TemporaryDirectory() as tmp:
        mission = write_mission(Path(tmp), n)
        port = free_udp_port()
        mock = start_mock(mission, n, ["--network", f"udp:127.0.0.1:{port}"])
        try:
            proc = subprocess.run(
                [
                    sys.executable,
                    "-c",
                    MAVSDK_SCRIPT,
                    str(port),
                    str(n),
                    str(window_s),
                    str(limit_s),
                ],
                capture_output=True,
                text=True,
                timeout=window_s + 2 * limit_s + 30,
            )
        except subprocess.TimeoutExpired:
            return "timed out", False
        finally:
            stop_process(mock)
    line = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else "(no output)"
    ok = f"still_offboard={n} " in line
    return f"{line} exit={proc.returncode}", ok


def run_size(n: int, topology: str, window_s: float) -> float:
    """One flight of N vehicles; prints its line and returns the controller's peak RSS (MiB)."""
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        mission = write_mission(folder, n)
        if topology == "shared":
            port = free_udp_port()
            where, flown = ["--network", f"udp:127.0.0.1:{port}"], (f"udpin:127.0.0.1:{port}", None)
        else:
            base = free_udp_port_block(n)
            where, flown = ["--base-port", str(base)], (None, base)
        mock = start_mock(mission, n, where)
        try:
            time.sleep(1.0)
            mock_cpu0, mock_w0 = process_cpu_s(mock.pid), time.monotonic()
            ours = run_controller(with_endpoints(mission, n, *flown), n, window_s, folder / "logs")
            mock_pct = 100 * (process_cpu_s(mock.pid) - mock_cpu0) / (time.monotonic() - mock_w0)
        finally:
            stop_process(mock)
    print(
        f"N={n:3d} {topology:6s} exit {ours['exit']} | controller {ours['cpu_pct']:.1f} % "
        f"= {ours['cpu_pct_per_uav']:.3f} %/UAV, RSS {ours['rss_mib']:.0f} MiB = "
        f"{ours['rss_mib_per_uav']:.2f} MiB/UAV ({ours['rss_added_mib_per_uav']:.2f} added) | "
        f"mock {mock_pct:.0f} % | setpoints to {ours['uavs_streamed']} UAVs: median "
        f"{ours['rate_hz_median']:.1f} Hz (min {ours['rate_hz_min']:.1f}), p99 interval "
        f"{ours['p99_ms']:.1f} ms | searching {ours['searching']}/{n} after "
        f"{ours['searching_s']:.1f} s",
        flush=True,
    )
    return ours["rss_mib"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="64,128,250")
    parser.add_argument("--window-s", type=float, default=40.0, help="simulated s per run")
    parser.add_argument("--topologies", default="shared,ports")
    parser.add_argument("--no-mavsdk", action="store_true")
    parser.add_argument(
        "--mavsdk-limit-s", type=float, default=60.0, help="MAVSDK's setup bound per size"
    )
    args = parser.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    print(
        f"# bench_fleet: window {args.window_s:g} s, speedup 1, mock in a subprocess, "
        "nearest-frontier planner",
        flush=True,
    )
    rss: dict[str, dict[int, float]] = {}
    for n in sizes:
        for topology in args.topologies.split(","):
            rss.setdefault(topology, {})[n] = run_size(n, topology, args.window_s)
    if len(sizes) > 1:
        lo, hi = min(sizes), max(sizes)
        slopes = ", ".join(f"{t} {(r[hi] - r[lo]) / (hi - lo):.3f} MiB" for t, r in rss.items())
        print(f"# RSS per added UAV (peak RSS slope from N={lo} to N={hi}): {slopes}", flush=True)
    if not args.no_mavsdk:
        for n in [s for s in MAVSDK_STEPS if s < max(sizes)] + [max(sizes)]:
            line, ok = run_mavsdk(n, min(args.window_s, 10.0), args.mavsdk_limit_s)
            print(f"N={n:3d} MAVSDK 4 (one Mavsdk, shared network, offboard): {line}", flush=True)
            if not ok:
                print(f"# MAVSDK breaks at N={n}", flush=True)
                break
    return 0


if __name__ == "__main__":
    sys.exit(main())
