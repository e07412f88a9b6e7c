"""Byte transports on asyncio for the MAVLink link: UDP, TCP client/server and serial.

A transport only moves bytes. It calls ``on_bytes(data, peer)`` for whatever arrives (``peer``
identifies the sender: a UDP address, a TCP connection number, ``"serial"``) and ``send(data,
peer)`` writes without blocking (``peer=None``: every known peer). Framing lives in ``link.py``.
The stream transports' readers run in the ``TaskOwner`` given to ``start()`` (the link's, so
the fleet's); without one a transport makes its own. ``close()`` cancels and awaits them.
"""

from __future__ import annotations

import array
import asyncio
import fcntl
import itertools
import socket
import termios
from collections.abc import Callable, Hashable
from typing import Any

from swarmctl.errors import UserError
from swarmctl.wire.endpoint import Endpoint
from swarmctl.wire.tasks import TaskOwner

Peer = Hashable
#: the receive buffer asked for each UDP socket
RECEIVE_BUFFER_BYTES = 4 << 20
OnBytes = Callable[[bytes, Peer], None]

#: drop outgoing packets rather than queue without bound when a stream peer stops reading
MAX_WRITE_BUFFER_BYTES = 1 << 20


class Transport:
    """Common interface; ``dropped`` counts packets that could not be handed to the OS."""

    def __init__(self, endpoint: Endpoint, on_bytes: OnBytes) -> None:
        self.endpoint = endpoint
        self.on_bytes = on_bytes
        self.dropped = 0
        self._tasks: TaskOwner | None = None
        self._own_tasks = False

    async def start(self, tasks: TaskOwner | None = None) -> None:
        """Open; tasks the transport needs run in ``tasks`` (or its own owner)."""
        raise NotImplementedError

    async def _take_owner(self, tasks: TaskOwner | None) -> TaskOwner:
        self._own_tasks = tasks is None
        self._tasks = tasks or await TaskOwner(f"transport {self.endpoint.text}").open()
        return self._tasks

    async def _release_owner(self, tasks: list[asyncio.Task[None] | None]) -> None:
        """Cancel this transport's tasks (and close its owner if it made one)."""
        if self._tasks is None:
            return
        await self._tasks.cancel(tasks)
        if self._own_tasks:
            await self._tasks.aclose()
        self._tasks = None

    def send(self, data: bytes, peer: Peer | None = None) -> None:
        raise NotImplementedError

    def peers(self) -> list[Peer]:
        raise NotImplementedError

    @property
    def local_address(self) -> tuple[str, int] | None:
        return None

    def backlog(self) -> bool:
        """Data has arrived that the readers have not taken yet (a stalled loop). A datagram
        socket is read a bounded number of packets per wake-up; a stream reader takes
        everything waiting at once, so for streams this is False."""
        return False

    async def close(self) -> None:
        raise NotImplementedError


#: datagrams read per wake-up of the loop at most, so one busy socket cannot starve the others
READS_PER_WAKE = 64


