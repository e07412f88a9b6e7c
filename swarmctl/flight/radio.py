"""A radio drill for real SITL: a relay between the controller and one instance that cuts,
drops or delays its traffic on the schedule of a fault file (the link kinds of
docs/sitl_mock.md: ``link_cut``, ``packet_loss``, ``latency``).

The embedded mock shapes its own links; a real autopilot does not, so ``swarmctl fly --sitl
... --mock-faults FILE`` puts this relay where the radio would be. Fault times are the
instance's own clock (``time_boot_ms`` of what it sends, read in passing), as in the mock:
a SITL run faster than real time falls behind its speedup on a loaded machine, so wall time x
speedup would cut the link at the wrong moment of the flight. Until the first timestamp,
wall seconds x speedup since the relay started stand in.
"""

from __future__ import annotations

import asyncio
import math
import time
from collections.abc import Callable, Sequence

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.faults import Fault, LinkShaper
from sitl_mock.ports import free_udp_port

#: seconds between attempts to reach an instance that is not listening yet (ArduPilot opens
#: SERIAL0 only once it has booted)
_CONNECT_RETRY_S = 0.1


class _Schedule:
    """Which of one vehicle's link faults are active now, fed to the mock's shaper."""

    def __init__(self, faults: Sequence[Fault], sysid: int, speedup: float, seed: int) -> None:
        self.faults = list(faults)
        self.speedup = speedup
        self.sysid = sysid
        self.t0 = time.monotonic()
        self.shaper = LinkShaper(sysid, seed, speedup)
        self._parser = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._vehicle_s: float | None = None

    def _clock(self, data: bytes) -> None:
        for msg in self._parser.parse_buffer(data) or ():
            stamp = getattr(msg, "time_boot_ms", None)
            if stamp is not None and msg.get_srcSystem() == self.sysid:
                self._vehicle_s = stamp / 1000.0

    def shape(self, direction: str, data: bytes) -> list[tuple[float, bytes]]:
        if direction == "out":
            self._clock(data)
        t_sim = self._vehicle_s
        if t_sim is None:
            t_sim = (time.monotonic() - self.t0) * self.speedup
        self.shaper.active = [
            f
            for f in self.faults
            if f.start_s <= t_sim < (math.inf if f.end_s is None else f.end_s)
        ]
        if direction == "out":
            return self.shaper.outgoing(data, t_sim)
        return self.shaper.incoming(data, t_sim)


def _end(fault: Fault) -> float:
    return math.inf if fault.end_s is None else fault.end_s


def _deliver(shaped: list[tuple[float, bytes]], send: Callable[[bytes], None]) -> None:
    loop = asyncio.get_running_loop()
    for delay, data in shaped:
        if delay > 0:
            loop.call_later(delay, send, data)
        else:
            send(data)


class TcpRadio:
    """Controller -> ``tcp:127.0.0.1:<port>`` -> the instance's TCP port, shaped both ways."""

    def __init__(self, target_port: int, schedule: _Schedule) -> None:
        self.target_port = target_port
        self.schedule = schedule
        self.port = 0
        self._server: asyncio.Server | None = None
        self._pumps: set[asyncio.Task[None]] = set()

    async def start(self) -> None:
        self._server = await asyncio.start_server(self._client, "127.0.0.1", 0)
        self.port = self._server.sockets[0].getsockname()[1]

    async def aclose(self) -> None:
        if self._server is not None:
            self._server.close()
        for task in list(self._pumps):
            task.cancel()
        await asyncio.gather(*self._pumps, return_exceptions=True)

    async def _client(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        assert task is not None
        self._pumps.add(task)
        try:
            while True:
                try:
                    up_r, up_w = await asyncio.open_connection("127.0.0.1", self.target_port)
                    break
                except OSError:
                    await asyncio.sleep(_CONNECT_RETRY_S)
            async with asyncio.TaskGroup() as group:
                group.create_task(self._pump(reader, up_w, "in"))  # to the vehicle
                group.create_task(self._pump(up_r, writer, "out"))  # from it
        except* (ConnectionError, asyncio.IncompleteReadError):
            pass
        finally:
            self._pumps.discard(task)
            writer.close()

    async def _pump(
        self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter, direction: str
    ) -> None:
        while data := await reader.read(4096):
            _deliver(self.schedule.shape(direction, data), writer.write)
        writer.close()


class UdpRadio:
    """PX4 sends to ``listen_port``; the controller listens on ``port``; replies go back to
    wherever PX4 sent from. Shaped both ways."""

    def __init__(self, listen_port: int, schedule: _Schedule) -> None:
        self.listen_port = listen_port
        self.schedule = schedule
        self.port = 0  # where the controller listens (udpin)
        self._vehicle_side: asyncio.DatagramTransport | None = None
        self._controller_side: asyncio.DatagramTransport | None = None
        self._vehicle_addr: tuple[str, int] | None = None

    async def start(self) -> None:
        loop = asyncio.get_running_loop()
        self.port = free_udp_port()
        self._vehicle_side, _ = await loop.create_datagram_endpoint(
            lambda: _Datagrams(self._from_vehicle), local_addr=("127.0.0.1", self.listen_port)
        )
        self._controller_side, _ = await loop.create_datagram_endpoint(
            lambda: _Datagrams(self._from_controller), local_addr=("127.0.0.1", 0)
        )

    async def aclose(self) -> None:
        for t in (self._vehicle_side, self._controller_side):
            if t is not None:
                t.close()

    def _from_vehicle(self, data: bytes, addr: tuple[str, int]) -> None:
        self._vehicle_addr = addr
        side = self._controller_side
        if side is not None:
            _deliver(
                self.schedule.shape("out", data),
                lambda d: side.sendto(d, ("127.0.0.1", self.port)),
            )

    def _from_controller(self, data: bytes, addr: tuple[str, int]) -> None:
        side, to = self._vehicle_side, self._vehicle_addr
        if side is not None and to is not None:
            _deliver(self.schedule.shape("in", data), lambda d: side.sendto(d, to))


class _Datagrams(asyncio.DatagramProtocol):
    def __init__(self, on_datagram: Callable[[bytes, tuple[str, int]], None]) -> None:
        self.on_datagram = on_datagram

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        self.on_datagram(data, addr)


def make_schedule(faults: Sequence[Fault], sysid: int, speedup: float, seed: int) -> _Schedule:
    """The link faults of ``faults`` that apply to system ``sysid``."""
    mine = [f for f in faults if f.vehicle in (None, sysid)]
    return _Schedule(mine, sysid, speedup, seed)
