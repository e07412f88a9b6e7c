"""CPU, memory and message rates of one sitl_mock process with N vehicles at default rates.

The mock runs as a subprocess (``python -m sitl_mock``); this script is the ground station: it
listens on every vehicle's port, counts what arrives, and streams SET_POSITION_TARGET_LOCAL_NED
at ``--setpoint-hz`` plus a 1 Hz HEARTBEAT to each vehicle (what ``swarmctl fly`` sends). The
mock's CPU share is its process time over wall time from /proc (Linux), RSS its peak resident
set; sent/handled come from the mock's own log at exit.

    python benchmarks/bench_mock.py --count 64 --window 20
"""

from __future__ import annotations

import argparse
import json
import os
import selectors
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock.ports import free_udp_port_block


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def peak_rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=64)
    ap.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    ap.add_argument("--window", type=float, default=20.0, help="measured wall seconds")
    ap.add_argument("--warmup", type=float, default=3.0)
    ap.add_argument("--setpoint-hz", type=float, default=20.0)
    args = ap.parse_args()

    base = free_udp_port_block(args.count)
    log = Path(tempfile.mkdtemp()) / "mock.jsonl"
    socks = []
    sel = selectors.DefaultSelector()
    for i in range(args.count):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", base + i))
        s.setblocking(False)
        sel.register(s, selectors.EVENT_READ, i)
        socks.append(s)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sitl_mock",
            "--count",
            str(args.count),
            "--autopilot",
            args.autopilot,
            "--base-port",
            str(base),
            "--log",
            str(log),
        ],
        stdout=subprocess.DEVNULL,
    )
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    peers: dict[int, tuple[str, int]] = {}
    received = 0
    sent = 0
    period = 1.0 / args.setpoint_hz
    next_sp = time.monotonic()
    next_hb = next_sp
    start = time.monotonic()
    cpu0 = None
    t_measure = start + args.warmup
    end = t_measure + args.window
    try:
        while (now := time.monotonic()) < end:
            if cpu0 is None and now >= t_measure:
                cpu0, rx0, tx0 = cpu_seconds(proc.pid), received, sent
            for key, _ in sel.select(timeout=max(0.0, min(next_sp, next_hb) - now)):
                s = key.fileobj
                while True:
                    try:
                        data, addr = s.recvfrom(65536)
                    except BlockingIOError:
                        break
                    peers[key.data] = addr
                    received += 1  # the mock sends one packet per datagram
            now = time.monotonic()
            if now >= next_sp:
                next_sp += period
                for i, addr in peers.items():
                    msg = M.MAVLink_set_position_target_local_ned_message(
                        0, i + 1, 1, 1, 0x0FF8, 0.0, 0.0, -2.0, 0, 0, 0, 0, 0, 0, 0, 0
                    )
                    socks[i].sendto(msg.pack(gcs), addr)
                    sent += 1
            if now >= next_hb:
                next_hb += 1.0
                hb = M.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(gcs)
                for i, addr in peers.items():
                    socks[i].sendto(hb, addr)
                    sent += 1
        wall = time.monotonic() - t_measure
        cpu = cpu_seconds(proc.pid) - cpu0
        rss = peak_rss_mib(proc.pid)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
        for s in socks:
            s.close()
    stop = [json.loads(x) for x in log.read_text().splitlines() if '"stop"' in x][-1]
    n = args.count
    rx = (received - rx0) / wall
    tx = (sent - tx0) / wall
    print(
        f"sitl_mock, {n} {args.autopilot} vehicles, default rates, {wall:.1f} s window "
        f"(+{args.warmup:.0f} s warm-up)"
    )
    share = 100 * cpu / wall
    print(f"  CPU share of one core : {share:.1f} %  ({share / n:.2f} % per vehicle)")
    print(f"  peak RSS              : {rss:.1f} MiB")
    print(f"  messages sent by mock : {rx:.0f}/s ({rx / n:.1f}/s per vehicle, as received here)")
    print(f"  messages to the mock  : {tx:.0f}/s (setpoints {args.setpoint_hz:g} Hz + heartbeat)")
    print(
        f"  whole run (mock log)  : sent {stop['sent']}, handled {stop['handled']}, "
        f"ticks {stop['ticks']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
