"""Fault reactions of ``swarmctl fly`` (docs/fly.md, failsafes): every tick feeds the watchdogs and
checks health, battery and mode; link changes, failures and perception arrive as callbacks; engine
changes wait for the end of the joint step."""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

from swarmctl.fleet.commands import CommandError
from swarmctl.flight.uav import DOWN_OR_GOING, FLYING, Fail, Lose, Uav, UavState
from swarmctl.grid import Cell
from swarmctl.planning.belief import BLOCKED, FREE

MAV_STATE_EMERGENCY = 6
#: a scan stamped this far from the vehicle's clock comes from another clock: take it on receipt
_FOREIGN_CLOCK_US = 60_000_000


class Reactions:
    """What the loop watches every tick and how it reacts to faults.

    State lives in :class:`swarmctl.flight.loop.MissionLoop`, which combines the parts."""

    def _tick(self) -> None:
        """Feed the watchdogs, track distance, detect failures and battery levels; a side task
        that crashed aborts the flight."""
        for u in self.uavs.values():
            v = u.vehicle
            if v.streaming and not u.failed:
                # fed whenever the stream runs, from takeoff to a confirmed LAND: a lapse while
                # waiting for a mode change would trip PX4's 1 s offboard-loss failsafe
                v.feed_watchdog(self.timing.watchdog_s)
            if u.flying and not u.failed:
                self._feed_forward(u)
            if u.state == UavState.PREFLIGHT:
                self._watch_readiness(u)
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
        self.tasks.check()

    def _watch_readiness(self, u: Uav) -> None:
        """Say what a UAV waits for before it can arm, each time that changes."""
        waiting = u.vehicle.waiting_for
        if waiting != u.waiting_for:
            u.waiting_for = waiting
            if waiting is not None:
                self._emit("waiting", uav=u.id, waiting_for=waiting)
                self.view.note(f"{u.id}: waiting for {waiting}")

    def _check_health(self, u: Uav) -> None:
        v = u.vehicle
        if v.system_status == MAV_STATE_EMERGENCY or (u.link_ok and not v.armed):
            reason = u.statustext or ("emergency" if v.armed else "disarmed in the air")
            self._fail(u, reason)
            return
        offboard = v.flavour.offboard_mode if v.flavour else None
        if u.link_ok and u.state in FLYING and v.mode_name != offboard:
            if u.reengage is None or u.reengage.done():
                self._failsafe(u, "offboard_loss", f"autopilot switched to {v.mode_name}")
                u.reengage = self.tasks.spawn(f"{u.id} reengage", self._reengage(u))
        pct = v.battery_percent
        if pct is None:
            return
        battery = self.mission.battery
        if pct <= 100.0 * battery.critical_fraction and u.battery_level != "critical":
            u.battery_level = "critical"
            self._emit("battery", uav=u.id, level="critical", percent=pct)
            self._failsafe(u, "battery_critical", f"{pct:.0f} %: landing now")
            self._leave_search(u, "battery_critical")
            self._set_state(u, UavState.LANDING)
            self.tasks.spawn(f"{u.id} land_after_critical", self._land_after_critical(u))
        elif pct <= 100.0 * battery.low_fraction and u.battery_level is None:
            u.battery_level = "low"
            self._emit("battery", uav=u.id, level="low", percent=pct)
            self._failsafe(u, "battery_low", f"{pct:.0f} %: returning home")
            self._leave_search(u, "battery_low")
            if u.state in (UavState.SEARCHING, UavState.LOST):
                self._set_state(u, UavState.RETURNING)

    async def _reengage(self, u: Uav) -> None:
        """The autopilot left offboard (its offboard-loss failsafe): stream and switch back."""
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.start_offboard()

    async def _land_after_critical(self, u: Uav) -> None:
        with contextlib.suppress(CommandError, TimeoutError):
            await u.vehicle.land()
            await self._touch_down(u)

    async def _touch_down(self, u: Uav) -> None:
        """Wait (bounded) for the autopilot to say landed, then to disarm; record both."""
        v = u.vehicle
        if not await v.wait_landed(self.timing.land_timeout_s):
            return
        disarmed = await v.wait_disarmed(self.timing.land_timeout_s)
        self._set_state(u, UavState.LANDED)
        self._emit("landed", uav=u.id, cell=list(v.cell or u.start), disarmed=disarmed)

    def _leave_search(self, u: Uav, reason: str) -> None:
        if self.engine is not None and u.id in self.engine.live:
            u.pending.append(Fail(reason))

    def _fail(self, u: Uav, reason: str) -> None:
        u.failed = reason
        u.vehicle.stop_stream()
        self._emit("failed", uav=u.id, reason=reason)
        self._set_state(u, UavState.FAILED)
        self.view.note(f"{u.id} failed: {reason}")
        if self.engine is not None:
            u.pending.append(Fail(reason))

    def _lose(self, u: Uav) -> None:
        if self.engine is not None and u.id in self.engine.live:
            self.engine.lose(u.id)
        if u.state not in DOWN_OR_GOING:
            self._set_state(u, UavState.LOST)

    def _apply_pending(self) -> None:
        """Engine changes decided during a step (failures) take effect between steps."""
        for u in self.uavs.values():
            while u.pending:
                change = u.pending.pop(0)
                if isinstance(change, Fail):
                    if u.id in self.engine.live:
                        self.engine.fail(u.id, change.reason)
                else:
                    self._lose(u)

    def _link_change(self, u: Uav, ok: bool) -> None:
        u.link_ok = ok
        self._emit("link_regained" if ok else "link_lost", uav=u.id)
        self.view.note(f"{u.id}: link {'regained' if ok else 'lost'}")
        if not ok and u.state == UavState.SEARCHING:
            u.pending.append(Lose())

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
            if cell == other.target or (
                other.state == UavState.LOST and cell == other.vehicle.cell
            ):
                return "reserved"
        return None

    def _limit_reached(self) -> str | None:
        if self._end_reason is not None:
            return self._end_reason
        max_time = self.mission.limits.max_time_s
        if max_time is not None and self._mission_time() >= max_time:
            return "max_time"
        return None
