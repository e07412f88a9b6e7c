"""``sitl-mock world --attach``: the tunnel world as the companion computer of external vehicles.

Connects to MAVLink endpoints where vehicles' telemetry arrives (a PX4 or ArduPilot SITL, a mock
started without a mission, a router), follows each mission vehicle's HEARTBEAT and
LOCAL_POSITION_NED, and publishes its perception as component 191 of its system back to the
endpoint it came from (autopilots forward companion messages to their other links, as ArduPilot
and PX4 SITL do). With ``--forward`` it also relays everything, both ways, to a second endpoint
(for the controller), injecting the perception there: a tiny router for setups without one.

Perception is driven by the vehicle's clock: a scan is due when LOCAL_POSITION_NED's
``time_boot_ms`` has advanced by a period, so rates are simulated time whatever the speedup,
and never exceed the rate the vehicle reports its position at. The world's hazard time is that
clock too (the vehicles are assumed to boot at mission start).
"""

from __future__ import annotations

import argparse
import asyncio
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from sitl_mock.perception import (
    PERCEPTION_COMPONENT,
    PerceptionConfig,
    RateGate,
    VehicleState,
    WorldPerception,
    heartbeat,
)
from swarmctl.errors import UserError
from swarmctl.grid import Cell

#: schemes of pymavlink connection strings this mode speaks
SCHEMES = ("udpin", "udpout", "tcp")
#: the vehicle's autopilot component, which reports its position
_AUTOPILOT_COMPONENT = 1
#: wall seconds between hello heartbeats sent to vehicles not found yet (udpout, tcp)
_HELLO_WALL_S = 1.0
_NOT_VEHICLES = (mavlink2.MAV_TYPE_GCS, mavlink2.MAV_TYPE_ONBOARD_CONTROLLER)

Address = tuple[str, int] | None


@dataclass(frozen=True)
class EndpointSpec:
    """A parsed connection string: ``udpin:``, ``udpout:`` or ``tcp:`` then ``HOST:PORT``."""

    scheme: str
    host: str
    port: int

    @classmethod
    def parse(cls, text: str, flag: str = "--attach") -> EndpointSpec:
        """Parse ``text``; a bad string is a :class:`UserError` naming ``flag``."""
        scheme, _, rest = text.partition(":")
        host, _, port = rest.rpartition(":")
        if scheme not in SCHEMES or not host or not port.isdigit() or not 0 < int(port) < 65536:
            raise UserError(
                f"{flag} {text!r}: expected udpin:HOST:PORT, udpout:HOST:PORT or tcp:HOST:PORT"
            )
        return cls(scheme, host, int(port))

    def __str__(self) -> str:
        return f"{self.scheme}:{self.host}:{self.port}"


class Endpoint:
    """One MAVLink endpoint on the asyncio loop; ``on_data(endpoint, data, address)`` gets
    every datagram or stream chunk. ``send`` reaches every known peer (udpin peers are whoever
    sent to us; udpout and tcp have one), ``send_to`` one of them."""

    def __init__(self, spec: EndpointSpec, on_data: Callable[[Endpoint, bytes, Address], None]):
        self.spec = spec
        self.on_data = on_data
        self.peers: list[Address] = []
        self._udp: asyncio.DatagramTransport | None = None
        self._writer: asyncio.StreamWriter | None = None
        self._reader_task: asyncio.Task[None] | None = None

    async def open(self) -> None:
        """Bind, or connect; failures are :class:`UserError` naming the endpoint."""
        loop = asyncio.get_running_loop()
        spec = self.spec
        try:
            if spec.scheme == "tcp":
                reader, self._writer = await asyncio.wait_for(
                    asyncio.open_connection(spec.host, spec.port), timeout=5.0
                )
                self.peers = [None]
                self._reader_task = asyncio.create_task(self._read_stream(reader))
                return
            local = (spec.host, spec.port) if spec.scheme == "udpin" else None
            remote = (spec.host, spec.port) if spec.scheme == "udpout" else None
            self._udp, _ = await loop.create_datagram_endpoint(
                lambda: _Datagrams(self), local_addr=local, remote_addr=remote
            )
            if remote is not None:
                self.peers = [None]
        except (OSError, TimeoutError) as exc:
            raise UserError(f"--attach {spec}: cannot open: {exc}") from None

    async def _read_stream(self, reader: asyncio.StreamReader) -> None:
        while chunk := await reader.read(65536):
            self.on_data(self, chunk, None)

    def received_from(self, address: Address) -> None:
        if address not in self.peers:
            self.peers.append(address)

    def send(self, data: bytes) -> None:
        for peer in self.peers:
            self.send_to(data, peer)

    def send_to(self, data: bytes, address: Address) -> None:
        if self._writer is not None:
            self._writer.write(data)
        elif self._udp is not None and address is not None:
            self._udp.sendto(data, address)
        elif self._udp is not None:
            self._udp.sendto(data)

    def close(self) -> None:
        if self._reader_task is not None:
            self._reader_task.cancel()
        if self._writer is not None:
            self._writer.close()
        if self._udp is not None:
            self._udp.close()


