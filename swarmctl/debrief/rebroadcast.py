"""Re-broadcast a recorded flight's vehicle traffic to a ground station over UDP.

Like pymavlink's ``mavplayback.py``: the raw packets go out unchanged (same bytes, sequence
numbers and signatures) with the recorded spacing divided by ``rate``, so QGroundControl or
MAVProxy listening on the port sees the vehicles fly again. Only packets from vehicle systems
are sent (``flightlog.vehicle_systems``), not the controller's own setpoints and commands. The run
is bounded by the log: it ends after the last packet, ``(last - first) / rate`` seconds on.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass

from swarmctl.debrief.flightlog import Flight, Packet, vehicle_systems
from swarmctl.errors import UserError

#: sleeps shorter than this are skipped (packets this close go out back to back)
_MIN_SLEEP_S = 0.001


@dataclass(frozen=True)
class Endpoint:
    """Where to send: ``udpout:HOST:PORT``."""

    host: str
    port: int

    def __str__(self) -> str:
        return f"udpout:{self.host}:{self.port}"


def parse_endpoint(text: str, flag: str = "--to") -> Endpoint:
    """Parse ``udpout:HOST:PORT``.

    Raises:
        UserError: anything else, naming the flag.
    """
    scheme, _, rest = text.partition(":")
    host, _, port_text = rest.rpartition(":")
    if scheme != "udpout" or not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        raise UserError(
            f"{flag}: expected udpout:HOST:PORT (e.g. udpout:127.0.0.1:14550), got {text!r}"
        )
    return Endpoint(host, int(port_text))


def vehicle_packets(flight: Flight) -> list[Packet]:
    """The packets the vehicles sent, in log order."""
    systems = vehicle_systems(flight)
    return [p for p in flight.packets if p.sysid in systems]


@dataclass(frozen=True)
class Progress:
    """Where a re-broadcast is: packets sent of the total, log seconds played of the total."""

    sent: int
    total: int
    log_s: float
    log_total_s: float


class _Sender(asyncio.DatagramProtocol):
    def error_received(self, exc: Exception) -> None:
        """ICMP port unreachable: nobody is listening (yet); a GCS may start later."""


async def rebroadcast(
    packets: list[Packet],
    endpoint: Endpoint,
    rate: float = 1.0,
    on_progress: Callable[[Progress], None] | None = None,
    progress_every_s: float = 1.0,
) -> int:
    """Send ``packets`` to ``endpoint`` with their recorded spacing divided by ``rate``.

    Returns the number of packets sent. ``on_progress`` is called about every
    ``progress_every_s`` wall seconds and once at the end.

    Raises:
        UserError: ``rate`` is not positive or the host cannot be resolved.
    """
    if not rate > 0:
        raise UserError(f"--rate: must be positive, got {rate}")
    loop = asyncio.get_running_loop()
    try:
        transport, _ = await loop.create_datagram_endpoint(
            _Sender, remote_addr=(endpoint.host, endpoint.port)
        )
    except OSError as exc:
        raise UserError(f"--to: cannot send to {endpoint}: {exc.strerror or exc}") from None
    total = len(packets)
    first = packets[0].t_unix_s if packets else 0.0
    span = (packets[-1].t_unix_s - first) if packets else 0.0
    start = time.monotonic()
    last_report = start
    try:
        for i, p in enumerate(packets):
            delay = start + (p.t_unix_s - first) / rate - time.monotonic()
            if delay > _MIN_SLEEP_S:
                await asyncio.sleep(delay)
            transport.sendto(p.raw)
            now = time.monotonic()
            if on_progress is not None and now - last_report >= progress_every_s:
                last_report = now
                on_progress(Progress(i + 1, total, p.t_unix_s - first, span))
        # let the last datagrams leave before closing
        await asyncio.sleep(0)
    finally:
        transport.close()
    if on_progress is not None:
        on_progress(Progress(total, total, span, span))
    return total
