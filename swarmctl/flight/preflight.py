"""Preflight of ``swarmctl fly``: every UAV ready, armed, airborne and in offboard, then the first
scan of each at its start cell starts the planning engine (docs/fly.md, the loop, 1-2)."""

from __future__ import annotations

import asyncio
import functools
from collections.abc import Awaitable, Callable

from swarmctl import events as ev
from swarmctl.fleet.commands import CommandError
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
TAKEOFF_SETTLE_S = 1.0


class Preflight:
    """Ready, arm, take off, offboard, first perception; builds the engine."""

    def __init__(
        self, state: FlightState, recorder: Recorder, reactions: Reactions, steps: JointSteps
    ) -> None:
        self.state = state
        self.recorder = recorder
        self.reactions = reactions
        self.steps = steps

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
        for u in s.uavs.values():
            s.boot0[u.id] = u.vehicle.time_boot_s or 0.0
        observations = await self.steps.fly_to({u.id: u.start for u in s.uavs.values()}, True)
        scans = {uid: obs for uid, obs in observations.items() if obs is not None}
        missing = [uid for uid in observations if uid not in scans]
        if missing:
            raise MissionAborted(f"no perception (OBSTACLE_DISTANCE) from {', '.join(missing)}")
        self.begin_search(self.make_engine(), scans, scans)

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

    def make_engine(self) -> MissionEngine:
        m = self.state.mission
        config = EngineConfig(
            shape=m.world.shape,
            agents=tuple(self.state.uavs),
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

    async def _until_accepted(
        self, u: Uav, command: Callable[[], Awaitable[None]], deadline: float
    ) -> None:
        """Run ``command`` again while the autopilot answers TEMPORARILY_REJECTED (a vehicle
        still settling, a loop that stalled at start-up), until ``deadline``; anything else
        (DENIED, FAILED, no ack) is final."""
        loop = asyncio.get_running_loop()
        while True:
            try:
                await command()
                return
            except CommandError as exc:
                if exc.result != MAV_RESULT_TEMPORARILY_REJECTED or loop.time() >= deadline:
                    raise
                self.recorder.emit(ev.Retry(u.id, exc.call, str(exc)))
                await asyncio.sleep(RETRY_WAIT_S / self.state.speedup)

    async def _prepare(self, u: Uav, cell: Cell | None = None) -> None:
        """Ready, arm, take off, enter offboard holding ``cell`` (default the start cell):
        waits on what the autopilot says."""
        cell = u.start if cell is None else cell
        v, alt = u.vehicle, self.state.mission.flight.altitude_m
        timing = self.state.timing
        try:
            self.recorder.set_state(u, UavState.PREFLIGHT)
            await v.wait_ready(timing.setup_timeout_s)
            deadline = asyncio.get_running_loop().time() + timing.setup_timeout_s

            async def arm_and_take_off() -> None:
                # an armed vehicle left waiting disarms by itself (COM_DISARM_PRESLEEP and
                # the like), and then refuses the takeoff for now: arm it again first
                if not v.armed:
                    await v.arm()
                    self.recorder.set_state(u, UavState.ARMED)
                await v.takeoff(alt)

            await self._until_accepted(u, arm_and_take_off, deadline)
            self.recorder.set_state(u, UavState.TAKEOFF)
            if not await v.wait_altitude(
                alt, TAKEOFF_TOLERANCE_M, timing.takeoff_timeout_s, TAKEOFF_SETTLE_S
            ):
                raise MissionAborted(
                    f"{u.id}: did not settle at {alt:g} m after takeoff "
                    f"(at {v.altitude_m if v.altitude_m is not None else float('nan'):.2f} m)"
                )
            u.target = cell
            v.set_target(cell, alt)
            await v.start_offboard()
        except VehicleTimeoutError as exc:  # its message names the system
            raise MissionAborted(f"{u.id}: {exc}") from exc
        except (CommandError, TimeoutError) as exc:
            raise MissionAborted(f"{u.id} (system {v.sysid}): {exc}") from exc
        self.recorder.emit(ev.TakeOff(u.id, list(cell)))

    # -- what a resumed flight reuses (swarmctl.flight.resume) ----------------------------
    async def prepare_at(self, u: Uav, cell: Cell) -> None:
        """The preflight of a UAV found on the ground at ``cell`` when a flight resumes."""
        await self._prepare(u, cell)
