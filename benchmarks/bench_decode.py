"""Decode cost per vehicle: the link skimming frames nobody reads versus decoding every frame.

A ``sitl-mock`` process flies N PX4-flavour vehicles on one UDP network (its default PX4
streams plus what the controller asks for). This process runs ``swarmctl.fleet.Fleet`` on that
network, waits until every vehicle is ready, and then measures, in alternating windows of the
same run, the controller's CPU share (process time / wall) with the link skimming (decoding only
the message types its vehicles read: the default) and with a no-op observer that names no types
(the link then decodes every frame, as it did before skimming). Printed per N: messages per
second per vehicle, the share of them skimmed, CPU per vehicle in both modes, and, over frames
recorded from the same link, the parser's mean cost per frame in both modes.

    python benchmarks/bench_decode.py [--sizes 16,64] [--window-s 3] [--rounds 3]
"""

from __future__ import annotations

import argparse
import asyncio
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.drill.kill import stop_process
from swarmctl.fleet import Fleet, FleetConfig, Link, VehicleSpec
from swarmctl.fleet.link import SkimParser
from swarmctl.records import TlogWriter, read_tlog

REPO = Path(__file__).resolve().parents[1]


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _decode_all(_msg: mavlink.MAVLink_message) -> None:
    """An observer that reads nothing but names no types: the link decodes every frame."""


async def _window(seconds: float) -> float:
    wall0, cpu0 = time.monotonic(), time.process_time()
    await asyncio.sleep(seconds)
    return (time.process_time() - cpu0) / (time.monotonic() - wall0)


def _parse_cost_us(link: Link, packets: list[bytes], skim: bool, repeat: int) -> float:
    """Mean time of the link's parse step per frame (``SkimParser.frames``, what the link
    runs on every datagram) over recorded packets, a fresh parser per pass."""
    if not skim:
        link.add_observer(_decode_all)
    try:
        frames = 0
        t0 = time.perf_counter()
        for _ in range(repeat):
            parser = SkimParser(link, 255, 190)
            for packet in packets:
                frames += len(parser.frames(packet))
        return (time.perf_counter() - t0) / max(1, frames) * 1e6
    finally:
        link.remove_observer(_decode_all)


async def measure(n: int, window_s: float, rounds: int, tlog_path: Path) -> dict[str, float]:
    port = _free_port()
    mock = subprocess.Popen(
        [sys.executable, "-m", "sitl_mock", "--count", str(n), "--autopilot", "px4"]
        + ["--network", f"udp:127.0.0.1:{port}", "--speedup", "1"],
        cwd=REPO,
        stdout=subprocess.DEVNULL,
    )
    tlog = TlogWriter(tlog_path)
    try:
        specs = [VehicleSpec(f"u{i}", (0, i)) for i in range(n)]
        config = FleetConfig(discover_timeout_s=30.0, settle_s=2.0)
        network = f"udpin:127.0.0.1:{port}"
        async with Fleet(specs, 2.0, network=network, tlog=tlog, config=config) as fleet:
            await asyncio.gather(*(v.wait_ready(30.0) for v in fleet.vehicles.values()))
            (link,) = fleet.links.values()
            await asyncio.sleep(2.0)  # the asked streams have settled
            skim_cpu, all_cpu, packets, skimmed, seconds = [], [], 0, 0, 0.0
            for _ in range(rounds):
                in0, skim0, t0 = link.stats.packets_in, link.stats.skimmed, time.monotonic()
                skim_cpu.append(await _window(window_s))
                packets += link.stats.packets_in - in0
                skimmed += link.stats.skimmed - skim0
                seconds += time.monotonic() - t0
                link.add_observer(_decode_all)
                all_cpu.append(await _window(window_s))
                link.remove_observer(_decode_all)
            received = [  # the tlog is flushed per packet: readable while the fleet runs
                r.packet for r in read_tlog(tlog_path).records if _source(r.packet) != 255
            ][-20_000:]
            return {
                "msgs_per_vehicle_s": packets / seconds / n,
                "skimmed_pct": 100.0 * skimmed / max(1, packets),
                # the least loaded window of each mode: the machine is shared and noisy
                "cpu_skim_pct_per_uav": 100.0 * min(skim_cpu) / n,
                "cpu_all_pct_per_uav": 100.0 * min(all_cpu) / n,
                "parse_skim_us": _parse_cost_us(link, received, True, 3),
                "parse_all_us": _parse_cost_us(link, received, False, 3),
            }
    finally:
        tlog.close()
        stop_process(mock)


def _source(packet: bytes) -> int:
    return packet[5] if packet[0] == mavlink.PROTOCOL_MARKER_V2 else packet[3]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="16,64")
    parser.add_argument("--window-s", type=float, default=3.0)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    print(
        "| vehicles | msg/s per vehicle | skimmed | CPU per UAV, skimming | CPU per UAV, "
        "decoding all | parser per frame, skimming | parser per frame, decoding all |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for n in (int(s) for s in args.sizes.split(",")):
        with tempfile.TemporaryDirectory() as tmp:
            r = asyncio.run(measure(n, args.window_s, args.rounds, Path(tmp) / "bench.tlog"))
        print(
            f"| {n} | {r['msgs_per_vehicle_s']:.1f} | {r['skimmed_pct']:.0f} % "
            f"| {r['cpu_skim_pct_per_uav']:.3f} % | {r['cpu_all_pct_per_uav']:.3f} % "
            f"| {r['parse_skim_us']:.1f} µs | {r['parse_all_us']:.1f} µs |",
            flush=True,
        )


if __name__ == "__main__":
    main()
