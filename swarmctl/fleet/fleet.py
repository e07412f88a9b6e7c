"""The fleet for one mission: open the links, find the vehicles by system id, bind them.

Each fleet entry flies over its own ``connect:`` endpoint or over the shared ``network:`` one.
On each endpoint the autopilots are found from their HEARTBEATs (a real autopilot: autopilot
field not MAV_AUTOPILOT_INVALID). An entry with ``sysid`` binds to that system; the other entries
take the remaining systems in order of system id. After the first autopilot heartbeat on an
endpoint we listen ``settle_s`` longer, so every system beating at 1 Hz has been heard before
the order is fixed. Anything that does not match the mission is a ``UserError`` naming the
endpoint and the expected and found system ids.

The fleet owns one ``TaskOwner`` (an ``asyncio.TaskGroup``) for every task it starts: each
link's GCS heartbeat and transport readers, each vehicle's link monitor and stream keeper, the
shared setpoint clock. A crash in any of them is logged with its traceback and raised once by
``check()``, which the mission loop calls every tick; closing the fleet cancels and awaits them
all, bounded.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError
from swarmctl.fleet.flavours import FLAVOURS, flavour_for
from swarmctl.fleet.link import MAV_AUTOPILOT_INVALID, Link, LinkConfig
from swarmctl.fleet.setpoints import StreamClock
from swarmctl.fleet.vehicle import Vehicle, VehicleConfig
from swarmctl.records import TlogWriter
from swarmctl.wire.endpoint import Endpoint, parse_endpoint
from swarmctl.wire.grid import Cell
from swarmctl.wire.signing import SigningConfig
from swarmctl.wire.tasks import TaskOwner

_POLL_S = 0.02


@dataclass(frozen=True)
class VehicleSpec:
    """One fleet entry of the mission."""

    name: str
    start_cell: Cell
    connect: str | None = None  # own endpoint; None: the mission's network endpoint
    sysid: int | None = None  # bind to this system; None: next free system by id


@dataclass(frozen=True)
class FleetConfig:
    """Discovery timing (wall seconds) and the per-link and per-vehicle settings."""

    discover_timeout_s: float = 10.0
    settle_s: float = 1.2
    #: one stream clock for the whole fleet (False: one task per vehicle)
    shared_stream_clock: bool = True
    link: LinkConfig = field(default_factory=LinkConfig)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)


class _Census:
    """Who is beating on one endpoint: last HEARTBEAT per (sysid, compid)."""

    def __init__(self, own_sysid: int) -> None:
        self.own_sysid = own_sysid
        self.heartbeats: dict[tuple[int, int], mavlink.MAVLink_message] = {}
        self.first_autopilot_s: float | None = None

    def observe(self, msg: mavlink.MAVLink_message) -> None:
        if msg.get_type() != "HEARTBEAT" or msg.get_srcSystem() == self.own_sysid:
            return
        self.heartbeats[(msg.get_srcSystem(), msg.get_srcComponent())] = msg
        if msg.autopilot != MAV_AUTOPILOT_INVALID and self.first_autopilot_s is None:
            self.first_autopilot_s = time.monotonic()

    def autopilots(self) -> dict[int, mavlink.MAVLink_message]:
        """sysid -> heartbeat of its autopilot component (lowest component id)."""
        found: dict[int, mavlink.MAVLink_message] = {}
        for (sysid, _comp), msg in sorted(self.heartbeats.items()):
            if msg.autopilot != MAV_AUTOPILOT_INVALID:
                found.setdefault(sysid, msg)
        return found


@dataclass
class _Group:
    """The fleet entries flying over one endpoint."""

    link: Link
    census: _Census
    specs: list[VehicleSpec] = field(default_factory=list)

    def satisfied(self, settle_s: float) -> bool:
        first = self.census.first_autopilot_s
        if first is None or time.monotonic() - first < settle_s:
            return False
        found = self.census.autopilots()
        wanted = {s.sysid for s in self.specs if s.sysid is not None}
        free = len(self.specs) - len(wanted)
        return wanted <= found.keys() and len(found.keys() - wanted) >= free


class Fleet:
    """The mission's vehicles, by fleet entry name, in fleet order (``async with`` owns them)."""

    def __init__(
        self,
        specs: Sequence[VehicleSpec],
        cell_size_m: float,
        network: str | None = None,
        tlog: TlogWriter | None = None,
        signing: SigningConfig | None = None,
        config: FleetConfig | None = None,
    ) -> None:
        self.specs = list(specs)
        self.cell_size_m = cell_size_m
        self.network = network
        self.tlog = tlog
        self.signing = signing
        self.config = config or FleetConfig()
        self.links: dict[Endpoint, Link] = {}
        self.vehicles: dict[str, Vehicle] = {}
        self._groups: list[_Group] = []
        self.tasks = TaskOwner("fleet")
        self.clock: StreamClock | None = None
        if self.config.shared_stream_clock:
            rate = min(
                self.config.vehicle.setpoint_rate_hz, self.config.vehicle.setpoint_rate_max_hz
            )
            self.clock = StreamClock(rate)

    async def __aenter__(self) -> Fleet:
        try:
            await self.open()
        except BaseException:
            await self.aclose()
            raise
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    async def open(self) -> dict[str, Vehicle]:
        """Open every endpoint, discover and bind the vehicles, start them.

        Raises:
            UserError: bad endpoint, no heartbeat, no autopilot, unsupported autopilot, or a
                fleet that does not match the systems found.
        """
        self._build_groups()
        await self.tasks.open()
        for link in self.links.values():
            await link.open(self.tasks)
        deadline = time.monotonic() + self.config.discover_timeout_s
        while time.monotonic() < deadline and not all(
            g.satisfied(self.config.settle_s) for g in self._groups
        ):
            await asyncio.sleep(_POLL_S)
        for group in self._groups:
            group.link.remove_observer(group.census.observe)
            self._bind(group)
        for vehicle in self.vehicles.values():
            vehicle.start(self.tasks)
        if self.clock is not None:
            self.clock.start("fleet setpoints", self.tasks)
        return self.vehicles

    def check(self) -> None:
        """Raise ``TaskFailed`` once after one of the fleet's tasks crashed (the mission loop
        calls it every tick and aborts, which still lands the fleet)."""
        self.tasks.check()

    async def aclose(self) -> None:
        """Close every vehicle, then every link, then whatever task is left."""
        for vehicle in self.vehicles.values():
            await vehicle.aclose()
        if self.clock is not None:
            await self.clock.aclose()
        for link in self.links.values():
            with contextlib.suppress(Exception):
                await link.aclose()
        await self.tasks.aclose()

    def _build_groups(self) -> None:
        if not self.specs:
            raise UserError("fleet: no vehicles listed")
        groups: dict[Endpoint, _Group] = {}
        for spec in self.specs:
            text = spec.connect or self.network
            if text is None:
                raise UserError(f"fleet entry '{spec.name}': no connect: endpoint and no network:")
            endpoint = parse_endpoint(text)
            key = _key(endpoint)
            if key not in self.links:
                link = Link(endpoint, self.config.link, self.tlog, self.signing)
                census = _Census(self.config.link.source_system)
                link.add_observer(census.observe, {"HEARTBEAT"})
                self.links[key] = link
                groups[key] = _Group(link, census)
            groups[key].specs.append(spec)
        self._groups = list(groups.values())
        for group in self._groups:
            sysids = [s.sysid for s in group.specs if s.sysid is not None]
            if len(sysids) != len(set(sysids)):
                raise UserError(
                    f"fleet: two entries bind the same sysid on {group.link.endpoint.text}: "
                    f"{sysids}"
                )

    def _bind(self, group: _Group) -> None:
        where = group.link.endpoint.text
        timeout = f"{self.config.discover_timeout_s:g} s"
        census = group.census
        if not census.heartbeats:
            refused = group.link.stats.refused_signatures
            why = (
                f" ({refused} packets refused as unsigned or signed with another key: "
                "check signing.key_file)"
                if refused
                else ""
            )
            raise UserError(f"no MAVLink heartbeat on {where} within {timeout}{why}")
        found = census.autopilots()
        if not found:
            seen = ", ".join(
                f"system {s} component {c} (type {m.type})"
                for (s, c), m in sorted(census.heartbeats.items())
            )
            raise UserError(
                f"{where}: heartbeats only from non-autopilot components ({seen}); "
                "no autopilot answered (is this a GCS or companion port?)"
            )
        for sysid, beat in found.items():
            if flavour_for(beat.autopilot) is None:
                supported = ", ".join(f"{f.name} {a}" for a, f in FLAVOURS.items())
                raise UserError(
                    f"{where}: system {sysid} has autopilot type {beat.autopilot}, "
                    f"supported are {supported}"
                )
        wanted = [s.sysid for s in group.specs]
        free = sorted(found.keys() - {s for s in wanted if s is not None})
        missing = [s for s in wanted if s is not None and s not in found]
        if missing or len(found) != len(group.specs):
            expected = ", ".join(str(s) if s is not None else "any" for s in wanted)
            raise UserError(
                f"{where}: the fleet expects {len(group.specs)} vehicle(s) (sysids {expected}) "
                f"but found {len(found)} within {timeout} (sysids {', '.join(map(str, found))})"
            )
        for spec in group.specs:
            sysid = spec.sysid if spec.sysid is not None else free.pop(0)
            vehicle = Vehicle(
                group.link,
                sysid,
                spec.start_cell,
                self.cell_size_m,
                self.config.vehicle,
                spec.name,
                self.clock,
            )
            for (s, _c), beat in sorted(census.heartbeats.items()):
                if s == sysid:
                    vehicle.handle(beat)  # what discovery heard: flavour and link known now
            self.vehicles[spec.name] = vehicle
        self.vehicles = {
            s.name: self.vehicles[s.name] for s in self.specs if s.name in self.vehicles
        }


def _key(endpoint: Endpoint) -> Endpoint:
    """Endpoints that differ only in spelling share a link."""
    return Endpoint(
        endpoint.scheme, "", endpoint.host, endpoint.port, endpoint.device, endpoint.baud
    )
