"""Joint steps of ``swarmctl fly``: decide for every live UAV, fly each to its cell (position with a
tapered feed-forward), wait for arrival and the first scan after it, advance; then home and land."""

from __future__ import annotations

import asyncio
import functools
import math
import time
from collections.abc import Callable, Iterable
from typing import TypeVar

from swarmctl import events as ev
from swarmctl.fleet.commands import CommandError
from swarmctl.flight.homing import HomeFields, home_moves
from swarmctl.flight.reactions import Reactions
from swarmctl.flight.recorder import Recorder
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import DOWN_OR_GOING, FLYING, Uav, UavState
from swarmctl.planning.belief import FREE
from swarmctl.wire.grid import Cell, action_between, cell_to_ned
from swarmctl.wire.sensor import Observation

T = TypeVar("T")

#: joint steps in a row that may try to bring a wholly lost fleet back before it is lost
_REJOIN_ATTEMPTS = 5


async def _let_streams_run() -> None:
    """Give the loop to the setpoint streams and the telemetry between the parts of a joint
    step that stay on it (recording a step of 250 UAVs takes tens of ms)."""
    await asyncio.sleep(0)


async def _off_the_loop(work: Callable[[], T]) -> T:
    """Run the planner's ``work`` in a worker thread while the loop goes on streaming
    setpoints and reading telemetry. Deciding or advancing a step of 250 UAVs takes 30-60 ms
    of Python; on the loop, each held every setpoint stream for longer than its 50 ms period,
    once or twice per step: the p99 setpoint interval of ``benchmarks/bench_fleet.py``
    (docs/fly.md, "Fleet scale"). In a thread the interpreter hands the loop its turn every
    few ms (``sys.getswitchinterval``). Nothing else touches the engine meanwhile: the
    reactions queue their changes for ``apply_pending`` between steps, so the decisions are
    the same. A cancellation waits for the work to end, so the engine is never read (the
    report) while the thread still changes it."""
    job = asyncio.ensure_future(asyncio.to_thread(work))
    try:
        return await asyncio.shield(job)
    except asyncio.CancelledError:
        await asyncio.wait({job})
        raise


