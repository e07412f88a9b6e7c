"""Fault reactions of ``swarmctl fly`` (docs/fly.md, failsafes): every tick feeds the watchdogs and
checks health, battery and mode; link changes, failures and perception arrive as callbacks; engine
changes wait for the end of the joint step."""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Awaitable
from typing import TypeVar

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl import events as ev
from swarmctl.fleet.commands import CommandError
from swarmctl.flight.recorder import Recorder
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import DOWN_OR_GOING, FLYING, Fail, Lose, Uav, UavState
from swarmctl.planning.belief import BLOCKED, FREE
from swarmctl.wire.grid import Cell

T = TypeVar("T")

MAV_STATE_EMERGENCY = 6
#: a scan stamped this far from the vehicle's clock comes from another clock: take it on receipt
_FOREIGN_CLOCK_US = 60_000_000


class Reactions:
    """What the loop watches every tick and how it reacts to faults."""

    def __init__(self, state: FlightState, recorder: Recorder) -> None:
        self.state = state
        self.recorder = recorder

    async def ticking(self, aw: Awaitable[T]) -> T:
        """Await ``aw`` while the loop keeps ticking (watchdogs fed, faults watched)."""
        task = asyncio.ensure_future(aw)
        try:
            while True:
                self.tick()
                done, _ = await asyncio.wait({task}, timeout=self.state.timing.tick_s * 4)
                if done:
                    return task.result()
        finally:
            if not task.done():
                task.cancel()
                # owned to the end: awaited, its outcome taken (a cancelled gather's error
                # would otherwise be logged as never retrieved)
                await asyncio.wait({task})
                with contextlib.suppress(asyncio.CancelledError):
                    task.exception()

    def tick(self) -> None:
        """Feed the watchdogs, track distance, detect failures and battery levels; a side task
        that crashed aborts the flight."""
        s = self.state
        for u in s.uavs.values():
            v = u.vehicle
            if v.streaming and not u.failed:
                # fed whenever the stream runs, from takeoff to a confirmed LAND: a lapse while
                # waiting for a mode change would trip PX4's 1 s offboard-loss failsafe
                v.feed_watchdog(s.timing.watchdog_s)
            if u.flying and not u.failed:
                self.feed_forward(u)
            if u.state == UavState.PREFLIGHT:
                self._watch_readiness(u)
            p = v.position_ned
            if p is not None:
                if u.last_ned is not None:
                    u.distance_m += math.dist(p, u.last_ned)
                u.last_ned = p
            if u.flying and not u.failed:
                self._check_health(u)
        self.recorder.refresh_view()
        if s.options.max_wall_s is not None and s.end_reason is None:
            if time.monotonic() - s.wall0 > s.options.max_wall_s:
                s.end_reason = "max_time"
        s.tasks.check()

    def feed_forward(self, u: Uav) -> None:
        """Recompute the tapered feed-forward of the current move from the latest position."""
        p = u.vehicle.position_ned
        if u.move is not None and p is not None:
            u.vehicle.set_feed_forward(self.state.feed_forward.velocity(*u.move, (p[0], p[1])))

    def _watch_readiness(self, u: Uav) -> None:
        """Say what a UAV waits for before it can arm, each time that changes."""
        waiting = u.vehicle.waiting_for
        if waiting != u.waiting_for:
            u.waiting_for = waiting
            if waiting is not None:
                self.recorder.emit(ev.Waiting(u.id, waiting))
                self.state.view.note(f"{u.id}: waiting for {waiting}")

    def _check_health(self, u: Uav) -> None:
        v = u.vehicle
        if v.system_status == MAV_STATE_EMERGENCY or (u.link_ok and not v.armed):
            reason = u.statustext or ("emergency" if v.armed else "disarmed in the air")
            self.fail(u, reason)
            return
        offboard = v.flavour.offboard_mode if v.flavour else None
        if u.link_ok and u.state in FLYING and v.mode_name != offboard:
            if u.reengage is None or u.reengage.done():
                self.failsafe(u, "offboard_loss", f"autopilot switched to {v.mode_name}")
                u.reengage = self.state.tasks.spawn(f"{u.id} reengage", self._reengage(u))
        pct = v.battery_percent
        if pct is None:
            return
        battery = self.state.mission.battery
        if pct <= 100.0 * battery.critical_fraction and u.battery_level != "critical":
            u.battery_level = "critical"
            self.recorder.emit(ev.Battery(u.id, "critical", pct))
            self.failsafe(u, "battery_critical", f"{pct:.0f} %: landing now")
            self._leave_search(u, "battery_critical")
            self.recorder.set_state(u, UavState.LANDING)
            self.state.tasks.spawn(f"{u.id} land_after_critical", self._land_after_critical(u))
        elif pct <= 100.0 * battery.low_fraction and u.battery_level is None:
            u.battery_level = "low"
            self.recorder.emit(ev.Battery(u.id, "low", pct))
            self.failsafe(u, "battery_low", f"{pct:.0f} %: returning home")
            self._leave_search(u, "battery_low")
            if u.state in (UavState.SEARCHING, UavState.LOST):
                self.recorder.set_state(u, UavState.RETURNING)

    async def _reengage(self, u: Uav) -> None:
        """The autopilot left offboard (its offboard-loss failsafe): stream and switch back."""
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.start_offboard()

    async def _land_after_critical(self, u: Uav) -> None:
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.land()
            await self.touch_down(u)

    async def touch_down(self, u: Uav) -> None:
        """Wait (bounded) for the autopilot to say landed, then to disarm; record both."""
        v = u.vehicle
        if not await v.wait_landed(self.state.timing.land_timeout_s):
            return
        disarmed = await v.wait_disarmed(self.state.timing.land_timeout_s)
        self.recorder.set_state(u, UavState.LANDED)
        self.recorder.emit(ev.Landed(u.id, list(v.cell or u.start), disarmed))

    def _leave_search(self, u: Uav, reason: str) -> None:
        engine = self.state.engine
        if engine is not None and u.id in engine.live:
            u.pending.append(Fail(reason))

    def fail(self, u: Uav, reason: str) -> None:
        u.failed = reason
        u.vehicle.stop_stream()
        self.recorder.emit(ev.Failed(u.id, reason))
        self.recorder.set_state(u, UavState.FAILED)
        self.state.view.note(f"{u.id} failed: {reason}")
        if self.state.engine is not None:
            u.pending.append(Fail(reason))

    def lose(self, u: Uav) -> None:
        engine = self.state.engine
        if engine is not None and u.id in engine.live:
            engine.lose(u.id)
        if u.state not in DOWN_OR_GOING:
            self.recorder.set_state(u, UavState.LOST)

    def apply_pending(self) -> None:
        """Engine changes decided during a step (failures) take effect between steps."""
        engine = self.state.planning
        for u in self.state.uavs.values():
            while u.pending:
                change = u.pending.pop(0)
                if isinstance(change, Fail):
                    if u.id in engine.live:
                        engine.fail(u.id, change.reason)
                else:
                    self.lose(u)

    def link_change(self, u: Uav, ok: bool) -> None:
        u.link_ok = ok
        self.recorder.emit(ev.LinkRegained(u.id) if ok else ev.LinkLost(u.id))
        self.state.view.note(f"{u.id}: link {'regained' if ok else 'lost'}")
        if not ok and u.state == UavState.SEARCHING:
            u.pending.append(Lose())

    def failsafe(self, u: Uav, kind: str, detail: str) -> None:
        self.recorder.emit(ev.Failsafe(u.id, kind, detail))
        self.state.view.note(f"{u.id}: failsafe {kind}: {detail}")

    def statustext(self, u: Uav, msg: mavlink.MAVLink_message) -> None:
        if msg.get_srcComponent() == u.vehicle.compid:
            u.statustext = str(msg.text).strip()

    def perceive(self, u: Uav, msg: mavlink.MAVLink_message) -> None:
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

    def guard(self, u: Uav, cell: Cell) -> str | None:
        """Last check before a target is sent: known walls and other UAVs' cells."""
        state = self.state.planning.belief.state[cell]
        if state == BLOCKED:
            return "wall"
        if state != FREE:
            return "unknown"
        for other in self.state.uavs.values():
            if other is u or not other.flying or other.failed:
                continue
            if cell == other.target or (
                other.state == UavState.LOST and cell == other.vehicle.cell
            ):
                return "reserved"
        return None

    def limit_reached(self) -> str | None:
        s = self.state
        if s.end_reason is not None:
            return s.end_reason
        max_time = s.mission.limits.max_time_s
        if max_time is not None and self.recorder.mission_time() >= max_time:
            return "max_time"
        return None