class UdpTransport(Transport):
    """``udpin``: bind and answer every address heard from; ``udpout``: send to one address.

    The socket is the loop's own reader, and each wake-up drains what is queued (up to
    ``READS_PER_WAKE`` datagrams): asyncio's datagram transport takes one datagram per cycle of
    the loop (a poll of every socket, the timers), which cost 4.6x the CPU per datagram of
    draining (``benchmarks/bench_udp_read.py``: 19.4 against 4.3 us) and about 13 % of the
    controller's CPU on one shared network of 250 vehicles (docs/fly.md, "Fleet scale").
    Sends go straight to the socket; one the kernel cannot take now is dropped and counted, as
    a network would drop it, where asyncio would queue it unbounded."""

    def __init__(self, endpoint: Endpoint, on_bytes: OnBytes) -> None:
        super().__init__(endpoint, on_bytes)
        self._sock: socket.socket | None = None
        self._peers: dict[Peer, None] = {}  # insertion-ordered set of addresses heard from
        self._remote = (endpoint.host, endpoint.port)

    async def start(self, tasks: TaskOwner | None = None) -> None:
        loop = asyncio.get_running_loop()
        ep = self.endpoint
        try:
            family, kind, proto, _, address = (
                await loop.getaddrinfo(ep.host, ep.port, type=socket.SOCK_DGRAM)
            )[0]
            sock = socket.socket(family, kind, proto)
            try:
                sock.setblocking(False)
                if ep.scheme == "udpin":
                    sock.bind(address)
                else:
                    sock.connect(address)
            except OSError:
                sock.close()
                raise
        except OSError as exc:
            raise UserError(
                f"cannot open MAVLink endpoint '{ep.text}': {exc.strerror or exc}"
            ) from None
        # room for what arrives while the loop is busy elsewhere: the default (208 KiB) holds
        # 256 datagrams of 60 bytes (tests/fleet/test_link.py), a stall of a fraction of a
        # second for a vehicle streaming at speedup 10; the kernel caps the request at
        # net.core.rmem_max
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        self._sock = sock
        if ep.scheme == "udpout":
            self._peers[self._remote] = None
        loop.add_reader(sock.fileno(), self._readable)

    def _readable(self) -> None:
        for _ in range(READS_PER_WAKE):
            sock = self._sock
            if sock is None:  # closed by what the last datagram set off
                return
            try:
                data, addr = sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ICMP port unreachable on udpout
                self.dropped += 1
                return
            peer = self._remote if self.endpoint.scheme == "udpout" else addr[:2]
            self._peers.setdefault(peer, None)
            self.on_bytes(data, peer)

    def send(self, data: bytes, peer: Peer | None = None) -> None:
        sock = self._sock
        if sock is None:
            self.dropped += 1
            return
        if self.endpoint.scheme == "udpout":
            targets: list[Peer | None] = [None]  # the connected address
        else:
            targets = [peer] if peer is not None else list(self._peers)
        for addr in targets:
            try:
                if addr is None:
                    sock.send(data)
                else:
                    sock.sendto(data, addr)  # type: ignore[arg-type]
            except OSError:  # a full send buffer (BlockingIOError), refused, unreachable
                self.dropped += 1

    def peers(self) -> list[Peer]:
        return list(self._peers)

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._sock is None:
            return None
        return self._sock.getsockname()[:2]

    def backlog(self) -> bool:
        """A datagram waits in the socket (FIONREAD: the size of the next one)."""
        if self._sock is None:
            return False
        size = array.array("i", [0])
        fcntl.ioctl(self._sock.fileno(), termios.FIONREAD, size)
        return size[0] > 0

    async def close(self) -> None:
        """Close now: the port can be bound again at once."""
        if self._sock is not None:
            asyncio.get_running_loop().remove_reader(self._sock.fileno())
            self._sock.close()
            self._sock = None


class _StreamPeers:
    """Connected stream writers keyed by connection number, with bounded write buffers."""

    def __init__(self, owner: Transport) -> None:
        self.owner = owner
        self.writers: dict[int, asyncio.StreamWriter] = {}

    def send(self, data: bytes, peer: Peer | None) -> None:
        targets = [peer] if peer is not None else list(self.writers)
        if not targets:
            self.owner.dropped += 1
        for key in targets:
            writer = self.writers.get(key)  # type: ignore[arg-type]
            if writer is None or writer.is_closing():
                self.owner.dropped += 1
            elif writer.transport.get_write_buffer_size() > MAX_WRITE_BUFFER_BYTES:
                self.owner.dropped += 1
            else:
                writer.write(data)

    async def pump(
        self, key: int, reader: asyncio.StreamReader, writer: asyncio.StreamWriter
    ) -> None:
        """Read one connection until it ends, then forget it."""
        self.writers[key] = writer
        try:
            while data := await reader.read(65536):
                self.owner.on_bytes(data, key)
        except (ConnectionError, OSError):
            pass
        finally:
            self.writers.pop(key, None)
            writer.close()


class TcpClientTransport(Transport):
    """``tcp``: connect, and reconnect with exponential backoff (SITL waits for its client)."""

    def __init__(
        self, endpoint: Endpoint, on_bytes: OnBytes, backoff_s: tuple[float, float] = (0.1, 2.0)
    ) -> None:
        super().__init__(endpoint, on_bytes)
        self._streams = _StreamPeers(self)
        self._backoff_s = backoff_s
        self._task: asyncio.Task[None] | None = None
        self.connects = 0

    async def start(self, tasks: TaskOwner | None = None) -> None:
        owner = await self._take_owner(tasks)
        self._task = owner.spawn(f"tcp {self.endpoint.text}", self._run())

    async def _run(self) -> None:
        delay = self._backoff_s[0]
        for key in itertools.count():
            try:
                reader, writer = await asyncio.open_connection(
                    self.endpoint.host, self.endpoint.port
                )
            except OSError:
                await asyncio.sleep(delay)
                delay = min(delay * 2, self._backoff_s[1])
                continue
            self.connects += 1
            delay = self._backoff_s[0]
            await self._streams.pump(key, reader, writer)

    def send(self, data: bytes, peer: Peer | None = None) -> None:
        self._streams.send(data, None)

    def peers(self) -> list[Peer]:
        return list(self._streams.writers)

    async def close(self) -> None:
        await self._release_owner([self._task])
        self._task = None
        for writer in list(self._streams.writers.values()):
            writer.close()


