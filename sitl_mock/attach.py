"""``sitl-mock world --attach``: the tunnel world as the companion computer of external vehicles.

Connects to MAVLink endpoints where vehicles' telemetry arrives (a PX4 or ArduPilot SITL, a mock
started without a mission, a router), follows each mission vehicle's HEARTBEAT and
LOCAL_POSITION_NED, and publishes its perception as component 191 of its system back to the
endpoint it came from (autopilots forward companion messages to their other links, as ArduPilot
and PX4 SITL do). With ``--forward`` it also relays everything, both ways, to a second endpoint
(for the controller), injecting the perception there: a tiny router for setups without one.

It asks for what it reads, like every client of a real autopilot must (ArduPilot streams
nothing but HEARTBEAT until asked, per link): when a found vehicle's LOCAL_POSITION_NED has
not arrived for ``STREAM_STALE_WALL_S`` (first contact, a link loss, an autopilot reboot), it
sends MAV_CMD_SET_MESSAGE_INTERVAL for it at ``--rate-hz`` and, when that is refused, the legacy
REQUEST_DATA_STREAM for the POSITION group; it asks again every ``ASK_RETRY_WALL_S`` until the
position arrives. PX4 streams it unasked, so there attach normally never asks.

Perception is driven by the vehicle's clock: a scan is due when LOCAL_POSITION_NED's
``time_boot_ms`` has advanced by a period, so rates are simulated time whatever the speedup,
and never exceed the rate the vehicle reports its position at. The world's hazard time is that
clock too (the vehicles are assumed to boot at mission start).
"""

from __future__ import annotations

import argparse
import asyncio
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from types import TracebackType
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from sitl_mock.perception import (
    PERCEPTION_COMPONENT,
    PerceptionConfig,
    RateGate,
    VehicleState,
    WorldPerception,
    heartbeat,
)
from sitl_mock.tasks import OwnedTasks
from swarmctl.errors import UserError
from swarmctl.wire.endpoint import Endpoint, parse_endpoint
from swarmctl.wire.grid import Cell
from swarmctl.wire.transports import Peer, Transport, make_transport

if TYPE_CHECKING:
    from swarmctl.mission import Mission

#: the vehicle's autopilot component, which reports its position
_AUTOPILOT_COMPONENT = 1
#: wall seconds between hello heartbeats sent to vehicles not found yet (udpout, tcp)
_HELLO_WALL_S = 1.0
_NOT_VEHICLES = (mavlink2.MAV_TYPE_GCS, mavlink2.MAV_TYPE_ONBOARD_CONTROLLER)
#: wall seconds without LOCAL_POSITION_NED after which a found vehicle is asked (again)
STREAM_STALE_WALL_S = 2.0
#: wall seconds between two asks of one vehicle while its position does not come
ASK_RETRY_WALL_S = 1.0
_SET_INTERVAL = mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL


def parse_flag_endpoint(text: str, flag: str) -> Endpoint:
    """A connection string given with ``flag``; a bad one is a :class:`UserError` naming it."""
    try:
        return parse_endpoint(text)
    except UserError as exc:
        raise UserError(f"{flag}: {exc}") from None


@dataclass
class Tracked:
    """One mission vehicle as seen over MAVLink."""

    uav: str
    sysid: int
    start: Cell
    encoder: mavlink2.MAVLink
    scan_gate: RateGate
    heartbeat_gate: RateGate
    link: Transport | None = None
    peer: Peer | None = None
    found: bool = False
    crashed: bool = False
    scans_sent: int = 0
    position_wall: float = -math.inf  # when its last LOCAL_POSITION_NED arrived
    asked_wall: float = -math.inf  # when it was last asked for it
    asks: int = 0  # SET_MESSAGE_INTERVAL requests sent
    fallbacks: int = 0  # REQUEST_DATA_STREAM sent after a refusal


