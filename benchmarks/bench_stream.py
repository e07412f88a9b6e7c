"""Cost of the fleet layer's setpoint streaming: N vehicles on one shared UDP network.

A peer process plays N autopilots on one UDP socket (HEARTBEAT at 1 Hz and five telemetry
messages at 10 Hz each, ~51 msg/s per vehicle, like the MAVLink-facts reference) and counts the
SET_POSITION_TARGET_LOCAL_NED it receives per system. This process runs ``swarmctl.fleet.Fleet``
on ``udpin``, discovers the N systems, and streams a target to each at the asked rate while a
10 Hz loop feeds the watchdogs (as the mission loop does), once with one stream task per
vehicle and once with the fleet's shared stream clock. Printed per (N, rate, tasks): the
controller's CPU share (process time / wall) over the window, the setpoint rate received per
vehicle (mean and minimum over vehicles) and the controller's peak RSS.

    python benchmarks/bench_stream.py [--sizes 8,32,64] [--rates 20,50,200] [--window-s 5]
"""

from __future__ import annotations

import argparse
import asyncio
import multiprocessing as mp
import resource
import socket
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.fleet import Fleet, FleetConfig, VehicleConfig, VehicleSpec


def peer_process(port: int, n: int, stop_after_s: float, out: mp.Queue) -> None:
    """N autopilots on one socket; puts ({sysid: setpoints received}, first-to-last seconds)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    dest = ("127.0.0.1", port)
    beats, telemetry = [], []
    for sysid in range(1, n + 1):
        mav = mavlink.MAVLink(None, sysid, 1)
        beats.append(mav.heartbeat_encode(2, 12, 129, 6 << 16, 4).pack(mav))
        telemetry.append(
            b"".join(
                m.pack(mav)
                for m in (
                    mav.local_position_ned_encode(0, 0, 0, -2, 0, 0, 0),
                    mav.attitude_encode(0, 0, 0, 0, 0, 0, 0),
                    mav.sys_status_encode(
                        1 << 28, 1 << 28, 1 << 28, 0, 12000, -1, 80, 0, 0, 0, 0, 0, 0
                    ),
                    mav.extended_sys_state_encode(0, 2),
                    mav.battery_status_encode(0, 0, 0, 2500, [3700] * 10, -1, -1, -1, 80),
                )
            )
        )
    parser = mavlink.MAVLink(None)
    counts: dict[int, int] = {}
    start = time.monotonic()
    next_tick = start
    tick = 0
    window_from = None
    last = 0.0
    while time.monotonic() - start < stop_after_s:
        now = time.monotonic()
        if now >= next_tick:
            for i in range(n):
                if tick % 10 == 0:
                    sock.sendto(beats[i], dest)
                sock.sendto(telemetry[i], dest)
            tick += 1
            next_tick += 0.1
        try:
            data = sock.recv(65536)
        except BlockingIOError:
            time.sleep(0.0005)
            continue
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
                if window_from is None and msg.x == 1.0:
                    window_from = time.monotonic()
                if window_from is not None:
                    counts[msg.target_system] = counts.get(msg.target_system, 0) + 1
                    last = time.monotonic()
    out.put((counts, last - window_from if window_from is not None else 0.0))


async def controller(
    port: int, n: int, rate_hz: float, window_s: float, shared: bool
) -> tuple[float, float]:
    specs = [VehicleSpec(f"u{i}", (0, i)) for i in range(n)]
    config = FleetConfig(
        discover_timeout_s=10.0,
        shared_stream_clock=shared,
        vehicle=VehicleConfig(setpoint_rate_hz=rate_hz),
    )
    async with Fleet(specs, 1.0, network=f"udpin:127.0.0.1:{port}", config=config) as fleet:
        vehicles = list(fleet.vehicles.values())
        for v in vehicles:
            v.set_target((1, 0), 2.0)  # north 1 m: the peer starts counting at x == 1
            v.feed_watchdog(0.5)
        wall0, cpu0 = time.monotonic(), time.process_time()
        while time.monotonic() - wall0 < window_s:
            for v in vehicles:
                v.feed_watchdog(0.5)
            await asyncio.sleep(0.1)
        return time.process_time() - cpu0, time.monotonic() - wall0


def run(n: int, rate_hz: float, window_s: float, shared: bool) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out: mp.Queue = mp.Queue()
    peer = mp.Process(target=peer_process, args=(port, n, window_s + 4.0, out))
    peer.start()
    cpu_s, wall_s = asyncio.run(controller(port, n, rate_hz, window_s, shared))
    counts, peer_window_s = out.get(timeout=window_s + 20)
    peer.join(timeout=10)
    rates = [counts.get(i, 0) / peer_window_s for i in range(1, n + 1)]
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    tasks = "one for the fleet" if shared else "one per vehicle"
    cpu = f"{100 * cpu_s / wall_s:.1f} %"
    print(
        f"| {n} | {rate_hz:g} | {tasks} | {cpu} | {sum(rates) / n:.1f} | {min(rates):.1f} "
        f"| {rss_mib:.0f} MiB |",
        flush=True,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="8,32,64")
    parser.add_argument("--rates", default="20,50,200")
    parser.add_argument("--window-s", type=float, default=5.0)
    args = parser.parse_args()
    print(
        "| vehicles | asked Hz | stream tasks | controller CPU | received Hz (mean) "
        "| received Hz (min) | peak RSS |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for n in (int(x) for x in args.sizes.split(",")):
        for rate in (float(x) for x in args.rates.split(",")):
            for shared in (False, True):
                run(n, rate, args.window_s, shared)


if __name__ == "__main__":
    main()