class _Datagrams(asyncio.DatagramProtocol):
    def __init__(self, endpoint: Endpoint) -> None:
        self.endpoint = endpoint

    def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
        address = None if self.endpoint.spec.scheme == "udpout" else addr
        if address is not None:
            self.endpoint.received_from(address)
        self.endpoint.on_data(self.endpoint, data, address)

    def error_received(self, exc: Exception) -> None:  # ICMP port unreachable: peer not up yet
        pass


@dataclass
class Tracked:
    """One mission vehicle as seen over MAVLink."""

    uav: str
    sysid: int
    start: Cell
    encoder: Any
    scan_gate: RateGate
    heartbeat_gate: RateGate
    endpoint: Endpoint | None = None
    address: Address = None
    found: bool = False
    crashed: bool = False
    scans_sent: int = 0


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
    """

    endpoints: Sequence[EndpointSpec]
    mission: Any
    sysids: Sequence[int] | None = None
    config: PerceptionConfig = field(default_factory=PerceptionConfig)
    forward: EndpointSpec | None = None
    on_found: Callable[[str], None] = print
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
        self._parsers: dict[tuple[int, Address], Any] = {}
        self._links: list[Endpoint] = []
        self._forward: Endpoint | None = None
        self._hello_task: asyncio.Task[None] | None = None

    async def __aenter__(self) -> Attachment:
        try:
            for spec in self.endpoints:
                link = Endpoint(spec, self._from_vehicles)
                self._links.append(link)
                await link.open()
            if self.forward is not None:
                self._forward = Endpoint(self.forward, self._from_forward)
                await self._forward.open()
        except BaseException:
            self.close()
            raise
        self._hello_task = asyncio.create_task(self._hello())
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._hello_task is not None:
            self._hello_task.cancel()
        for link in [*self._links, self._forward]:
            if link is not None:
                link.close()

    async def _hello(self) -> None:
        """Heartbeats for vehicles not found yet, so udpout/tcp peers learn about us."""
        while True:
            for tracked in self.vehicles.values():
                if not tracked.found:
                    data = self._heartbeat.pack(tracked.encoder)
                    for link in self._links:
                        link.send(data)
            await asyncio.sleep(_HELLO_WALL_S)

    def _from_forward(self, _: Endpoint, data: bytes, __: Address) -> None:
        for link in self._links:
            link.send(data)

    def _from_vehicles(self, link: Endpoint, data: bytes, address: Address) -> None:
        if self._forward is not None:
            self._forward.send(data)
        key = (id(link), address)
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
            self._handle(msg, link, address)

    def _handle(self, msg: Any, link: Endpoint, address: Address) -> None:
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
            tracked.endpoint, tracked.address = link, address
            tracked.crashed = msg.system_status == mavlink2.MAV_STATE_EMERGENCY
            if not tracked.found:
                tracked.found = True
                self.on_found(
                    f"found sysid {tracked.sysid} = {tracked.uav} (start {list(tracked.start)}) "
                    f"on {link.spec}: publishing perception as component {PERCEPTION_COMPONENT}"
                )
        elif kind == "LOCAL_POSITION_NED" and tracked.found and not tracked.crashed:
            self._publish(
                tracked, VehicleState(tracked.start, (msg.x, msg.y, msg.z), msg.time_boot_ms / 1e3)
            )

    def _publish(self, tracked: Tracked, state: VehicleState) -> None:
        out: list[Any] = []
        if tracked.heartbeat_gate.due(state.time_boot_s):
            out.append(self._heartbeat)
        if tracked.scan_gate.due(state.time_boot_s):
            out.extend(self.perception.messages(state, state.time_boot_s))
            tracked.scans_sent += 1
        for msg in out:
            data = msg.pack(tracked.encoder)
            if tracked.endpoint is not None:
                tracked.endpoint.send_to(data, tracked.address)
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
        endpoints=[EndpointSpec.parse(e) for e in args.attach],
        mission=load_mission(args.mission),
        sysids=parse_sysids(args.sysids) if args.sysids else None,
        config=PerceptionConfig(rate_hz=args.rate_hz),
        forward=EndpointSpec.parse(args.forward, "--forward") if args.forward else None,
        on_found=lambda line: print(line, flush=True),
    )
    try:
        asyncio.run(_serve(attachment, args.max_wall_s))
    except KeyboardInterrupt:
        print("sitl-mock world: interrupted", file=sys.stderr)
    return 0


async def _serve(attachment: Attachment, max_wall_s: float | None) -> None:
    async with attachment:
        print(
            f"attached to {', '.join(str(e) for e in attachment.endpoints)}: waiting for "
            f"{len(attachment.vehicles)} vehicles",
            flush=True,
        )
        if max_wall_s is None:
            await asyncio.Event().wait()
        else:
            await asyncio.sleep(max_wall_s)
