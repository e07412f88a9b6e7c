"""UDP transport for the vehicles: per-vehicle endpoints like PX4 SITL, or one shared network.

Every datagram a vehicle sends or receives passes through ``VehicleLink``, where an optional
``shaper`` (faults: delay, loss, corruption) decides what happens to it.
"""

from __future__ import annotations

import asyncio
import socket
from collections.abc import Callable
from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.wire.signing import SigningConfig, configure, signing_timestamp

Address = tuple[str, int]
Receiver = Callable[[bytes, "mavlink.MAVLink_message | None", int], None]
_V1, _V2 = 0xFE, 0xFD
_SIGNED = 0x01
_SIG_LEN = 13


def split_frames(data: bytes) -> list[bytes]:
    """Cut a datagram into whole MAVLink 1/2 frames, skipping bytes that start no frame (the
    signing guard then sees each frame's own bytes)."""
    out: list[bytes] = []
    i, n = 0, len(data)
    while i < n:
        magic = data[i]
        if magic == _V2 and i + 10 <= n:
            end = i + 12 + data[i + 1] + (_SIG_LEN if data[i + 2] & _SIGNED else 0)
        elif magic == _V1 and i + 6 <= n:
            end = i + 8 + data[i + 1]
        else:
            i += 1
            continue
        if end > n:
            break
        out.append(data[i:end])
        i = end
    return out


class Shaper(Protocol):
    """Link shaping hook: (delay_wall_s, data) pairs to deliver; an empty list drops."""

    def outgoing(self, data: bytes, t_sim: float) -> list[tuple[float, bytes]]: ...

    def incoming(self, data: bytes, t_sim: float) -> list[tuple[float, bytes]]: ...


class Packer:
    """Frames for one (system, component): its own sequence numbers, signed when keyed."""

    def __init__(self, sysid: int, compid: int, key: bytes | None) -> None:
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._signed = key is not None
        if key is not None:
            configure(self.mav, SigningConfig(key))

    def pack(self, msg: mavlink.MAVLink_message) -> bytes:
        mav = self.mav
        if self._signed:  # keep the signing clock on wall time: late joiners accept our stream
            mav.signing.timestamp = max(mav.signing.timestamp, signing_timestamp())
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) & 0xFF
        return buf


class VehicleLink:
    """One vehicle's links (its MAVLink channels, one per port): every datagram in or out passes
    the shaper (faults act on the vehicle's whole radio), then goes to one channel or to all."""

    def __init__(self, send_raw: Callable[[int, bytes], None], clock: Callable[[], float]) -> None:
        self.shaper: Shaper | None = None
        self._send_raw = send_raw
        self._clock = clock
        self.channels = 1
        self.receiver: Receiver | None = None
        self.sent_packets = 0
        self.received_packets = 0
        self._delayed: set[asyncio.TimerHandle] = set()  # shaped datagrams still in flight

    def close(self) -> None:
        """Drop the datagrams a shaper still holds (the fleet is stopping)."""
        for handle in self._delayed:
            handle.cancel()
        self._delayed.clear()

    def _later(self, delay_s: float, deliver: Callable[[], None]) -> None:
        """Run ``deliver`` after ``delay_s`` wall seconds, cancelled by ``close``."""

        def fire() -> None:
            self._delayed.discard(handle)
            deliver()

        handle = asyncio.get_running_loop().call_later(delay_s, fire)
        self._delayed.add(handle)

    def send(self, data: bytes, channel: int | None = None) -> None:
        """Send on ``channel`` (None: on every channel)."""
        targets = range(self.channels) if channel is None else (channel,)
        for ch in targets:
            self._send_one(ch, data)

    def _send_one(self, channel: int, data: bytes) -> None:
        self.sent_packets += 1
        if self.shaper is None:
            self._send_raw(channel, data)
            return
        for delay, d in self.shaper.outgoing(data, self._clock()):
            if delay <= 0:
                self._send_raw(channel, d)
            else:
                self._later(delay, lambda d=d: self._send_raw(channel, d))

    def deliver(self, frame: bytes, msg: mavlink.MAVLink_message | None, channel: int = 0) -> None:
        """A frame arrived on ``channel`` (``msg`` is its decoding, or None if undecodable)."""
        self.received_packets += 1
        if self.receiver is None:
            return
        if self.shaper is None:
            self.receiver(frame, msg, channel)
            return
        receiver = self.receiver
        for delay, d in self.shaper.incoming(frame, self._clock()):
            if delay <= 0:
                receiver(d, None if d != frame else msg, channel)
            else:
                self._later(delay, lambda d=d: receiver(d, None, channel))


class _Datagrams(asyncio.DatagramProtocol):
    def __init__(self, on_datagram: Callable[[bytes, Address], None]) -> None:
        self._on = on_datagram
        self.transport: asyncio.DatagramTransport | None = None

    def connection_made(self, transport: asyncio.BaseTransport) -> None:
        self.transport = transport  # type: ignore[assignment]

    def datagram_received(self, data: bytes, addr: Address) -> None:
        self._on(data, addr)

    def error_received(self, exc: Exception) -> None:  # ICMP port unreachable: nobody listens yet
        pass


class UdpPort:
    """One UDP socket that talks to ``remote`` (None: nobody until a peer talks) and then
    answers whoever talks to it (like PX4's udp link), routing decoded frames with ``route``."""

    def __init__(
        self,
        remote: Address | None,
        route: Callable[[bytes, mavlink.MAVLink_message | None], None],
    ) -> None:
        self.remote = remote
        self._route = route
        self._proto: _Datagrams | None = None
        self._parser = mavlink.MAVLink(None)
        self.datagrams_in = 0

    async def open(self, bind_host: str, bind_port: int = 0, vehicles: int = 1) -> None:
        """Bind; ``vehicles``: how many autopilots this one socket stands for (a shared network
        serves all of them), each of which would have a receive buffer of its own."""
        loop = asyncio.get_running_loop()
        transport, proto = await loop.create_datagram_endpoint(
            lambda: _Datagrams(self._on_datagram), local_addr=(bind_host, bind_port)
        )
        self._proto = proto
        if vehicles > 1:
            # one autopilot process per vehicle would have the kernel's default buffer each
            # (net.core.rmem_default); one shared socket with one default buffer dropped the
            # controller's commands among 250 vehicles' setpoints (docs/sitl_mock.md)
            sock = transport.get_extra_info("socket")
            default = sock.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
            # Linux doubles what is set (bookkeeping) and caps it at net.core.rmem_max
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, default * vehicles // 2)

    @property
    def local_address(self) -> Address:
        assert self._proto is not None and self._proto.transport is not None
        return self._proto.transport.get_extra_info("sockname")[:2]

    def send(self, data: bytes) -> None:
        if self.remote is not None and self._proto is not None and self._proto.transport:
            self._proto.transport.sendto(data, self.remote)

    def close(self) -> None:
        if self._proto is not None and self._proto.transport is not None:
            self._proto.transport.close()
        self._proto = None

    def _on_datagram(self, data: bytes, addr: Address) -> None:
        self.datagrams_in += 1
        self.remote = addr
        for frame in split_frames(data):
            try:
                msg = self._parser.decode(bytearray(frame))
            except mavlink.MAVError:
                msg = None
            self._route(frame, msg)