class TcpServerTransport(Transport):
    """``tcpin``: accept any number of clients; replies go to the client a system spoke on."""

    def __init__(self, endpoint: Endpoint, on_bytes: OnBytes) -> None:
        super().__init__(endpoint, on_bytes)
        self._streams = _StreamPeers(self)
        self._server: asyncio.Server | None = None
        self._numbers = itertools.count()
        self._handlers: set[asyncio.Task[None]] = set()

    async def start(self, tasks: TaskOwner | None = None) -> None:
        await self._take_owner(tasks)
        try:
            self._server = await asyncio.start_server(
                self._accept, self.endpoint.host, self.endpoint.port
            )
        except OSError as exc:
            await self._release_owner([])
            raise UserError(
                f"cannot open MAVLink endpoint '{self.endpoint.text}': {exc.strerror or exc}"
            ) from None

    def _accept(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        """A plain callback, so asyncio starts no task of its own: the pump is ours."""
        if self._tasks is None or not self._tasks.is_open:
            writer.close()
            return
        key = next(self._numbers)
        task = self._tasks.spawn(
            f"tcpin {self.endpoint.text} #{key}", self._streams.pump(key, reader, writer)
        )
        self._handlers.add(task)
        task.add_done_callback(self._handlers.discard)

    def send(self, data: bytes, peer: Peer | None = None) -> None:
        self._streams.send(data, peer)

    def peers(self) -> list[Peer]:
        return list(self._streams.writers)

    @property
    def local_address(self) -> tuple[str, int] | None:
        if self._server is None or not self._server.sockets:
            return None
        return self._server.sockets[0].getsockname()[:2]

    async def close(self) -> None:
        if self._server is not None:
            self._server.close()
        for writer in list(self._streams.writers.values()):
            writer.close()
        await self._release_owner(list(self._handlers))
        if self._server is not None:
            await self._server.wait_closed()
            self._server = None


class SerialTransport(Transport):
    """A serial port read through the event loop (no thread); needs pyserial if used."""

    def __init__(self, endpoint: Endpoint, on_bytes: OnBytes) -> None:
        super().__init__(endpoint, on_bytes)
        self._port: Any = None

    async def start(self, tasks: TaskOwner | None = None) -> None:
        try:
            import serial  # type: ignore[import-not-found]
        except ImportError:
            raise UserError(
                f"MAVLink endpoint '{self.endpoint.text}' is a serial port: install pyserial "
                "(pip install pyserial) to use serial links"
            ) from None
        try:
            self._port = serial.serial_for_url(
                self.endpoint.device, baudrate=self.endpoint.baud, timeout=0, write_timeout=0
            )
        except (serial.SerialException, OSError) as exc:
            raise UserError(f"cannot open MAVLink endpoint '{self.endpoint.text}': {exc}") from None
        asyncio.get_running_loop().add_reader(self._port.fileno(), self._readable)

    def _readable(self) -> None:
        data = self._port.read(max(1, self._port.in_waiting))
        if data:
            self.on_bytes(bytes(data), "serial")

    def send(self, data: bytes, peer: Peer | None = None) -> None:
        try:
            self._port.write(data)
        except Exception:  # pyserial's write timeout: the port buffer is full
            self.dropped += 1

    def peers(self) -> list[Peer]:
        return ["serial"] if self._port is not None else []

    async def close(self) -> None:
        if self._port is not None:
            asyncio.get_running_loop().remove_reader(self._port.fileno())
            self._port.close()
            self._port = None


def make_transport(endpoint: Endpoint, on_bytes: OnBytes) -> Transport:
    """The transport for a parsed endpoint."""
    kinds: dict[str, Callable[[Endpoint, OnBytes], Transport]] = {
        "udpin": UdpTransport,
        "udpout": UdpTransport,
        "tcp": TcpClientTransport,
        "tcpin": TcpServerTransport,
        "serial": SerialTransport,
    }
    return kinds[endpoint.scheme](endpoint, on_bytes)
