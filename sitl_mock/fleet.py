"""``MockFleet``: N mock vehicles, their sockets and one physics tick on the running loop.

Simulated time advances with each tick by the wall time since the last one x ``speedup``, but
by at most ``MAX_LATE_TICKS`` tick periods: when the loop stalls (a loaded machine), the
vehicles' clock stops with it, as a SITL autopilot's clock stops with its process (ArduPilot
SITL advances time by fixed physics steps, ``SITL::Aircraft::sync_frame_time``; PX4 in lockstep
by the simulator's steps), instead of jumping past every timeout at once. Each tick
(``tick_hz`` per wall second) steps every vehicle, sends the telemetry due, then runs
``on_tick`` callbacks (perception, faults) with the same simulated time.

The tick runs as a task of the fleet's ``OwnedTasks``: a crash in it is logged and ends the
``async with MockFleet(...)`` block with ``MockCrashed``.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import IO, TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import geo
from sitl_mock.config import MockConfig
from sitl_mock.flavours import FLAVOURS
from sitl_mock.link import UdpPort
from sitl_mock.ports import free_udp_ports
from sitl_mock.tasks import MockCrashed, OwnedTasks
from sitl_mock.vehicle import Vehicle, VehicleEnv
from swarmctl.errors import UserError

if TYPE_CHECKING:
    from sitl_mock.perception import FleetPerception

DEFAULT_BATTERY_CAPACITY_S = 1800.0
#: a tick later than this many periods advances simulated time by only this many (a stall)
MAX_LATE_TICKS = 2.0

__all__ = ["MockCrashed", "MockFleet", "parse_network"]


def parse_network(spec: str, flag: str = "--network") -> tuple[str, int]:
    """``udp:HOST:PORT`` -> (host, port); a UserError naming ``flag`` otherwise."""
    parts = spec.split(":")
    if len(parts) != 3 or parts[0] != "udp" or not parts[1]:
        raise UserError(f"{flag}: expected udp:HOST:PORT, got {spec!r}")
    try:
        port = int(parts[2])
    except ValueError:
        raise UserError(f"{flag}: port must be a number, got {parts[2]!r}") from None
    if not 0 < port < 65536:
        raise UserError(f"{flag}: port must be 1..65535, got {port}")
    return parts[1], port


class MockFleet:
    """The in-process mock (see module doc). Use as ``async with MockFleet(config) as fleet``.

    Attributes:
        vehicles: the ``Vehicle`` objects, in fleet order.
        endpoints: per vehicle, the pymavlink connection string a client listens on
            (``udpin:HOST:PORT``; with ``network`` the same string for all).
        gcs_endpoints: with ``gcs_base_port``, per vehicle the connection string of its second
            link, the port it listens on (``udpout:HOST:PORT``), else empty.
        on_tick: callbacks ``fn(t_sim)`` run after every physics tick.
        world / mission / speedup: what the fleet simulates.
    """

    def __init__(self, config: MockConfig) -> None:
        self.config = config
        self.mission = config.mission
        self.world = getattr(config.mission, "world", None)
        self.speedup = float(config.speedup)
        self.flavour = FLAVOURS[config.autopilot]
        self.on_tick: list[Callable[[float], None]] = []
        self.perception: FleetPerception | None = None
        self.ticks = 0
        self.sent = 0
        self._t_at_tick = 0.0  # simulated time of the last tick
        self._wall_at_tick: float | None = None  # its wall time (None: not started)
        self._max_step_s = MAX_LATE_TICKS * self.speedup / config.tick_hz
        self._ports: list[UdpPort] = []  # every socket, for closing
        self._links: list[list[UdpPort]] = []  # per vehicle, per link (channel)
        self._tasks = OwnedTasks(on_crash=self._on_crash)
        self._log_file: IO[str] | None = None
        self._network = parse_network(config.network) if config.network else None
        self._link_count = 1 if config.gcs_base_port is None else 2
        self.vehicles: list[Vehicle] = self._build_vehicles()
        self._by_sysid = {v.sysid: v for v in self.vehicles}
        self.endpoints: list[str] = []
        self.gcs_endpoints: list[str] = []

    # -- construction ----------------------------------------------------------------------
    def _build_vehicles(self) -> list[Vehicle]:
        m = self.mission
        cfg = self.config
        if m is not None:
            entries = [
                (e.sysid if e.sysid is not None else i + 1, tuple(e.start))
                for i, e in enumerate(m.fleet)
            ]
            o = m.origin
            origin = (o.lat_deg, o.lon_deg, o.alt_m) if o is not None else geo.DEFAULT_ORIGIN
            env_kw = dict(
                cell_size_m=float(m.cell_size_m),
                origin=origin,
                gps_denied=bool(m.gps_denied),
                battery_capacity_s=float(m.battery.capacity_s),
                battery_low_fraction=float(m.battery.low_fraction),
                battery_critical_fraction=float(m.battery.critical_fraction),
                takeoff_alt_m=float(m.flight.altitude_m),
            )
        else:
            entries = [(i + 1, (0, i)) for i in range(cfg.count)]
            env_kw = dict(
                cell_size_m=cfg.cell_size_m,
                origin=geo.DEFAULT_ORIGIN,
                gps_denied=False,
                battery_capacity_s=DEFAULT_BATTERY_CAPACITY_S,
                battery_low_fraction=None,
                battery_critical_fraction=None,
                takeoff_alt_m=None,
            )
        env = VehicleEnv(
            **env_kw,
            ekf_align_s=cfg.ekf_align_s,
            heartbeat_hz=cfg.heartbeat_hz,
            links=self._link_count,
            signing_key=cfg.signing_key,
            clock=self.clock,
            log=self.log,
        )
        vehicles = []
        for i, (sysid, start) in enumerate(entries):
            vehicles.append(Vehicle(sysid, start, self.flavour, env, self._sender(i)))
        return vehicles

    def _sender(self, index: int) -> Callable[[int, bytes], None]:
        def send(channel: int, data: bytes) -> None:
            if self._links:
                self._links[index][channel].send(data)
                self.sent += 1

        return send

    # -- time and log ----------------------------------------------------------------------
    def clock(self) -> float:
        """Simulated seconds since start (0 before); see the module doc for stalls."""
        return self._sim_time(time.monotonic())

    def _sim_time(self, wall: float) -> float:
        if self._wall_at_tick is None:
            return 0.0
        ahead = (wall - self._wall_at_tick) * self.speedup
        return self._t_at_tick + min(max(ahead, 0.0), self._max_step_s)

    def _tick_time(self) -> float:
        """The simulated time of a new tick, which later readings of ``clock`` start from."""
        wall = time.monotonic()
        self._t_at_tick = self._sim_time(wall)
        self._wall_at_tick = wall
        return self._t_at_tick

    @property
    def running(self) -> bool:
        """True while the tick runs (between start and stop, and it has not crashed)."""
        return self._tasks.running

    def log(self, event: str, **fields: object) -> None:
        """One JSON line in the mock's own log (``MockConfig.log_path``), flushed."""
        if self._log_file is None:
            return
        record = {"wall": round(time.time(), 6), "t": round(self.clock(), 4), "event": event}
        record.update(fields)
        self._log_file.write(json.dumps(record, default=str) + "\n")
        self._log_file.flush()

    @property
    def handled(self) -> int:
        """Incoming messages the vehicles acted on."""
        return sum(v.handled for v in self.vehicles)

    @property
    def datagrams_in(self) -> int:
        """UDP datagrams the fleet's sockets received (acted on or not)."""
        return sum(p.datagrams_in for p in self._ports)

    # -- lifecycle -------------------------------------------------------------------------
    async def start(self) -> None:
        """Open the sockets, install perception and faults, start the tick."""
        cfg = self.config
        if cfg.log_path is not None:
            path = Path(cfg.log_path)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._log_file = open(path, "a", encoding="utf-8")  # noqa: SIM115
        try:
            await self._open_ports()
        except OSError as exc:
            self.close()
            raise UserError(f"cannot open UDP sockets: {exc.strerror or exc}") from None
        self._wall_at_tick = time.monotonic()
        if self.mission is not None:
            from sitl_mock import perception

            self.perception = perception.install(self)
        if cfg.faults is not None:
            from sitl_mock import faults

            faults.as_schedule(cfg.faults).attach(self)
        self.log(
            "start",
            vehicles=len(self.vehicles),
            autopilot=self.flavour.name,
            endpoints=self.endpoints,
            gcs_endpoints=self.gcs_endpoints,
            link_modes=[name for name, _ in self.flavour.streams.link_modes[: self._link_count]],
            speedup=self.speedup,
        )
        await self._tasks.open()
        self._tasks.start(self._run(), name="sitl_mock tick")

    async def _open_ports(self) -> None:
        host = self.config.host
        if self._network is not None:
            port = UdpPort(self._network, self._route_network)
            await port.open(self._network[0], vehicles=len(self.vehicles))
            self._ports = [port]
            self._links = [[port] for _ in self.vehicles]
            self.endpoints = [f"udpin:{self._network[0]}:{self._network[1]}"] * len(self.vehicles)
        else:
            n = len(self.vehicles)
            base = self.config.base_port
            targets = free_udp_ports(host, n) if base == 0 else [base + i for i in range(n)]
            for v, target in zip(self.vehicles, targets, strict=True):
                port = UdpPort((host, target), v.link.deliver)
                await port.open(host)
                self._ports.append(port)
                self._links.append([port])
            self.endpoints = [f"udpin:{host}:{t}" for t in targets]
        gcs_base = self.config.gcs_base_port
        if gcs_base is None:
            return
        n = len(self.vehicles)
        listen = free_udp_ports(host, n) if gcs_base == 0 else [gcs_base + i for i in range(n)]
        for v, links, port_no in zip(self.vehicles, self._links, listen, strict=True):
            port = UdpPort(None, lambda frame, msg, v=v: v.link.deliver(frame, msg, 1))
            await port.open(host, port_no)
            self._ports.append(port)
            links.append(port)
        self.gcs_endpoints = [f"udpout:{host}:{p}" for p in listen]

    def _route_network(self, frame: bytes, msg: M.MAVLink_message | None) -> None:
        tsys = getattr(msg, "target_system", 0) if msg is not None else 0
        if tsys == 0:
            for v in self.vehicles:
                v.link.deliver(frame, msg)
        else:
            v = self._by_sysid.get(tsys)
            if v is not None:
                v.link.deliver(frame, msg)

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        period = 1.0 / self.config.tick_hz
        last = 0.0
        deadline = loop.time()
        world = self.world
        while True:
            t = self._tick_time()
            dt = t - last
            last = t
            blocked = world.blocked_at(t) if world is not None else None
            for v in self.vehicles:
                for channel, msg in v.step(t, dt, blocked):
                    v.send(msg, channel)
            for fn in self.on_tick:
                fn(t)
            self.ticks += 1
            deadline += period
            delay = deadline - loop.time()
            if delay < -period:  # fell behind: do not burst to catch up
                deadline = loop.time()
                delay = 0.0
            await asyncio.sleep(max(0.0, delay))

    async def stop(self) -> None:
        """Stop the tick and close the sockets and the log; ``MockCrashed`` if it had crashed."""
        await self._shutdown(None, None, None)

    async def _shutdown(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        try:
            await self._tasks.close(exc_type, exc, tb)
        finally:
            self.log("stop", ticks=self.ticks, sent=self.sent, handled=self.handled)
            self.close()

    def _on_crash(self, task: str, exc: BaseException) -> None:
        self.log("crash", task=task, error=repr(exc))

    def close(self) -> None:
        """Close the sockets and the log; datagrams held by a fault shaper are dropped."""
        for v in self.vehicles:
            v.link.close()
        for p in self._ports:
            p.close()
        self._ports = []
        self._links = []
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None

    async def __aenter__(self) -> MockFleet:
        await self.start()
        return self

    async def __aexit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        await self._shutdown(exc_type, exc, tb)
