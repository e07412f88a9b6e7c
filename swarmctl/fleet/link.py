"""One MAVLink link: framing, demultiplexing by system id, GCS heartbeat, tlog, signing.

A link carries any number of systems (one MAVLink network keyed by system id): every message is
routed to the subscriber of its source system, whatever the component (the autopilot is
component 1, the perception companion 191). Bytes are parsed with pymavlink's ``parse_buffer``
as they arrive, one parser per peer, so packets split over several datagrams or TCP reads, or
several packets in one, are framed correctly. Junk and CRC errors are counted and skipped.
Every packet in and out is written to the tlog as it passes, whatever happens to it next.

Sources are bound: a system id belongs to the peer (address, TCP connection) it was first heard
from, and replies go there. Frames claiming it from any other peer are counted and dropped, never
routed (the forged-traffic probe of issue 10); the subscriber hears of each such source once. A
stream peer that has gone (a closed TCP connection) frees its systems for the next one.

Decoding is skimmed: subscribers say which message types they read, and a frame of any other
type is framed, CRC-checked, counted and logged but never unpacked (``SkimParser``). A
subscriber or observer that names no types makes the link decode everything. Skimmed frames are
counted per source component and message id (``unread``): what a vehicle's stream keeper asks
its autopilot to stop sending.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.records import TlogWriter
from swarmctl.wire import signing
from swarmctl.wire.endpoint import Endpoint, parse_endpoint
from swarmctl.wire.tasks import TaskOwner
from swarmctl.wire.transports import Peer, make_transport

Handler = Callable[[mavlink.MAVLink_message], None]
#: told ``(source, bound)`` (peers as text) the first time a peer claims a bound system
ConflictHandler = Callable[[str, str], None]

MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8
MAV_STATE_ACTIVE = 4


@dataclass(frozen=True)
class LinkConfig:
    """Who we are on the network and how often we say so."""

    source_system: int = 255
    source_component: int = 190  # MAV_COMP_ID_MISSIONPLANNER
    heartbeat_interval_s: float = 1.0


@dataclass
class LinkStats:
    """Counters for the debrief and for tests."""

    packets_in: int = 0
    packets_out: int = 0
    bad_packets: int = 0  # CRC errors, junk bytes, bad lengths
    refused_signatures: int = 0  # unsigned or badly signed while signing is required
    source_conflicts: int = 0  # frames claiming a system bound to another peer: dropped
    skimmed: int = 0  # valid frames of a type nobody reads: logged, not decoded


class Link:
    """A MAVLink connection over any transport, shared by every system heard on it."""

    def __init__(
        self,
        endpoint: str | Endpoint,
        config: LinkConfig | None = None,
        tlog: TlogWriter | None = None,
        signing_config: signing.SigningConfig | None = None,
    ) -> None:
        self.endpoint = endpoint if isinstance(endpoint, Endpoint) else parse_endpoint(endpoint)
        self.config = config or LinkConfig()
        self.tlog = tlog
        self.signing = signing_config
        self.stats = LinkStats()
        #: encoder for everything we send; also builds messages (``link.mav.heartbeat_encode``)
        self.mav = self._new_mav()
        self._parsers: dict[Peer, SkimParser] = {}
        self._bound: dict[int, Peer] = {}  # sysid -> the peer it belongs to
        self._conflicts: set[tuple[Peer, int]] = set()  # (peer, sysid) already reported
        self._subscribers: dict[int, _Subscriber] = {}
        #: (sysid, compid) -> message id -> frames skimmed since that system was subscribed
        self._unread: dict[tuple[int, int], dict[int, int]] = {}
        self._observers: list[tuple[Handler, frozenset[str] | None]] = []
        #: message ids decoded (None: all), from what subscribers and observers read
        self.decoded_ids: frozenset[int] | None = frozenset()
        self._transport = make_transport(self.endpoint, self._on_bytes)
        self._heartbeat_task: asyncio.Task[None] | None = None
        self._tasks: TaskOwner | None = None
        self._own_tasks = False
        self._started_s = time.monotonic()

    def _new_mav(self) -> SkimParser:
        mav = SkimParser(self, self.config.source_system, self.config.source_component)
        mav.robust_parsing = True
        if self.signing is not None:
            signing.configure(mav, self.signing)
        return mav

    # -- lifecycle -------------------------------------------------------------------------
    async def open(self, tasks: TaskOwner | None = None) -> Link:
        """Open the transport and start the 1 Hz GCS heartbeat, both in ``tasks`` (the
        fleet's); a link opened alone owns its tasks.

        Raises:
            UserError: the endpoint cannot be opened (port in use, no such device).
        """
        self._own_tasks = tasks is None
        self._tasks = tasks or await TaskOwner(f"link {self.endpoint.text}").open()
        try:
            await self._transport.start(self._tasks)
        except BaseException:
            await self.aclose()
            raise
        self._heartbeat_task = self._tasks.spawn(
            f"gcs heartbeat {self.endpoint.text}", self._heartbeat_loop()
        )
        return self

    async def aclose(self) -> None:
        """Stop the heartbeat and close the transport; safe to call twice."""
        if self._tasks is not None:
            await self._tasks.cancel([self._heartbeat_task])
        self._heartbeat_task = None
        await self._transport.close()
        if self._tasks is not None and self._own_tasks:
            await self._tasks.aclose()
        self._tasks = None

    async def __aenter__(self) -> Link:
        return await self.open()

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    @property
    def local_address(self) -> tuple[str, int] | None:
        """The bound (host, port) of a listening endpoint (useful with port 0)."""
        return self._transport.local_address

    def time_boot_ms(self) -> int:
        """Milliseconds since this link opened: our ``time_boot_ms`` in outgoing messages."""
        return int((time.monotonic() - self._started_s) * 1000) & 0xFFFFFFFF

    # -- routing ---------------------------------------------------------------------------
    def backlog(self) -> bool:
        """Something has arrived that the link has not read yet (see ``Transport.backlog``)."""
        return self._transport.backlog()

    def subscribe(
        self,
        sysid: int,
        handler: Handler,
        kinds: Iterable[str] | None = None,
        on_conflict: ConflictHandler | None = None,
    ) -> None:
        """Route every message of the types ``kinds`` (None: all) from system ``sysid``, all
        its components, to ``handler``; subscribing again replaces the entry."""
        self._subscribers[sysid] = _Subscriber(handler, _frozen(kinds), on_conflict)
        self._update_decoded()

    def unsubscribe(self, sysid: int) -> None:
        self._subscribers.pop(sysid, None)
        self._update_decoded()

    def add_observer(self, handler: Handler, kinds: Iterable[str] | None = None) -> None:
        """See every valid message of ``kinds`` (None: all) from any bound source, before
        routing (discovery uses it)."""
        self._observers.append((handler, _frozen(kinds)))
        self._update_decoded()

    def remove_observer(self, handler: Handler) -> None:
        self._observers = [(h, k) for h, k in self._observers if h != handler]
        self._update_decoded()

    def unread(self, sysid: int, compid: int) -> dict[int, int]:
        """Frames per message id from component ``compid`` of ``sysid`` that nobody on the link
        reads (skimmed, and still not decoded), counted since the system was subscribed."""
        decoded = self.decoded_ids
        counts = self._unread.get((sysid, compid), {})
        if decoded is None:
            return {}
        return {m: n for m, n in counts.items() if m not in decoded}

    def bound_peer(self, sysid: int) -> Peer | None:
        """The peer system ``sysid`` belongs to (None: not heard yet)."""
        return self._bound.get(sysid)

    def _update_decoded(self) -> None:
        wanted = [s.kinds for s in self._subscribers.values()] + [k for _, k in self._observers]
        if any(k is None for k in wanted):
            self.decoded_ids = None
            return
        names = set().union(*(k for k in wanted if k is not None))
        self.decoded_ids = frozenset(_msg_id(n) for n in names)

    # -- receive ---------------------------------------------------------------------------
    def _on_bytes(self, data: bytes, peer: Peer) -> None:
        parser = self._parsers.get(peer)
        if parser is None:
            parser = self._parsers[peer] = self._new_mav()
        for msg in parser.frames(data):
            self._on_message(msg, peer)

    def _on_message(self, msg: mavlink.MAVLink_message | _Skimmed, peer: Peer) -> None:
        if isinstance(msg, mavlink.MAVLink_bad_data):
            if msg.reason == "Invalid signature":
                self.stats.refused_signatures += 1
            else:
                self.stats.bad_packets += 1
            return
        self.stats.packets_in += 1
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())
        if isinstance(msg, _Skimmed):
            self.stats.skimmed += 1
            source = msg.source
            if source[0] in self._subscribers and self._bound.get(source[0]) == peer:
                counts = self._unread.setdefault(source, {})
                counts[msg.msg_id] = counts.get(msg.msg_id, 0) + 1
            return
        sysid = msg.get_srcSystem()
        if not self._from_owner(sysid, peer):
            return
        kind = msg.get_type()
        for observer, kinds in list(self._observers):
            if kinds is None or kind in kinds:
                observer(msg)
        sub = self._subscribers.get(sysid)
        if sub is not None and (sub.kinds is None or kind in sub.kinds):
            sub.handler(msg)

    def _from_owner(self, sysid: int, peer: Peer) -> bool:
        """Bind an unknown system to ``peer``; False (counted, reported once) when the system
        belongs to another peer that is still connected."""
        bound = self._bound.get(sysid)
        if bound == peer:
            return True
        if bound is None or bound not in self._transport.peers():
            self._bound[sysid] = peer
            return True
        self.stats.source_conflicts += 1
        if (peer, sysid) not in self._conflicts:
            self._conflicts.add((peer, sysid))
            sub = self._subscribers.get(sysid)
            if sub is not None and sub.on_conflict is not None:
                sub.on_conflict(_peer_text(peer), _peer_text(bound))
        return False

    # -- send ------------------------------------------------------------------------------
    def send(self, msg: mavlink.MAVLink_message, target_system: int | None = None) -> None:
        """Pack, log and send ``msg`` to the peer ``target_system`` is bound to (to every peer
        when the system is unknown or ``target_system`` is None). Never blocks."""
        packet = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.stats.packets_out += 1
        if self.tlog is not None:
            self.tlog.write(packet)
        peer = self._bound.get(target_system) if target_system is not None else None
        self._transport.send(packet, peer)

    async def _heartbeat_loop(self) -> None:
        beat = self.mav.heartbeat_encode(
            MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE
        )
        while True:
            if self._transport.peers():
                self.send(beat)
            await asyncio.sleep(self.config.heartbeat_interval_s)


@dataclass(frozen=True)
class _Subscriber:
    handler: Handler
    kinds: frozenset[str] | None
    on_conflict: ConflictHandler | None


def _frozen(kinds: Iterable[str] | None) -> frozenset[str] | None:
    return None if kinds is None else frozenset(kinds)


def _msg_id(name: str) -> int:
    return int(getattr(mavlink, f"MAVLINK_MSG_ID_{name}"))


def _peer_text(peer: Peer) -> str:
    if isinstance(peer, tuple):
        return ":".join(str(p) for p in peer)
    return f"connection {peer}" if isinstance(peer, int) else str(peer)


class _Skimmed:
    """A valid frame of a type nobody on the link reads: kept for the tlog, never unpacked."""

    __slots__ = ("msg_id", "_buf")

    def __init__(self, msg_id: int, buf: bytes) -> None:
        self.msg_id = msg_id
        self._buf = buf

    @property
    def source(self) -> tuple[int, int]:
        """(sysid, compid) from the header."""
        if self._buf[0] == mavlink.PROTOCOL_MARKER_V2:
            return self._buf[5], self._buf[6]
        return self._buf[3], self._buf[4]

    def get_msgbuf(self) -> bytes:
        return self._buf


class SkimParser(mavlink.MAVLink):
    """pymavlink's parser that skims: a frame whose message id the link does not decode is
    only length- and CRC-checked (the CRC is C code) and returned as ``_Skimmed``; unpacking a
    payload into a message object is most of a decode's cost. A datagram that is exactly one
    whole frame (what autopilots send over UDP) skips pymavlink's byte-by-byte framing and is
    skimmed or decoded at once. With a signing key every frame goes through the full decode,
    which checks the signature."""

    def __init__(self, link: Link, source_system: int, source_component: int) -> None:
        super().__init__(None, source_system, source_component)
        self._link = link

    def skim(self, frame: bytes | bytearray, msg_id: int) -> _Skimmed | None:
        """Whole frame ``frame`` of ``msg_id`` as ``_Skimmed`` when the link does not decode
        that type and its CRC holds; None: decode it the normal way (which also counts a
        bad one)."""
        decoded = self._link.decoded_ids
        if decoded is None or msg_id in decoded or self.signing.secret_key is not None:
            return None
        kind = mavlink.mavlink_map.get(msg_id)
        if kind is not None:  # an unknown id has no CRC extra: nothing to check it with
            signed = frame[0] == mavlink.PROTOCOL_MARKER_V2 and frame[2]
            end = len(frame) - 2 - (13 if signed else 0)
            crc = mavlink.x25crc(bytes(frame[1:end]) + bytes((kind.crc_extra,))).crc
            if crc != frame[end] | frame[end + 1] << 8:
                return None
        return _Skimmed(msg_id, bytes(frame))

    def frames(self, data: bytes) -> list[mavlink.MAVLink_message | _Skimmed]:
        """Every frame completed by ``data`` (bad ones as BAD_DATA messages)."""
        if not self.buf_len():  # nothing pending: a datagram of one frame needs no framing
            msg_id = whole_frame_id(data)
            if msg_id is not None:
                return [self._one(data, msg_id)]
        return list(self.parse_buffer(data) or [])

    def _one(self, frame: bytes, msg_id: int) -> mavlink.MAVLink_message | _Skimmed:
        """One whole frame, skimmed or decoded, as ``parse_buffer`` would return it."""
        skimmed = self.skim(frame, msg_id)
        if skimmed is not None:
            return skimmed
        self.total_packets_received += 1
        buf = bytearray(frame)
        try:
            return super().decode(buf)
        except mavlink.MAVError as exc:
            self.total_receive_errors += 1
            return mavlink.MAVLink_bad_data(buf, exc.message)

    def decode(self, msgbuf: bytearray) -> mavlink.MAVLink_message:
        msg_id = whole_frame_id(msgbuf)
        skimmed = self.skim(msgbuf, msg_id) if msg_id is not None else None
        return skimmed if skimmed is not None else super().decode(msgbuf)  # type: ignore[return-value]


def whole_frame_id(frame: bytes | bytearray) -> int | None:
    """The message id of ``frame`` when it is exactly one frame by its header (MAVLink 1, or 2
    with no incompatibility flag but signing); None otherwise (the parser frames it)."""
    if len(frame) < 8:
        return None
    if frame[0] == mavlink.PROTOCOL_MARKER_V2:
        flags = frame[2]
        if len(frame) < 12 or flags & ~mavlink.MAVLINK_IFLAG_SIGNED:
            return None
        signature = 13 if flags else 0
        if len(frame) != 12 + frame[1] + signature:
            return None
        return frame[7] | frame[8] << 8 | frame[9] << 16
    if frame[0] == mavlink.PROTOCOL_MARKER_V1 and len(frame) == 8 + frame[1]:
        return frame[5]
    return None
