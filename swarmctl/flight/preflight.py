"""Preflight of ``swarmctl fly``: every UAV ready, armed, airborne and in offboard, then the first
scan of each at its start cell starts the planning engine (docs/fly.md, the loop, 1-2)."""

from __future__ import annotations

import asyncio
import functools
from collections.abc import Awaitable, Callable

from swarmctl import events as ev
from swarmctl.fleet.commands import MAV_RESULT_ACCEPTED, CommandError
from swarmctl.fleet.vehicle import VehicleTimeoutError
from swarmctl.flight.joint_step import JointSteps
from swarmctl.flight.reactions import Reactions
from swarmctl.flight.recorder import Recorder
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import MissionAborted, Uav, UavState
from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import make_planner
from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import Observation

#: takeoff is done when the altitude has stayed this close to the mission's for this many
#: vehicle seconds (passing through the band on the way to another altitude does not count)
TAKEOFF_TOLERANCE_M = 0.3
#: vehicle seconds between attempts of a command the autopilot refused for now
RETRY_WAIT_S = 1.0
MAV_RESULT_TEMPORARILY_REJECTED = 1
#: refusals of the moment, retried within the readiness wait: no ack (None: lost in a crowded
#: network), ACCEPTED but not shown by the heartbeat in time, TEMPORARILY_REJECTED
TRANSIENT = frozenset({None, MAV_RESULT_ACCEPTED, MAV_RESULT_TEMPORARILY_REJECTED})
#: UAVs between arming and an accepted takeoff (and switching to offboard) at once. An armed
#: UAV that waits disarms by itself (PX4 COM_DISARM_PRESLEEP, ArduPilot DISARM_DELAY: 10 s),
#: so a fleet is armed in waves that each take off at once, not armed all together; 32 keeps
#: a wave's commands and acks (a few per UAV, 1-2 heartbeat periods to confirm) within one
#: tick of the link and of the mock, and 250 UAVs start in 8 waves.
PREFLIGHT_WAVE = 32
TAKEOFF_SETTLE_S = 1.0
#: joint-step waits for the first scans at the start cells before a UAV without one leaves
FIRST_SCAN_ROUNDS = 3


