"""The asyncio mission of ``swarmctl fly``: mission.yaml -> MAVLink setpoints (docs/fly.md).

Lock-step joint steps, like ``bench`` and the paper: every live UAV gets its next cell from
``MissionEngine.decide()``, flies there, and the first scan it publishes after arriving becomes
its Observation for ``engine.advance()``. With no faults and the same seed, fly therefore makes
exactly the decisions of ``simulate.run_mission`` (a test compares them).

One coroutine runs the mission and owns every wait: it polls the fleet at a fixed wall tick and
feeds each vehicle's setpoint watchdog on every iteration, so when it stalls, streaming stops and
the autopilots' own offboard-loss failsafes act. Faults (link loss, failures, battery) are read
from the vehicles' state on every tick and applied to the engine between steps.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Awaitable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO, TypeVar

from swarmctl.errors import UserError
from swarmctl.feedforward import DEFAULT_TAPER_M, FeedForward
from swarmctl.fleet.commands import CommandError
from swarmctl.grid import Cell, action_between, cell_to_ned
from swarmctl.homing import home_moves
from swarmctl.liveview import LiveView, Snapshot, UavRow
from swarmctl.perception import PerceptionDecoder
from swarmctl.planning.belief import BLOCKED, FREE
from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import make_planner
from swarmctl.records import EventLog, TlogWriter
from swarmctl.report import UavFigures, build_report, render_markdown, write_report
from swarmctl.sensor import Observation

T = TypeVar("T")

MAV_STATE_EMERGENCY = 6
#: coverage milestones reported as events (percent of the mission map's reachable cells)
COVERAGE_MILESTONES = (25, 50, 75, 100)
#: simulated seconds per tick of the embedded mock, and its highest wall tick rate
MOCK_TICK_S = 0.05
MOCK_TICK_MAX_HZ = 250.0
#: a scan stamped this far from the vehicle's clock comes from another clock: take it on receipt
_FOREIGN_CLOCK_US = 60_000_000


@dataclass(frozen=True)
class FlyOptions:
    """What the user asked for on the command line."""

    mission_path: Path
    speedup: float | None = None
    default_mock_speedup: float = 10.0
    autopilot: str = "px4"
    logs_dir: Path = Path("logs")
    live: bool = True
    max_wall_s: float | None = None
    connect_timeout_s: float = 10.0
    mock_faults: Path | None = None
    feed_forward_taper_m: float = DEFAULT_TAPER_M
    out: TextIO | None = None
    tty: bool | None = None


@dataclass(frozen=True)
class LoopTiming:
    """Wall-clock pacing of the loop, derived from the mission's flight spec and the speedup.

    Attributes:
        tick_s: one loop iteration (poll the fleet, feed the watchdogs).
        watchdog_s: setpoint stream deadline each feed grants.
        step_timeout_s: longest a joint step may take before a UAV counts as stuck.
        perception_timeout_s: longest wait for the first scan after arrival.
        setpoint_rate_hz: wall rate of the setpoint streams (mission rate x speedup).
        heartbeat_timeout_s: link-loss threshold (3 s of vehicle time).
        setup_timeout_s: longest any preflight stage (ready, arm, takeoff) may take.
    """

    tick_s: float
    watchdog_s: float
    step_timeout_s: float
    perception_timeout_s: float
    setpoint_rate_hz: float
    heartbeat_timeout_s: float
    setup_timeout_s: float

    @classmethod
    def for_mission(cls, mission: Any, speedup: float, setup_timeout_s: float) -> LoopTiming:
        step_sim_s = mission.cell_size_m / mission.flight.speed_mps
        return cls(
            tick_s=0.005,
            watchdog_s=0.5,
            step_timeout_s=max(1.0, 8.0 * step_sim_s / speedup),
            perception_timeout_s=max(0.5, 20.0 / mission.flight.setpoint_rate_hz / speedup),
            setpoint_rate_hz=mission.flight.setpoint_rate_hz * speedup,
            heartbeat_timeout_s=max(0.5, 3.0 / speedup),
            setup_timeout_s=setup_timeout_s,
        )


class MissionAborted(Exception):
    """The mission cannot go on (a vehicle refused preflight); the message says why."""


@dataclass
class Uav:
    """One fleet entry during the flight."""

    id: str
    start: Cell
    vehicle: Any
    decoder: PerceptionDecoder
    state: str = "connecting"
    target: Cell | None = None
    move: tuple[tuple[float, float], tuple[float, float]] | None = None  # local NE start, target
    arrived: bool = False
    capture_after_us: int | None = None
    observation: Observation | None = None
    distance_m: float = 0.0
    last_ned: tuple[float, float, float] | None = None
    battery_level: str | None = None
    link_ok: bool = True
    failed: str | None = None
    statustext: str = ""
    reengage: asyncio.Task[None] | None = None
    pending: list[str] = field(default_factory=list)  # engine changes to apply between steps

    @property
    def flying(self) -> bool:
        return self.state in ("searching", "returning", "lost")


async def fly(options: FlyOptions) -> int:
    """Load the mission, start or connect the fleet, fly, land, report. Returns the exit code."""
    from swarmctl.mission import load_mission

    mission = load_mission(options.mission_path)
    external = mission.network is not None or any(e.connect for e in mission.fleet)
    speedup = options.speedup or (1.0 if external else options.default_mock_speedup)
    signing = _signing(mission)
    records = _records_dir(options.logs_dir, mission.name)
    tlog = TlogWriter(records / "flight.tlog")
    events = EventLog(records / "events.jsonl")
    try:
        if external:
            fleet = _fleet(mission, None, mission.network, speedup, options, tlog, signing)
            return await _fly_fleet(mission, options, speedup, records, events, fleet)
        from sitl_mock import MockConfig, MockFleet

        config = MockConfig(
            count=len(mission.fleet),
            autopilot=options.autopilot,
            mission=mission,
            speedup=speedup,
            base_port=0,
            faults=options.mock_faults,
            signing_key=signing.key if signing is not None else None,
            tick_hz=mock_tick_hz(speedup),
        )
        async with MockFleet(config) as mock:
            endpoints = list(mock.endpoints)
            network = endpoints[0] if len(endpoints) == 1 and len(mission.fleet) > 1 else None
            per_vehicle = None if network else endpoints
            fleet = _fleet(mission, per_vehicle, network, speedup, options, tlog, signing)
            return await _fly_fleet(mission, options, speedup, records, events, fleet)
    finally:
        events.close()
        tlog.close()


def mock_tick_hz(speedup: float) -> float:
    """Wall tick rate of the embedded mock. Setpoints take effect and telemetry leaves once per
    tick; at the mock's 50 Hz default and speedup 10 that is every 0.2 simulated seconds, far
    coarser than an autopilot's loop. Ticks keep it at ``MOCK_TICK_S`` simulated seconds, at most
    ``MOCK_TICK_MAX_HZ`` wall."""
    return min(max(50.0, speedup / MOCK_TICK_S), MOCK_TICK_MAX_HZ)


def _signing(mission: Any) -> Any:
    from swarmctl.fleet import SigningConfig, load_key

    spec = mission.signing
    if spec is None:
        return None
    return SigningConfig(load_key(spec.key_file), require=spec.require)


def _fleet(
    mission: Any,
    endpoints: list[str] | None,
    network: str | None,
    speedup: float,
    options: FlyOptions,
    tlog: TlogWriter,
    signing: Any,
) -> Any:
    """The controller's fleet for the mission (``endpoints``: one per entry, overriding the
    mission's ``connect:``)."""
    from swarmctl.fleet import Fleet, FleetConfig, VehicleConfig, VehicleSpec

    timing = LoopTiming.for_mission(mission, speedup, options.connect_timeout_s)
    specs = [
        VehicleSpec(
            e.id,
            tuple(e.start),
            connect=endpoints[i] if endpoints is not None else e.connect,
            sysid=e.sysid,
        )
        for i, e in enumerate(mission.fleet)
    ]
    config = FleetConfig(
        discover_timeout_s=options.connect_timeout_s,
        vehicle=VehicleConfig(
            heartbeat_timeout_s=timing.heartbeat_timeout_s,
            setpoint_rate_hz=timing.setpoint_rate_hz,
        ),
    )
    return Fleet(specs, mission.cell_size_m, network, tlog, signing, config)