class JointSteps:
    """The search in lock-step joint steps, the homecoming and the landing."""

    def __init__(self, state: FlightState, recorder: Recorder, reactions: Reactions) -> None:
        self.state = state
        self.recorder = recorder
        self.reactions = reactions
        self._rejoin_attempts = 0  # joint steps in a row with every UAV lost
        self._home_fields = HomeFields()

    async def search(self) -> None:
        engine = self.state.planning
        while not engine.done or (engine.done_reason == "fleet_lost" and await self._any_rejoins()):
            if engine.live:
                self._rejoin_attempts = 0
            self.reactions.apply_pending()
            reason = self.reactions.limit_reached()
            if reason is None and not engine.live and not engine.lost:
                reason = "fleet_lost"
            if reason is not None:
                self.state.end_reason = reason
                return
            before = engine.decisions_made
            moves = await _off_the_loop(engine.decide)
            for step, uid, frm, to in engine.decisions_since(before):
                self.recorder.emit(
                    ev.Decision(step, uid, list(frm), list(to), action_between(frm, to))
                )
            targets = dict(moves)
            targets.update(self._homing_targets(exclude=set(moves)))
            targets.update(self._rejoin_targets())
            await _let_streams_run()
            observations = await self.fly_to(targets, capture=True)
            self.reactions.apply_pending()
            live = set(engine.live)
            step_obs: dict[str, Observation] = {}
            for uid in moves:
                if uid not in live:
                    continue
                obs = observations.get(uid)
                if obs is None:
                    self.reactions.failsafe(
                        self.state.uavs[uid], "stuck", "no arrival or scan within the step"
                    )
                    self.reactions.lose(self.state.uavs[uid])
                else:
                    step_obs[uid] = obs
            if step_obs or engine.live:
                await _off_the_loop(functools.partial(engine.advance, step_obs))
                self.after_advance(step_obs)
                await _let_streams_run()
            for uid, obs in observations.items():
                u = self.state.uavs[uid]
                if u.state == UavState.LOST and obs is not None and u.link_ok and not u.failed:
                    if any(engine.positions[b] == tuple(obs.cell) for b in engine.live):
                        # the engine gave its cell away while it was lost: it stays out until
                        # the cell is its own again (the next step's scan asks again)
                        continue
                    engine.rejoin(uid, obs)
                    self.recorder.set_state(u, UavState.SEARCHING)
        self.state.end_reason = engine.done_reason

    def after_advance(self, observations: dict[str, Observation]) -> None:
        engine = self.state.planning
        for uid, obs in observations.items():
            scan = obs.scan
            self.recorder.emit(
                ev.Arrived(
                    engine.step,
                    uid,
                    list(obs.cell),
                    list(scan.distances_cm),
                    scan.max_distance_cm,
                )
            )
        for cell, (uid, step) in engine.found_victims.items():
            if cell not in self.state.victims_seen:
                self.state.victims_seen.add(cell)
                self.recorder.emit(ev.VictimFound(uid, list(cell), step))
                self.state.view.note(f"victim found by {uid} at {tuple(cell)} (step {step})")
        explored = int(engine.explored_cells)
        percent = 100.0 * explored / max(1, self.state.reachable_cells)
        while self.state.milestones and percent >= self.state.milestones[0]:
            self.state.milestones.pop(0)
            self.recorder.emit(ev.Coverage(explored, round(percent, 1)))
        self.recorder.refresh_view()

    async def come_home(self) -> None:
        """Every flying UAV returns to its start cell along known-free cells, then lands. Each
        lands as soon as it is home while the others fly on: one at a time, 250 UAVs at a
        hall's start cells took minutes of touchdowns, each waited for before the next."""
        for u in self.state.uavs.values():
            if u.state == UavState.SEARCHING or (u.state == UavState.LOST and u.link_ok):
                self.recorder.set_state(u, UavState.RETURNING)
        touchdowns: list[asyncio.Task[None]] = []
        async with asyncio.TaskGroup() as landings:  # a failed flight cancels the waits

            async def land(uavs: list[Uav]) -> None:
                for u in await self._order_landing(uavs):
                    touchdowns.append(landings.create_task(self.reactions.touch_down(u)))

            stalled = 0
            while True:
                homing = [
                    u
                    for u in self.state.uavs.values()
                    if u.state == UavState.RETURNING and u.link_ok
                ]
                if not homing:
                    break
                await land([u for u in homing if u.vehicle.cell == u.start])
                targets = self._homing_targets(exclude=set())
                moving = {
                    uid: c for uid, c in targets.items() if c != self.state.uavs[uid].vehicle.cell
                }
                if not moving:
                    stalled += 1
                    if stalled > 3:  # no known-free way home: land where it is, never RTL
                        uavs = self.state.uavs.values()
                        stuck = [u for u in uavs if u.state == UavState.RETURNING]
                        for u in stuck:
                            self.reactions.failsafe(
                                u, "no_path_home", f"landing at {u.vehicle.cell}"
                            )
                        await land(stuck)
                    continue
                stalled = 0
                # the way home is planned on the belief: keep it current (a collapse behind the
                # fleet) with each UAV's first scan at each cell, as in the search
                observations = await self.fly_to(targets, capture=True)
                for obs in observations.values():
                    if obs is not None:
                        self.state.planning.belief.integrate(obs)
            await land([u for u in self.state.uavs.values() if u.flying])
            await self.reactions.ticking(asyncio.gather(*touchdowns))

    async def _order_landing(self, uavs: Iterable[Uav]) -> list[Uav]:
        """Tell each UAV not already down or going down to land; the ones told (a refusal is
        a failsafe event, and the touchdown is still waited for)."""
        uavs = [u for u in uavs if u.state not in DOWN_OR_GOING]
        if not uavs:
            return []
        for u in uavs:
            self.recorder.set_state(u, UavState.LANDING)
        results = await self.reactions.ticking(
            asyncio.gather(*(u.vehicle.land() for u in uavs), return_exceptions=True)
        )
        for u, result in zip(uavs, results, strict=True):
            if isinstance(result, BaseException):
                self.reactions.failsafe(u, "land_refused", str(result))
        return uavs

    async def emergency_land(self) -> None:
        """Any end of the mission (after the homecoming too, for what it did not land: failed,
        lost, refused): every armed UAV holds where it is and is told to land,
        again and again until the autopilot confirms LAND or its link is gone (bounded by the
        landing wait); the stream stays fed until then (an unfed offboard stream is a
        failsafe of its own). Those that never confirmed are named in a ``failsafe`` event
        ``land_unconfirmed``; the report's touchdown column says how each was left."""
        flying = [
            u for u in self.state.uavs.values() if u.vehicle.armed and u.state != UavState.LANDED
        ]
        for u in self.state.uavs.values():
            if u not in flying or u.failed:
                u.vehicle.stop_stream()
        for u in flying:
            if u.state in FLYING:
                # landing, no longer flying the mission: the reactions do not take its LAND
                # for an offboard loss and switch it back (they did at 250 UAVs, where the
                # last confirmations come seconds after the first)
                self.recorder.set_state(u, UavState.LANDING)
        confirmed = await self.reactions.ticking(
            asyncio.gather(*(self.land_until_confirmed(u) for u in flying))
        )
        for u, ok in zip(flying, confirmed, strict=True):
            if not ok:
                self.reactions.failsafe(
                    u, "land_unconfirmed", "no LAND confirmed before the controller left"
                )

    async def land_until_confirmed(self, u: Uav) -> bool:
        """LAND (the flavour's land mode) again and again until the autopilot confirms it,
        while the link lasts and at most the landing wait; True when confirmed."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.state.timing.land_timeout_s
        while u.vehicle.link_ok and loop.time() < deadline:
            try:
                await u.vehicle.land()
                return True
            except (CommandError, TimeoutError):
                await asyncio.sleep(self.state.timing.tick_s)
        return False

    async def fly_to(
        self, targets: dict[str, Cell], capture: bool
    ) -> dict[str, Observation | None]:
        """Send each UAV to its target cell; wait for arrival (and the first scan after it).

        Returns the Observation per UAV (None: stuck, lost or failed), empty ones when
        ``capture`` is False.
        """
        alt = self.state.mission.flight.altitude_m
        for uid, cell in targets.items():
            u = self.state.uavs[uid]
            u.target, u.arrived, u.observation, u.capture_after_us = cell, False, None, None
        for uid, cell in targets.items():
            u = self.state.uavs[uid]
            here = u.vehicle.cell or cell
            u.vehicle.set_target(cell, alt)
            target = cell
            if u.vehicle.target_cell != cell:  # refused by the guard: hold where it is
                target = u.vehicle.target_cell or here
            u.target = target
            cs = self.state.mission.cell_size_m
            u.move = (
                cell_to_ned(here, cs, origin=u.start),
                cell_to_ned(target, cs, origin=u.start),
            )
            self.reactions.feed_forward(u)
        waiting = set(targets)
        timing = self.state.timing
        clocks = {uid: _StepClock(self.state.uavs[uid], self.state.speedup) for uid in waiting}
        while waiting:
            self.reactions.tick()
            for uid in list(waiting):
                u, clock = self.state.uavs[uid], clocks[uid]
                if not u.link_ok or u.failed:
                    waiting.discard(uid)
                    continue
                if not u.arrived and self._at(u, u.target):
                    u.arrived = True
                    if capture:
                        u.capture_after_us = int((u.vehicle.time_boot_s or 0.0) * 1e6)
                if u.arrived and (not capture or u.observation is not None):
                    waiting.discard(uid)
                elif clock.past(timing.step_timeout_s + timing.perception_timeout_s):
                    waiting.discard(uid)  # not even a scan where it is: stuck
                elif not u.arrived and clock.past(timing.step_timeout_s):
                    if not capture:
                        waiting.discard(uid)
                    else:
                        # stuck: take what it perceives where it is, the engine counts the
                        # collision
                        u.arrived = True
                        u.capture_after_us = int((u.vehicle.time_boot_s or 0.0) * 1e6)
            if waiting:
                await asyncio.sleep(timing.tick_s)
        return {uid: self.state.uavs[uid].observation for uid in targets}

    def _at(self, u: Uav, cell: Cell | None) -> bool:
        p = u.vehicle.position_ned
        if p is None or cell is None:
            return False
        n, e = cell_to_ned(cell, self.state.mission.cell_size_m, origin=u.start)
        tol = self.state.mission.flight.arrival_tolerance_m
        alt_ok = abs(-p[2] - self.state.mission.flight.altitude_m) <= max(tol, 0.5)
        return math.hypot(p[0] - n, p[1] - e) <= tol and alt_ok

    def _homing_targets(self, exclude: set[str]) -> dict[str, Cell]:
        homing = {
            u.id: u.vehicle.cell
            for u in self.state.uavs.values()
            if u.state == UavState.RETURNING
            and u.link_ok
            and u.vehicle.cell is not None
            and u.id not in exclude
        }
        if not homing:
            return {}
        others = frozenset(
            c
            for u in self.state.uavs.values()
            if u.id not in homing and u.flying
            for c in (u.target, u.vehicle.cell)
            if c is not None
        )
        known_free = self.state.planning.belief.state == FREE
        homes = {uid: self.state.uavs[uid].start for uid in homing}
        return home_moves(known_free, homing, homes, others, self._home_fields)

    async def _any_rejoins(self) -> bool:
        """Every live UAV is lost: wait (bounded) for one to be back in offboard with its link
        before calling the fleet lost. A stall of the controller's own loop loses every link at
        once, and they are back a moment later. At most ``_REJOIN_ATTEMPTS`` joint steps in a
        row may try to rejoin without anyone rejoining."""
        self._rejoin_attempts += 1
        if self._rejoin_attempts > _REJOIN_ATTEMPTS:
            return False

        async def rejoinable() -> bool:
            loop = asyncio.get_running_loop()
            deadline = loop.time() + self.state.timing.rejoin_grace_s
            while loop.time() < deadline:
                if self._rejoin_targets():
                    return True
                await asyncio.sleep(self.state.timing.tick_s)
            return False

        return await self.reactions.ticking(rejoinable())

    def _rejoin_targets(self) -> dict[str, Cell]:
        """A lost UAV whose link is back holds its cell; its scan there lets it rejoin."""
        return {
            u.id: u.vehicle.cell
            for u in self.state.uavs.values()
            if u.state == UavState.LOST
            and u.link_ok
            and not u.failed
            and u.vehicle.cell is not None
            and u.vehicle.flavour is not None
            and u.vehicle.mode_name == u.vehicle.flavour.offboard_mode
        }


#: how many times the vehicle-time limits a joint step may last in wall time at the speedup
#: asked: a vehicle whose clock no longer advances (its telemetry stopped, its link still
#: heard) is stuck all the same
_WALL_BACKSTOP = 5.0


class _StepClock:
    """How long one UAV's part of a joint step has lasted, on the vehicle's own clock.

    A SITL asked to run at a speedup falls behind it on a loaded machine (PX4 SIH asked for 5x
    ran 3.9-5.6x, docs/fly.md, Link loss): a joint step's limits are simulated seconds, so
    they are read on the autopilot's clock (the ``time_boot_ms`` of its telemetry), and
    converted to wall time only where the vehicle gave no clock (none yet, or it went back:
    a reboot).
    The limits are given in wall seconds at the nominal speedup (``LoopTiming``)."""

    def __init__(self, u: Uav, speedup: float) -> None:
        self._vehicle = u.vehicle
        self._speedup = speedup
        self._boot0 = u.vehicle.time_boot_s
        self._wall0 = time.monotonic()

    def past(self, limit_s: float) -> bool:
        """True once ``limit_s`` (wall seconds at the nominal speedup) has passed."""
        wall = time.monotonic() - self._wall0
        if wall > _WALL_BACKSTOP * limit_s:
            return True
        now = self._vehicle.time_boot_s
        if self._boot0 is None or now is None or now < self._boot0:
            return wall > limit_s
        return now - self._boot0 > limit_s * self._speedup