class Preflight:
    """Ready, arm, take off, offboard, first perception; builds the engine."""

    def __init__(
        self, state: FlightState, recorder: Recorder, reactions: Reactions, steps: JointSteps
    ) -> None:
        self.state = state
        self.recorder = recorder
        self.reactions = reactions
        self.steps = steps
        self.waves = asyncio.Semaphore(PREFLIGHT_WAVE)

    async def run(self) -> None:
        """Every UAV in the air at its start cell, offboard, its first scan taken; then the
        engine starts on those scans and the search may begin."""
        s, m = self.state, self.state.mission
        self.recorder.emit(
            ev.MissionStart(
                mission=m.name,
                algorithm=m.planner.algorithm,
                seed=m.planner.seed,
                agents=list(s.uavs),
                victims_total=len(m.world.victims),
                rows=m.world.shape[0],
                cols=m.world.shape[1],
                cell_size_m=m.cell_size_m,
                starts={u.id: list(u.start) for u in s.uavs.values()},
                speedup=s.speedup,
                mission_file=str(s.options.mission_path.resolve()),
            )
        )
        for u in s.uavs.values():
            self.attach(u)
        await self.reactions.ticking(asyncio.gather(*(self._prepare(u) for u in s.uavs.values())))
        ready = self._enough([u for u in s.uavs.values() if not u.failed])
        for u in ready:
            s.boot0[u.id] = u.vehicle.time_boot_s or 0.0
        scans = await self._first_scans(ready)
        for u in ready:
            if u.id not in scans and not u.failed:
                await self._leave(u, "no perception (OBSTACLE_DISTANCE) at the start cell")
        ready = self._enough([u for u in ready if not u.failed])
        scans = {u.id: scans[u.id] for u in ready}
        self.begin_search(self.make_engine(tuple(scans)), scans, scans)

    def begin_search(
        self,
        engine: MissionEngine,
        first: dict[str, Observation],
        fresh: dict[str, Observation],
    ) -> None:
        """The engine starts on every UAV's ``first`` scan; those with a ``fresh`` one (all of
        them in a new flight; a resumed flight's taken-over UAVs) search."""
        self.state.engine = engine
        engine.start(first)
        for u in self.state.uavs.values():
            if u.id in first:  # the engine's UAVs (not those that left in preflight)
                u.vehicle.target_guard = lambda cell, u=u: self.reactions.guard(u, cell)
            if u.id in fresh:
                self.recorder.set_state(u, UavState.SEARCHING)
        self.steps.after_advance(fresh)

    def attach(self, u: Uav) -> None:
        """Record the vehicle and route its callbacks and messages to the reactions (a
        resumed flight attaches its vehicles the same way)."""
        v = u.vehicle
        self.recorder.emit(
            ev.VehicleSeen(
                uav=u.id,
                sysid=v.sysid,
                autopilot=v.flavour.name if v.flavour else None,
                endpoint=v.link.endpoint.text,
            )
        )
        v.on_link_change = lambda ok, u=u: self.reactions.link_change(u, ok)
        v.on_watchdog = lambda u=u: self.reactions.failsafe(
            u, "watchdog", "setpoint stream stopped"
        )
        v.on_refused = lambda cell, reason, u=u: self.recorder.emit(
            ev.SetpointRefused(u.id, list(cell), reason)
        )
        v.on_stream_request = lambda status, u=u: self.recorder.emit(
            ev.StreamRequest(
                uav=u.id,
                message=status.request.name,
                rate_hz=status.request.rate_hz,
                method=status.method,
                result=status.result,
            )
        )
        v.add_listener("OBSTACLE_DISTANCE", functools.partial(self.reactions.perceive, u))
        v.add_listener("LANDING_TARGET", functools.partial(self.reactions.perceive, u))
        v.add_listener("STATUSTEXT", functools.partial(self.reactions.statustext, u))

    async def _first_scans(self, ready: list[Uav]) -> dict[str, Observation]:
        """Each UAV's first scan holding its start cell; asked again, ``FIRST_SCAN_ROUNDS``
        times at most, for those still without one (a loaded loop or network delays a scan
        beyond one step's wait): the whole fleet waits for them, so not for long."""
        scans: dict[str, Observation] = {}
        waiting = ready
        for _ in range(FIRST_SCAN_ROUNDS):
            got = await self.steps.fly_to({u.id: u.start for u in waiting}, True)
            scans.update({uid: obs for uid, obs in got.items() if obs is not None})
            waiting = [u for u in waiting if u.id not in scans and not u.failed]
            if not waiting:
                break
        return scans

    def _enough(self, ready: list[Uav]) -> list[Uav]:
        """The UAVs that made it, if they are at least ``fleet_min`` (default: one)."""
        s = self.state
        needed = s.mission.fleet_min or 1
        if len(ready) < needed:
            left = [u for u in s.uavs.values() if u.failed]
            why = "; ".join(f"{u.id}: {u.failed}" for u in left[:3])
            more = f" and {len(left) - 3} more" if len(left) > 3 else ""
            raise MissionAborted(
                f"only {len(ready)} of {len(s.uavs)} UAVs ready, fleet_min is {needed} "
                f"({why}{more})"
            )
        return ready

    def make_engine(self, agents: tuple[str, ...] | None = None) -> MissionEngine:
        """The engine over the UAVs that made it through preflight (default: the whole fleet),
        in fleet order: with the whole fleet, exactly bench's engine."""
        m = self.state.mission
        agents = tuple(self.state.uavs) if agents is None else agents
        config = EngineConfig(
            shape=m.world.shape,
            agents=agents,
            starts={uid: m.starts[uid] for uid in agents},
            sensor=m.sensor,
            n_victims=len(m.world.victims),
            max_steps=m.limits.max_steps,
            stop_when="victims",
        )
        planner = make_planner(m.planner.algorithm, m.planner.params, m.planner.seed)
        if m.planner.qtable_in is not None:
            planner.load(m.planner.qtable_in)
        return MissionEngine(config, planner)

    async def _until_accepted(
        self, u: Uav, command: Callable[[], Awaitable[None]], deadline: float
    ) -> None:
        """Run ``command`` again while the refusal is one of the moment (``TRANSIENT``: a
        vehicle still settling, a loop that stalled at start-up, an ack lost in a crowded
        network, a link that flapped under load), until ``deadline``; DENIED, FAILED and
        UNSUPPORTED are final."""
        loop = asyncio.get_running_loop()
        while True:
            try:
                await command()
                return
            except CommandError as exc:
                if exc.result not in TRANSIENT or loop.time() >= deadline:
                    raise
                self.recorder.emit(ev.Retry(u.id, exc.call, str(exc)))
                await asyncio.sleep(RETRY_WAIT_S / self.state.speedup)

    async def _prepare(self, u: Uav, cell: Cell | None = None) -> None:
        """Ready, arm, take off, enter offboard holding ``cell`` (default the start cell):
        waits on what the autopilot says. Arming to takeoff-accepted and the offboard switch
        hold one of ``waves``' places; readiness and the climb do not. A UAV that does not make
        it leaves the mission (``_leave``)."""
        cell = u.start if cell is None else cell
        v, alt = u.vehicle, self.state.mission.flight.altitude_m
        waves = self.waves
        timing = self.state.timing
        try:
            self.recorder.set_state(u, UavState.PREFLIGHT)
            await v.wait_ready(timing.setup_timeout_s)
            deadline = asyncio.get_running_loop().time() + timing.setup_timeout_s

            async def arm_and_take_off() -> None:
                # an armed vehicle left waiting disarms by itself (COM_DISARM_PRESLEEP and
                # the like), and then refuses the takeoff for now: arm it again first
                if v.in_air:  # an earlier attempt's takeoff went through, its ack did not
                    return
                if not v.armed:
                    await v.arm()
                    self.recorder.set_state(u, UavState.ARMED)
                await v.takeoff(alt)

            async with waves:
                await self._until_accepted(u, arm_and_take_off, deadline)
            self.recorder.set_state(u, UavState.TAKEOFF)
            if not await v.wait_altitude(
                alt, TAKEOFF_TOLERANCE_M, timing.takeoff_timeout_s, TAKEOFF_SETTLE_S
            ):
                at = v.altitude_m if v.altitude_m is not None else float("nan")
                await self._leave(u, f"did not settle at {alt:g} m after takeoff (at {at:.2f} m)")
                return
            u.target = cell
            v.set_target(cell, alt)
            async with waves:
                await self._until_accepted(u, v.start_offboard, deadline)
        except VehicleTimeoutError as exc:  # its message names the system
            await self._leave(u, str(exc))
            return
        except (CommandError, TimeoutError) as exc:
            await self._leave(u, f"system {v.sysid}: {exc}")
            return
        self.recorder.emit(ev.TakeOff(u.id, list(cell)))

    async def _leave(self, u: Uav, reason: str) -> None:
        """``u`` leaves the mission before the search: a ``failed`` event with the reason
        (the report's ``failed`` column), and, if it is armed, a land command until
        confirmed (bounded), so what did not make it does not stay in the air; the landing at
        the mission's end tries again and reports it if it never confirmed."""
        self.reactions.fail(u, f"preflight: {reason}")
        if u.vehicle.armed:
            await self.steps.land_until_confirmed(u)

    # -- what a resumed flight reuses (swarmctl.flight.resume) ----------------------------
    async def prepare_at(self, u: Uav, cell: Cell) -> None:
        """The preflight of a UAV found on the ground at ``cell`` when a flight resumes."""
        await self._prepare(u, cell)
