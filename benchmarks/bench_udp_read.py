"""CPU per received datagram: asyncio's datagram transport against swarmctl's UDP transport.

A sender in a subprocess sends RATE datagrams of 40 bytes a second to 127.0.0.1 for DURATION
seconds, in bursts every 2 ms (as a mock or a network of vehicles delivers them: many
vehicles' messages arrive between two wake-ups of the loop). This process receives them with
a callback that only counts, once through ``loop.create_datagram_endpoint`` (one datagram per
cycle of the loop) and once through ``swarmctl.wire.transports.UdpTransport`` (the loop's own
reader, draining up to ``READS_PER_WAKE`` per wake-up), alternately, REPEATS times each, with
four 20 Hz timers running as the setpoint streams would. Printed: datagrams received and this
process's CPU microseconds per datagram (user + system), per run and the medians, and their
ratio. Why: the transport docstring in ``swarmctl/wire/transports.py``.

    python benchmarks/bench_udp_read.py [--rate 8000] [--duration-s 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import asyncio
import resource
import statistics
import sys

from swarmctl.wire.endpoint import parse_endpoint
from swarmctl.wire.transports import UdpTransport

SENDER = r"""
import socket, sys, time
port, rate, duration = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
packet, sent, t0 = bytes(40), 0, time.monotonic()
while (now := time.monotonic() - t0) < duration:
    while sent < int(now * rate):
        s.sendto(packet, ("127.0.0.1", port))
        sent += 1
    time.sleep(0.002)
"""


def cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class _Counting(asyncio.DatagramProtocol):
    def __init__(self, counter: list[int]) -> None:
        self.counter = counter

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.counter[0] += 1


async def _ticker() -> None:
    while True:
        await asyncio.sleep(0.05)


async def one_run(kind: str, rate: float, duration_s: float) -> tuple[int, float]:
    """(datagrams received, CPU us per datagram) for one receiver."""
    counter = [0]
    loop = asyncio.get_running_loop()
    if kind == "asyncio":
        transport, _ = await loop.create_datagram_endpoint(
            lambda: _Counting(counter), local_addr=("127.0.0.1", 0)
        )
        port = transport.get_extra_info("sockname")[1]
    else:

        def count(data: bytes, peer: object) -> None:
            counter[0] += 1

        ours = UdpTransport(parse_endpoint("udpin:127.0.0.1:0"), count)
        await ours.start()
        assert ours.local_address is not None
        port = ours.local_address[1]
    async with asyncio.TaskGroup() as group:
        timers = [group.create_task(_ticker()) for _ in range(4)]
        c0 = cpu_s()
        sender = await asyncio.create_subprocess_exec(
            sys.executable, "-c", SENDER, str(port), str(rate), str(duration_s)
        )
        await sender.wait()
        await asyncio.sleep(0.2)  # what is still in the socket
        used = cpu_s() - c0
        for t in timers:
            t.cancel()
    if kind == "asyncio":
        transport.close()
    else:
        await ours.close()
    return counter[0], 1e6 * used / max(counter[0], 1)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, default=8000.0, help="datagrams per second")
    ap.add_argument("--duration-s", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    per_kind: dict[str, list[float]] = {"asyncio": [], "swarmctl": []}
    for i in range(args.repeats):
        for kind in per_kind:
            n, us = asyncio.run(one_run(kind, args.rate, args.duration_s))
            per_kind[kind].append(us)
            print(f"run {i + 1} {kind:8s}: {n} datagrams, {us:.2f} us CPU per datagram")
    a, s = (statistics.median(per_kind[k]) for k in ("asyncio", "swarmctl"))
    print(f"median: asyncio {a:.2f} us, swarmctl {s:.2f} us per datagram; ratio {a / s:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