@dataclass
class Attachment:
    """Publishes a mission's world as perception for external vehicles (async context manager).

    Args:
        endpoints: where the vehicles' telemetry arrives.
        mission: a loaded ``swarmctl.mission.Mission`` (world, sensor, fleet).
        sysids: system id of each fleet entry in fleet order; None = the mission's, else 1..N.
        config: perception rates (simulated time, capped at the position rate).
        forward: optional endpoint everything is relayed to (and perception injected into).
        on_found: called with one line per vehicle found.
        on_note: called with one line when a vehicle is first asked for its position, and
            when it first refuses SET_MESSAGE_INTERVAL.
    """

    endpoints: Sequence[Endpoint]
    mission: Mission
    sysids: Sequence[int] | None = None
    config: PerceptionConfig = field(default_factory=PerceptionConfig)
    forward: Endpoint | None = None
    on_found: Callable[[str], None] = print
    on_note: Callable[[str], None] = print
    vehicles: dict[int, Tracked] = field(default_factory=dict, init=False)
    bad_packets: int = field(default=0, init=False)

    def __post_init__(self) -> None:
        fleet = self.mission.fleet
        if self.sysids is not None and len(self.sysids) != len(fleet):
            raise UserError(
                f"--sysids: {len(self.sysids)} system ids for a fleet of {len(fleet)} "
                f"({', '.join(e.id for e in fleet)})"
            )
        ids = self.sysids or [
            e.sysid if e.sysid is not None else i + 1 for i, e in enumerate(fleet)
        ]
        if len(set(ids)) != len(ids):
            raise UserError(f"--sysids: duplicate system ids in {list(ids)}")
        for entry, sysid in zip(fleet, ids, strict=True):
            self.vehicles[sysid] = Tracked(
                uav=entry.id,
                sysid=sysid,
                start=tuple(entry.start),
                encoder=mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=PERCEPTION_COMPONENT),
                scan_gate=RateGate(self.config.rate_hz),
                heartbeat_gate=RateGate(self.config.heartbeat_rate_hz),
            )
        self.perception = WorldPerception(self.mission.world, self.mission.sensor)
        self._heartbeat = heartbeat()
        self._parsers: dict[tuple[int, Peer], mavlink2.MAVLink] = {}
        self._links: list[Transport] = []
        self._forward: Transport | None = None
        self._tasks = OwnedTasks()  # the hello loop, cancelled on close

    async def __aenter__(self) -> Attachment:
        try:
            for endpoint in self.endpoints:
                link = make_transport(endpoint, self._from_vehicles_on(len(self._links)))
                self._links.append(link)
                await _start(link, "--attach")
            if self.forward is not None:
                self._forward = make_transport(self.forward, self._from_forward)
                await _start(self._forward, "--forward")
        except BaseException:
            await self.close()
            raise
        await self._tasks.open()
        self._tasks.start(self._hello(), name="attach hello")
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self.close(exc_type, exc, tb)

    async def close(
        self,
        exc_type: type[BaseException] | None = None,
        exc: BaseException | None = None,
        tb: TracebackType | None = None,
    ) -> None:
        """Stop the hello loop (``MockCrashed`` if it had crashed) and close the links."""
        try:
            await self._tasks.close(exc_type, exc, tb)
        finally:
            for link in [*self._links, self._forward]:
                if link is not None:
                    await link.close()

    async def _hello(self) -> None:
        """Heartbeats for vehicles not found yet, so udpout/tcp peers learn about us."""
        while True:
            for tracked in self.vehicles.values():
                if not tracked.found:
                    data = self._heartbeat.pack(tracked.encoder)
                    for link in self._links:
                        link.send(data)
            await asyncio.sleep(_HELLO_WALL_S)

    def _from_forward(self, data: bytes, _: Peer) -> None:
        for link in self._links:
            link.send(data)

    def _from_vehicles_on(self, index: int) -> Callable[[bytes, Peer], None]:
        return lambda data, peer: self._from_vehicles(self._links[index], data, peer)

    def _from_vehicles(self, link: Transport, data: bytes, peer: Peer) -> None:
        if self._forward is not None:
            self._forward.send(data)
        key = (id(link), peer)
        parser = self._parsers.get(key)
        if parser is None:
            parser = self._parsers[key] = mavlink2.MAVLink(None)
            parser.robust_parsing = True
        try:
            messages = parser.parse_buffer(data) or []
        except mavlink2.MAVError:
            self.bad_packets += 1
            return
        for msg in messages:
            self._handle(msg, link, peer)

    def _handle(self, msg: mavlink2.MAVLink_message, link: Transport, peer: Peer) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.bad_packets += 1
            return
        tracked = self.vehicles.get(msg.get_srcSystem())
        if tracked is None or msg.get_srcComponent() != _AUTOPILOT_COMPONENT:
            return
        if kind == "HEARTBEAT":
            if msg.type in _NOT_VEHICLES or msg.autopilot == mavlink2.MAV_AUTOPILOT_INVALID:
                return
            tracked.link, tracked.peer = link, peer
            tracked.crashed = msg.system_status == mavlink2.MAV_STATE_EMERGENCY
            if not tracked.found:
                tracked.found = True
                self.on_found(
                    f"found sysid {tracked.sysid} = {tracked.uav} (start {list(tracked.start)}) "
                    f"on {link.endpoint.text}: publishing perception as component "
                    f"{PERCEPTION_COMPONENT}"
                )
            self._ask_if_silent(tracked)
        elif kind == "LOCAL_POSITION_NED" and tracked.found and not tracked.crashed:
            tracked.position_wall = time.monotonic()
            self._publish(
                tracked, VehicleState(tracked.start, (msg.x, msg.y, msg.z), msg.time_boot_ms / 1e3)
            )
        elif (
            kind == "COMMAND_ACK"
            and msg.command == _SET_INTERVAL
            and msg.target_component == PERCEPTION_COMPONENT
            and msg.result != mavlink2.MAV_RESULT_ACCEPTED
        ):
            self._fall_back(tracked, msg.result)

    def _ask_if_silent(self, tracked: Tracked) -> None:
        """Ask for LOCAL_POSITION_NED when it has not come for a while (see module doc)."""
        now = time.monotonic()
        if now - tracked.position_wall < STREAM_STALE_WALL_S:
            return
        if now - tracked.asked_wall < ASK_RETRY_WALL_S:
            return
        tracked.asked_wall = now
        tracked.asks += 1
        interval_us = 1e6 / self.config.rate_hz
        self._send(
            tracked,
            mavlink2.MAVLink_command_long_message(
                tracked.sysid,
                _AUTOPILOT_COMPONENT,
                _SET_INTERVAL,
                0,
                mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
                interval_us,
                0,
                0,
                0,
                0,
                0,
            ),
        )
        if tracked.asks == 1:
            self.on_note(
                f"asked sysid {tracked.sysid} for LOCAL_POSITION_NED at {self.config.rate_hz:g} Hz "
                "(SET_MESSAGE_INTERVAL)"
            )

    def _fall_back(self, tracked: Tracked, result: int) -> None:
        """SET_MESSAGE_INTERVAL refused: the legacy request for the POSITION stream group."""
        tracked.fallbacks += 1
        self._send(
            tracked,
            mavlink2.MAVLink_request_data_stream_message(
                tracked.sysid,
                _AUTOPILOT_COMPONENT,
                mavlink2.MAV_DATA_STREAM_POSITION,
                max(1, math.ceil(self.config.rate_hz)),
                1,
            ),
        )
        if tracked.fallbacks == 1:
            self.on_note(
                f"sysid {tracked.sysid} refused SET_MESSAGE_INTERVAL (result {result}): "
                "sent REQUEST_DATA_STREAM for the POSITION group"
            )

    def _send(self, tracked: Tracked, msg: mavlink2.MAVLink_message) -> None:
        data = msg.pack(tracked.encoder)
        if tracked.link is not None:
            tracked.link.send(data, tracked.peer)

    def _publish(self, tracked: Tracked, state: VehicleState) -> None:
        out: list[mavlink2.MAVLink_message] = []
        if tracked.heartbeat_gate.due(state.time_boot_s):
            out.append(self._heartbeat)
        if tracked.scan_gate.due(state.time_boot_s):
            out.extend(self.perception.messages(state, state.time_boot_s))
            tracked.scans_sent += 1
        for msg in out:
            data = msg.pack(tracked.encoder)
            if tracked.link is not None:
                tracked.link.send(data, tracked.peer)
            if self._forward is not None:
                self._forward.send(data)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Flags of ``sitl-mock world``."""
    parser.add_argument(
        "--attach",
        action="append",
        required=True,
        metavar="ENDPOINT",
        help="where vehicle telemetry arrives: udpin:HOST:PORT, udpout:HOST:PORT or "
        "tcp:HOST:PORT (repeat for several)",
    )
    parser.add_argument("--mission", required=True, help="mission file (world, sensor, fleet)")
    parser.add_argument("--sysids", help="system id of each fleet entry in fleet order, e.g. 1,2,3")
    parser.add_argument(
        "--rate-hz", type=float, default=10.0, help="scans per simulated second (default 10)"
    )
    parser.add_argument(
        "--forward", metavar="ENDPOINT", help="also relay all traffic to this endpoint"
    )
    parser.add_argument(
        "--max-wall-s", type=float, help="stop after this many wall seconds (default: run)"
    )


def parse_sysids(text: str) -> list[int]:
    """``"1,2,3"`` -> ``[1, 2, 3]``; anything else is a :class:`UserError` naming ``--sysids``."""
    try:
        ids = [int(part) for part in text.split(",")]
    except ValueError:
        raise UserError(
            f"--sysids {text!r}: expected comma-separated system ids, e.g. 1,2,3"
        ) from None
    if not all(1 <= i <= 255 for i in ids):
        raise UserError(f"--sysids {text!r}: system ids must be 1..255")
    return ids


def run(args: argparse.Namespace) -> int:
    """``sitl-mock world --attach ...``: runs until interrupted or ``--max-wall-s``."""
    from swarmctl.mission import load_mission

    if args.rate_hz <= 0:
        raise UserError(f"--rate-hz {args.rate_hz:g}: must be positive")
    attachment = Attachment(
        endpoints=[parse_flag_endpoint(e, "--attach") for e in args.attach],
        mission=load_mission(args.mission),
        sysids=parse_sysids(args.sysids) if args.sysids else None,
        config=PerceptionConfig(rate_hz=args.rate_hz),
        forward=parse_flag_endpoint(args.forward, "--forward") if args.forward else None,
        on_found=lambda line: print(line, flush=True),
        on_note=lambda line: print(line, flush=True),
    )
    try:
        asyncio.run(_serve(attachment, args.max_wall_s))
    except KeyboardInterrupt:
        print("sitl-mock world: interrupted", file=sys.stderr)
    return 0


async def _start(link: Transport, flag: str) -> None:
    try:
        await link.start()
    except UserError as exc:
        raise UserError(f"{flag}: {exc}") from None


async def _serve(attachment: Attachment, max_wall_s: float | None) -> None:
    async with attachment:
        print(
            f"attached to {', '.join(e.text for e in attachment.endpoints)}: waiting for "
            f"{len(attachment.vehicles)} vehicles",
            flush=True,
        )
        if max_wall_s is None:
            await asyncio.Event().wait()
        else:
            await asyncio.sleep(max_wall_s)
