"""One MAVLink link: framing, demultiplexing by system id, GCS heartbeat, tlog, signing.

A link carries any number of systems (one MAVLink network keyed by system id): every message is
routed to the subscriber of its source system, whatever the component (the autopilot is
component 1, the perception companion 191). Replies to a system go to the peer it was heard on.
Bytes are parsed with pymavlink's ``parse_buffer`` as they arrive, one parser per peer, so packets
split over several datagrams or TCP reads, or several packets in one, are framed correctly. Junk
and CRC errors are counted and skipped. Every packet in and out is written to the tlog as it
passes.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.records import TlogWriter
from swarmctl.wire import signing
from swarmctl.wire.endpoint import Endpoint, parse_endpoint
from swarmctl.wire.tasks import TaskOwner
from swarmctl.wire.transports import Peer, make_transport

Handler = Callable[[mavlink.MAVLink_message], None]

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
        self._parsers: dict[Peer, mavlink.MAVLink] = {}
        self._routes: dict[int, Peer] = {}  # sysid -> peer it was last heard on
        self._subscribers: dict[int, Handler] = {}
        self._observers: list[Handler] = []
        self._transport = make_transport(self.endpoint, self._on_bytes)
        self._heartbeat_task: asyncio.Task[None] | None = None
        self._tasks: TaskOwner | None = None
        self._own_tasks = False
        self._started_s = time.monotonic()

    def _new_mav(self) -> mavlink.MAVLink:
        mav = mavlink.MAVLink(None, self.config.source_system, self.config.source_component)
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
    def subscribe(self, sysid: int, handler: Handler) -> None:
        """Route every message from system ``sysid`` (all its components) to ``handler``."""
        self._subscribers[sysid] = handler

    def unsubscribe(self, sysid: int) -> None:
        self._subscribers.pop(sysid, None)

    def add_observer(self, handler: Handler) -> None:
        """See every valid message, before routing (discovery uses it)."""
        self._observers.append(handler)

    def remove_observer(self, handler: Handler) -> None:
        with contextlib.suppress(ValueError):
            self._observers.remove(handler)

    # -- receive ---------------------------------------------------------------------------
    def _on_bytes(self, data: bytes, peer: Peer) -> None:
        parser = self._parsers.get(peer)
        if parser is None:
            parser = self._parsers[peer] = self._new_mav()
        messages = parser.parse_buffer(data) or []
        for msg in messages:
            self._on_message(msg, peer)

    def _on_message(self, msg: mavlink.MAVLink_message, peer: Peer) -> None:
        if isinstance(msg, mavlink.MAVLink_bad_data):
            if msg.reason == "Invalid signature":
                self.stats.refused_signatures += 1
            else:
                self.stats.bad_packets += 1
            return
        self.stats.packets_in += 1
        if self.tlog is not None:
            self.tlog.write(bytes(msg.get_msgbuf()))
        sysid = msg.get_srcSystem()
        self._routes[sysid] = peer
        for observer in list(self._observers):
            observer(msg)
        handler = self._subscribers.get(sysid)
        if handler is not None:
            handler(msg)

    # -- send ------------------------------------------------------------------------------
    def send(self, msg: mavlink.MAVLink_message, target_system: int | None = None) -> None:
        """Pack, log and send ``msg`` to the peer ``target_system`` was heard on (to every peer
        when the system is unknown or ``target_system`` is None). Never blocks."""
        packet = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.stats.packets_out += 1
        if self.tlog is not None:
            self.tlog.write(packet)
        peer = self._routes.get(target_system) if target_system is not None else None
        self._transport.send(packet, peer)

    async def _heartbeat_loop(self) -> None:
        beat = self.mav.heartbeat_encode(
            MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, MAV_STATE_ACTIVE
        )
        while True:
            if self._transport.peers():
                self.send(beat)
            await asyncio.sleep(self.config.heartbeat_interval_s)