async def _fly_fleet(
    mission: Any,
    options: FlyOptions,
    speedup: float,
    records: Path,
    events: EventLog,
    fleet: Any,
) -> int:
    timing = LoopTiming.for_mission(mission, speedup, options.connect_timeout_s)
    async with fleet:
        loop = MissionLoop(mission, options, speedup, timing, records, events, fleet.vehicles)
        return await loop.run()


def _records_dir(logs_dir: Path, mission_name: str) -> Path:
    stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
    base = logs_dir / f"{mission_name}-{stamp}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = base.with_name(f"{base.name}-{n}")
    path.mkdir(parents=True)
    return path


class MissionLoop:
    """Flies one mission with a connected fleet; ``run()`` returns the exit code."""

    def __init__(
        self,
        mission: Any,
        options: FlyOptions,
        speedup: float,
        timing: LoopTiming,
        records: Path,
        events: EventLog,
        vehicles: dict[str, Any],
    ) -> None:
        self.mission = mission
        self.options = options
        self.speedup = speedup
        self.timing = timing
        self.records = records
        self.events = events
        self.history: list[dict[str, Any]] = []
        shape = mission.world.shape
        self.uavs: dict[str, Uav] = {}
        for entry in mission.fleet:
            vehicle = vehicles[entry.id]
            uav = Uav(entry.id, tuple(entry.start), vehicle, None)  # type: ignore[arg-type]
            uav.decoder = PerceptionDecoder(
                entry.id, uav.start, mission.sensor, shape, on_bad=self._bad_packet
            )
            self.uavs[entry.id] = uav
        self.reachable_cells = int(
            mission.world.observable_cells(list(mission.starts.values()), mission.sensor).sum()
        )
        self.view = LiveView(options.out or _stdout(), tty=(options.tty if options.live else False))
        self.engine: Any = None
        self.feed_forward = FeedForward(mission.flight.speed_mps, options.feed_forward_taper_m)
        self._wall0 = time.monotonic()
        self._boot0: dict[str, float] = {}
        self._milestones: list[int] = list(COVERAGE_MILESTONES)
        self._victims_seen: set[Cell] = set()
        self._end_reason: str | None = None

    # -- the mission -----------------------------------------------------------------------
    async def run(self) -> int:
        """Preflight, search, homecoming and landing; records closed on every path."""
        code = 0
        try:
            await self._preflight()
            await self._search()
            await self._come_home()
        except asyncio.CancelledError:
            self._end_reason = "interrupted"
            code = 130
            with contextlib.suppress(Exception, asyncio.CancelledError):
                await asyncio.shield(self._emergency_land())
            raise
        except MissionAborted as exc:
            self._end_reason = self._end_reason or "aborted"
            self.view.note(f"mission aborted: {exc}")
            with contextlib.suppress(Exception):
                await self._emergency_land()
            code = 1
        finally:
            self._finish(code)
        return code

    async def _preflight(self) -> None:
        self._emit(
            "mission_start",
            mission=self.mission.name,
            algorithm=self.mission.planner.algorithm,
            seed=self.mission.planner.seed,
            agents=list(self.uavs),
            victims_total=len(self.mission.world.victims),
            rows=self.mission.world.shape[0],
            cols=self.mission.world.shape[1],
            cell_size_m=self.mission.cell_size_m,
            starts={u.id: list(u.start) for u in self.uavs.values()},
            speedup=self.speedup,
        )
        for u in self.uavs.values():
            v = u.vehicle
            self._emit(
                "vehicle",
                uav=u.id,
                sysid=v.sysid,
                autopilot=v.flavour.name if v.flavour else None,
                endpoint=v.link.endpoint.text,
            )
            v.on_link_change = lambda ok, u=u: self._link_change(u, ok)
            v.on_watchdog = lambda u=u: self._failsafe(u, "watchdog", "setpoint stream stopped")
            v.on_refused = lambda cell, reason, u=u: self._emit(
                "setpoint_refused", uav=u.id, cell=list(cell), reason=reason
            )
            v.add_listener("OBSTACLE_DISTANCE", lambda m, u=u: self._perceive(u, m))
            v.add_listener("LANDING_TARGET", lambda m, u=u: self._perceive(u, m))
            v.add_listener("STATUSTEXT", lambda m, u=u: self._statustext(u, m))
        await self._fed(asyncio.gather(*(self._prepare(u) for u in self.uavs.values())))
        for u in self.uavs.values():
            self._boot0[u.id] = u.vehicle.time_boot_s or 0.0
        observations = await self._fly_to({u.id: u.start for u in self.uavs.values()}, True)
        missing = [uid for uid, obs in observations.items() if obs is None]
        if missing:
            raise MissionAborted(f"no perception (OBSTACLE_DISTANCE) from {', '.join(missing)}")
        self.engine = self._make_engine()
        self.engine.start(observations)
        for u in self.uavs.values():
            u.vehicle.target_guard = lambda cell, u=u: self._guard(u, cell)
            self._set_state(u, "searching")
        self._after_advance(observations)

    def _make_engine(self) -> MissionEngine:
        m = self.mission
        config = EngineConfig(
            shape=m.world.shape,
            agents=tuple(self.uavs),
            starts=dict(m.starts),
            sensor=m.sensor,
            n_victims=len(m.world.victims),
            max_steps=m.limits.max_steps,
            stop_when="victims",
        )
        planner = make_planner(m.planner.algorithm, m.planner.params, m.planner.seed)
        if m.planner.qtable_in is not None:
            planner.load(m.planner.qtable_in)
        return MissionEngine(config, planner)

    async def _prepare(self, u: Uav) -> None:
        """Ready, arm, take off, enter offboard: waits on what the autopilot says."""
        v, alt = u.vehicle, self.mission.flight.altitude_m
        try:
            self._set_state(u, "preflight")
            await v.wait_ready(self.timing.setup_timeout_s)
            await v.arm()
            self._set_state(u, "armed")
            await v.takeoff(alt)
            self._set_state(u, "takeoff")
            if not await v.wait_altitude(alt, 0.3, self.timing.setup_timeout_s):
                raise MissionAborted(f"{u.id}: did not reach {alt:g} m after takeoff")
            u.target = u.start
            v.set_target(u.start, alt)
            await v.start_offboard()
        except (CommandError, TimeoutError) as exc:
            raise MissionAborted(f"{u.id} (system {v.sysid}): {exc}") from exc
        self._emit("takeoff", uav=u.id, cell=list(u.start))

    async def _search(self) -> None:
        engine = self.engine
        while not engine.done:
            self._apply_pending()
            reason = self._limit_reached()
            if reason is None and not engine.live:
                reason = "fleet_lost"
            if reason is not None:
                self._end_reason = reason
                return
            before = len(engine.trace)
            moves = engine.decide()
            for step, uid, frm, to in engine.trace[before:]:
                self._emit(
                    "decision",
                    step=step,
                    uav=uid,
                    **{"from": list(frm), "to": list(to)},
                    action=action_between(frm, to),
                )
            targets = dict(moves)
            targets.update(self._homing_targets(exclude=set(moves)))
            targets.update(self._rejoin_targets())
            observations = await self._fly_to(targets, capture=True)
            self._apply_pending()
            live = set(engine.live)
            step_obs: dict[str, Observation] = {}
            for uid in moves:
                if uid not in live:
                    continue
                obs = observations.get(uid)
                if obs is None:
                    self._failsafe(self.uavs[uid], "stuck", "no arrival or scan within the step")
                    self._lose(self.uavs[uid])
                else:
                    step_obs[uid] = obs
            if step_obs or engine.live:
                engine.advance(step_obs)
                self._after_advance(step_obs)
            for uid, obs in observations.items():
                u = self.uavs[uid]
                if u.state == "lost" and obs is not None and u.link_ok and not u.failed:
                    engine.rejoin(uid, obs)
                    self._set_state(u, "searching")
        self._end_reason = engine.done_reason

    def _after_advance(self, observations: dict[str, Observation]) -> None:
        engine = self.engine
        for uid, obs in observations.items():
            self._emit("arrived", step=engine.step, uav=uid, cell=list(obs.cell))
        for cell, (uid, step) in engine.found_victims.items():
            if cell not in self._victims_seen:
                self._victims_seen.add(cell)
                self._emit("victim_found", uav=uid, cell=list(cell), step=step)
                self.view.note(f"victim found by {uid} at {tuple(cell)} (step {step})")
        explored = int(engine.explored_cells)
        percent = 100.0 * explored / max(1, self.reachable_cells)
        while self._milestones and percent >= self._milestones[0]:
            self._milestones.pop(0)
            self._emit("coverage", explored_cells=explored, percent=round(percent, 1))
        self._refresh_view()

    async def _come_home(self) -> None:
        """Every flying UAV returns to its start cell along known-free cells, then lands."""
        for u in self.uavs.values():
            if u.state == "searching" or (u.state == "lost" and u.link_ok):
                self._set_state(u, "returning")
        stalled = 0
        while True:
            homing = [u for u in self.uavs.values() if u.state == "returning" and u.link_ok]
            if not homing:
                break
            at_home = [u for u in homing if u.vehicle.cell == u.start]
            for u in at_home:
                await self._land([u])
            targets = self._homing_targets(exclude=set())
            moving = {uid: c for uid, c in targets.items() if c != self.uavs[uid].vehicle.cell}
            if not moving:
                stalled += 1
                if stalled > 3:  # no known-free way home: land where it is, never RTL
                    for u in [u for u in self.uavs.values() if u.state == "returning"]:
                        self._failsafe(u, "no_path_home", f"landing at {u.vehicle.cell}")
                        await self._land([u])
                continue
            stalled = 0
            # the way home is planned on the belief: keep it current (a collapse behind the
            # fleet) with each UAV's first scan at each cell, as in the search
            observations = await self._fly_to(targets, capture=True)
            for obs in observations.values():
                if obs is not None:
                    self.engine.belief.integrate(obs)
        await self._land([u for u in self.uavs.values() if u.flying])

    async def _land(self, uavs: Iterable[Uav]) -> None:
        uavs = [u for u in uavs if u.state not in ("landing", "landed", "failed")]
        if not uavs:
            return
        for u in uavs:
            self._set_state(u, "landing")
        results = await self._fed(
            asyncio.gather(*(u.vehicle.land() for u in uavs), return_exceptions=True)
        )
        for u, result in zip(uavs, results, strict=True):
            if isinstance(result, BaseException):
                self._failsafe(u, "land_refused", str(result))
        landed = await self._fed(
            asyncio.gather(*(u.vehicle.wait_landed(self.timing.setup_timeout_s) for u in uavs))
        )
        for u, ok in zip(uavs, landed, strict=True):
            if ok:
                self._set_state(u, "landed")
                self._emit("landed", uav=u.id, cell=list(u.vehicle.cell or u.start))

    async def _emergency_land(self) -> None:
        """Ctrl-C or abort: stop streaming and tell every UAV in the air to land."""
        flying = [u for u in self.uavs.values() if u.vehicle.in_air and u.state != "landed"]
        for u in self.uavs.values():
            u.vehicle.stop_stream()
        await asyncio.wait_for(
            asyncio.gather(*(u.vehicle.land() for u in flying), return_exceptions=True),
            timeout=3.0,
        )

    # -- one joint step --------------------------------------------------------------------
    async def _fly_to(
        self, targets: dict[str, Cell], capture: bool
    ) -> dict[str, Observation | None]:
        """Send each UAV to its target cell; wait for arrival (and the first scan after it).

        Returns the Observation per UAV (None: stuck, lost or failed), empty ones when
        ``capture`` is False.
        """
        alt = self.mission.flight.altitude_m
        for uid, cell in targets.items():
            u = self.uavs[uid]
            u.target, u.arrived, u.observation, u.capture_after_us = cell, False, None, None
        for uid, cell in targets.items():
            u = self.uavs[uid]
            here = u.vehicle.cell or cell
            u.vehicle.set_target(cell, alt)
            if u.vehicle.target_cell != cell:  # refused by the guard: hold where it is
                u.target = u.vehicle.target_cell or here
            cs = self.mission.cell_size_m
            u.move = (
                cell_to_ned(here, cs, origin=u.start),
                cell_to_ned(u.target, cs, origin=u.start),
            )
            self._feed_forward(u)
        waiting = set(targets)
        deadline = time.monotonic() + self.timing.step_timeout_s
        extended = False
        while waiting:
            self._tick()
            for uid in list(waiting):
                u = self.uavs[uid]
                if not u.link_ok or u.failed:
                    waiting.discard(uid)
                    continue
                if not u.arrived and self._at(u, u.target):
                    u.arrived = True
                    if capture:
                        u.capture_after_us = int((u.vehicle.time_boot_s or 0.0) * 1e6)
                if u.arrived and (not capture or u.observation is not None):
                    waiting.discard(uid)
            if not waiting:
                break
            if time.monotonic() > deadline:
                if extended or not capture:
                    break
                # stuck: take what it perceives where it is, the engine counts the collision
                extended = True
                deadline = time.monotonic() + self.timing.perception_timeout_s
                for uid in waiting:
                    u = self.uavs[uid]
                    if not u.arrived:
                        u.arrived = True
                        u.capture_after_us = int((u.vehicle.time_boot_s or 0.0) * 1e6)
            await asyncio.sleep(self.timing.tick_s)
        return {uid: self.uavs[uid].observation for uid in targets}

    def _at(self, u: Uav, cell: Cell | None) -> bool:
        p = u.vehicle.position_ned
        if p is None or cell is None:
            return False
        n, e = cell_to_ned(cell, self.mission.cell_size_m, origin=u.start)
        tol = self.mission.flight.arrival_tolerance_m
        alt_ok = abs(-p[2] - self.mission.flight.altitude_m) <= max(tol, 0.5)
        return math.hypot(p[0] - n, p[1] - e) <= tol and alt_ok

    def _homing_targets(self, exclude: set[str]) -> dict[str, Cell]:
        homing = {
            u.id: u.vehicle.cell
            for u in self.uavs.values()
            if u.state == "returning"
            and u.link_ok
            and u.vehicle.cell is not None
            and u.id not in exclude
        }
        if not homing:
            return {}
        others = frozenset(
            c
            for u in self.uavs.values()
            if u.id not in homing and u.flying
            for c in (u.target, u.vehicle.cell)
            if c is not None
        )
        known_free = self.engine.belief.state == FREE
        homes = {uid: self.uavs[uid].start for uid in homing}
        return home_moves(known_free, homing, homes, others)

    def _rejoin_targets(self) -> dict[str, Cell]:
        """A lost UAV whose link is back holds its cell; its scan there lets it rejoin."""
        return {
            u.id: u.vehicle.cell
            for u in self.uavs.values()
            if u.state == "lost"
            and u.link_ok
            and not u.failed
            and u.vehicle.cell is not None
            and u.vehicle.mode_name == u.vehicle.flavour.offboard_mode
        }

    # -- every tick ------------------------------------------------------------------------
    def _tick(self) -> None:
        """Feed the watchdogs, track distance, detect failures and battery levels."""
        for u in self.uavs.values():
            v = u.vehicle
            if u.flying and not u.failed:
                v.feed_watchdog(self.timing.watchdog_s)
                self._feed_forward(u)
            p = v.position_ned
            if p is not None:
                if u.last_ned is not None:
                    u.distance_m += math.dist(p, u.last_ned)
                u.last_ned = p
            if u.flying and not u.failed:
                self._check_health(u)
        self._refresh_view()
        if self.options.max_wall_s is not None and self._end_reason is None:
            if time.monotonic() - self._wall0 > self.options.max_wall_s:
                self._end_reason = "max_time"

    def _feed_forward(self, u: Uav) -> None:
        """Recompute the tapered feed-forward of the current move from the latest position."""
        p = u.vehicle.position_ned
        if u.move is not None and p is not None:
            u.vehicle.set_feed_forward(self.feed_forward.velocity(*u.move, (p[0], p[1])))

    def _check_health(self, u: Uav) -> None:
        v = u.vehicle
        if v.system_status == MAV_STATE_EMERGENCY or (u.link_ok and not v.armed):
            reason = u.statustext or ("emergency" if v.armed else "disarmed in the air")
            self._fail(u, reason)
            return
        offboard = v.flavour.offboard_mode if v.flavour else None
        if u.link_ok and u.state in ("searching", "returning", "lost") and v.mode_name != offboard:
            if u.reengage is None or u.reengage.done():
                self._failsafe(u, "offboard_loss", f"autopilot switched to {v.mode_name}")
                u.reengage = asyncio.get_running_loop().create_task(self._reengage(u))
        pct = v.battery_percent
        if pct is None:
            return
        battery = self.mission.battery
        if pct <= 100.0 * battery.critical_fraction and u.battery_level != "critical":
            u.battery_level = "critical"
            self._emit("battery", uav=u.id, level="critical", percent=pct)
            self._failsafe(u, "battery_critical", f"{pct:.0f} %: landing now")
            self._leave_search(u, "battery_critical")
            self._set_state(u, "landing")
            asyncio.get_running_loop().create_task(self._land_after_critical(u))
        elif pct <= 100.0 * battery.low_fraction and u.battery_level is None:
            u.battery_level = "low"
            self._emit("battery", uav=u.id, level="low", percent=pct)
            self._failsafe(u, "battery_low", f"{pct:.0f} %: returning home")
            self._leave_search(u, "battery_low")
            if u.state in ("searching", "lost"):
                self._set_state(u, "returning")

    async def _reengage(self, u: Uav) -> None:
        """The autopilot left offboard (its offboard-loss failsafe): stream and switch back."""
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.start_offboard()

    async def _land_after_critical(self, u: Uav) -> None:
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.land()
            if await u.vehicle.wait_landed(self.timing.setup_timeout_s):
                self._set_state(u, "landed")
                self._emit("landed", uav=u.id, cell=list(u.vehicle.cell or u.start))

    def _leave_search(self, u: Uav, reason: str) -> None:
        if self.engine is not None and u.id in self.engine.live:
            u.pending.append(f"fail:{reason}")

    def _fail(self, u: Uav, reason: str) -> None:
        u.failed = reason
        u.vehicle.stop_stream()
        self._emit("failed", uav=u.id, reason=reason)
        self._set_state(u, "failed")
        self.view.note(f"{u.id} failed: {reason}")
        if self.engine is not None:
            u.pending.append(f"fail:{reason}")

    def _lose(self, u: Uav) -> None:
        if self.engine is not None and u.id in self.engine.live:
            self.engine.lose(u.id)
        if u.state not in ("failed", "landed", "landing"):
            self._set_state(u, "lost")

    def _apply_pending(self) -> None:
        """Engine changes decided during a step (failures) take effect between steps."""
        for u in self.uavs.values():
            while u.pending:
                kind, _, reason = u.pending.pop(0).partition(":")
                if kind == "fail" and u.id in self.engine.live:
                    self.engine.fail(u.id, reason)
                elif kind == "lose":
                    self._lose(u)

    def _link_change(self, u: Uav, ok: bool) -> None:
        u.link_ok = ok
        self._emit("link_regained" if ok else "link_lost", uav=u.id)
        self.view.note(f"{u.id}: link {'regained' if ok else 'lost'}")
        if not ok and u.state == "searching":
            u.pending.append("lose:")

    def _failsafe(self, u: Uav, kind: str, detail: str) -> None:
        self._emit("failsafe", uav=u.id, kind=kind, detail=detail)
        self.view.note(f"{u.id}: failsafe {kind}: {detail}")

    def _statustext(self, u: Uav, msg: Any) -> None:
        if msg.get_srcComponent() == u.vehicle.compid:
            u.statustext = str(msg.text).strip()

    def _perceive(self, u: Uav, msg: Any) -> None:
        cell = u.vehicle.cell
        if cell is None:
            return
        obs = u.decoder.feed(msg, cell)
        if obs is None or u.capture_after_us is None:
            return
        stamp = int(msg.time_usec)
        if stamp < u.capture_after_us and u.capture_after_us - stamp < _FOREIGN_CLOCK_US:
            return  # taken before arrival
        u.observation, u.capture_after_us = obs, None

    def _bad_packet(self, reason: str, detail: str) -> None:
        self.view.note(f"bad perception packet ({reason}): {detail}")

    def _guard(self, u: Uav, cell: Cell) -> str | None:
        """Last check before a target is sent: known walls and other UAVs' cells."""
        state = self.engine.belief.state[cell]
        if state == BLOCKED:
            return "wall"
        if state != FREE:
            return "unknown"
        for other in self.uavs.values():
            if other is u or not other.flying or other.failed:
                continue
            if cell == other.target or (other.state == "lost" and cell == other.vehicle.cell):
                return "reserved"
        return None

    def _limit_reached(self) -> str | None:
        if self._end_reason is not None:
            return self._end_reason
        max_time = self.mission.limits.max_time_s
        if max_time is not None and self._mission_time() >= max_time:
            return "max_time"
        return None

    # -- records and view ------------------------------------------------------------------
    def _mission_time(self) -> float:
        times = [
            u.vehicle.time_boot_s - self._boot0[u.id]
            for u in self.uavs.values()
            if u.vehicle.time_boot_s is not None and u.id in self._boot0
        ]
        if times:
            return max(0.0, max(times))
        return 0.0 if not self._boot0 else (time.monotonic() - self._wall0) * self.speedup

    def _emit(self, type_: str, **fields: Any) -> None:
        self.history.append(self.events.emit(type_, self._mission_time(), **fields))

    def _set_state(self, u: Uav, state: str) -> None:
        if u.state != state:
            self._emit("state", uav=u.id, **{"from": u.state, "to": state})
            u.state = state

    def _refresh_view(self) -> None:
        engine = self.engine
        rows = tuple(
            UavRow(
                u.id,
                u.state,
                u.vehicle.mode_name or "-",
                u.vehicle.cell,
                u.vehicle.battery_percent,
                u.link_ok,
                u.target if u.flying else None,
            )
            for u in self.uavs.values()
        )
        explored = int(engine.explored_cells) if engine is not None else 0
        self.view.update(
            Snapshot(
                rows,
                engine.step if engine is not None else 0,
                self._mission_time(),
                explored,
                100.0 * explored / max(1, self.reachable_cells),
                len(self._victims_seen),
                len(self.mission.world.victims),
            )
        )

    def _finish(self, code: int) -> None:
        engine = self.engine
        if engine is not None:
            explored = int(engine.explored_cells)
            percent = 100.0 * explored / max(1, self.reachable_cells)
            self._emit("coverage", explored_cells=explored, percent=round(percent, 1))
            self._emit(
                "belief",
                rows=engine.belief.to_rows(),
                frontier=engine.frontier_cells().tolist(),
                victims=[list(c) for c in engine.found_victims],
            )
        self._emit(
            "mission_end",
            reason=self._end_reason or ("interrupted" if code == 130 else "aborted"),
            victims_found=len(self._victims_seen),
            steps=engine.step if engine is not None else 0,
            mission_time_s=round(self._mission_time(), 3),
        )
        figures = {
            u.id: UavFigures(
                distance_m=u.distance_m,
                battery_percent=u.vehicle.battery_percent,
                final_cell=u.vehicle.cell,
                bad_perception_packets=u.decoder.stats.bad_total,
            )
            for u in self.uavs.values()
        }
        report = build_report(self.history, figures, self.reachable_cells)
        write_report(self.records, report)
        self.view.close()
        out = self.options.out or _stdout()
        out.write("\n" + render_markdown(report))
        out.write(f"\nrecords: {self.records}\n")
        out.flush()
        self._save_qtable()

    def _save_qtable(self) -> None:
        """``planner.qtable_out``: what the planner learnt in this flight, saved as bench does."""
        path = self.mission.planner.qtable_out
        if path is None or self.engine is None:
            return
        try:
            self.engine.planner.save(path)
        except OSError as exc:
            raise UserError(f"planner.qtable_out: cannot write {path}: {exc.strerror}") from None

    async def _fed(self, aw: Awaitable[T]) -> T:
        """Await ``aw`` while the loop keeps ticking (watchdogs fed, faults watched)."""
        task = asyncio.ensure_future(aw)
        try:
            while True:
                self._tick()
                done, _ = await asyncio.wait({task}, timeout=self.timing.tick_s * 4)
                if done:
                    return task.result()
        finally:
            if not task.done():
                task.cancel()


def _stdout() -> TextIO:
    import sys

    return sys.stdout
