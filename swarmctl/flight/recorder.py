"""Records of ``swarmctl fly``: events with mission time (docs/records.md), the live view, and
at the end the report (docs/report.md) and the planner's Q-table."""

from __future__ import annotations

import sys
import time
from typing import TextIO

from swarmctl import events as ev
from swarmctl.errors import UserError
from swarmctl.flight.liveview import Snapshot, UavRow
from swarmctl.flight.report import UavFigures, build_report, render_markdown, write_report
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import Uav, UavState

#: wall seconds a reading of the vehicles' clocks stands for the mission time
MISSION_TIME_REUSE_S = 0.001


class Recorder:
    """Mission time, events, the live view, and the report and Q-table at the end."""

    def __init__(self, state: FlightState) -> None:
        self.state = state
        self._time_read_at = -1.0  # wall monotonic of the last reading of the vehicles' clocks
        self._time = 0.0

    def mission_time(self) -> float:
        """The furthest vehicle clock since its boot at the mission's start (wall time at the
        speedup before any). Read at most once per ``MISSION_TIME_REUSE_S``: a joint step of
        250 UAVs records 500 events in one go, and reading 250 clocks for each made recording
        the step quadratic in the fleet; no clock moves within one such run of the loop."""
        now = time.monotonic()
        if now - self._time_read_at < MISSION_TIME_REUSE_S:
            return self._time
        s = self.state
        times = [
            u.vehicle.time_boot_s - s.boot0[u.id]
            for u in s.uavs.values()
            if u.vehicle.time_boot_s is not None and u.id in s.boot0
        ]
        if times:
            self._time = max(0.0, max(times))
        else:
            self._time = 0.0 if not s.boot0 else (now - s.wall0) * s.speedup
        self._time_read_at = now
        return self._time

    def emit(self, event: ev.Event) -> None:
        s = self.state
        s.history.append(s.events.emit(event.TYPE, self.mission_time(), **event.fields()))

    def set_state(self, u: Uav, state: UavState) -> None:
        if u.state != state:
            self.emit(ev.StateChange(u.id, u.state.value, state.value))
            u.state = state

    def refresh_view(self, force: bool = False) -> None:
        """A new snapshot for the live view when it is due (``force``: build it anyway, the
        last one before the view closes)."""
        s = self.state
        if not force and not s.view.due():
            return
        engine = s.engine
        rows = tuple(
            UavRow(
                u.id,
                u.state.value,
                u.vehicle.mode_name or "-",
                u.vehicle.cell,
                u.vehicle.battery_percent,
                u.link_ok,
                u.target if u.flying else None,
            )
            for u in s.uavs.values()
        )
        explored = int(engine.explored_cells) if engine is not None else 0
        s.view.update(
            Snapshot(
                rows,
                engine.step if engine is not None else 0,
                self.mission_time(),
                explored,
                100.0 * explored / max(1, s.reachable_cells),
                len(s.victims_seen),
                len(s.mission.world.victims),
            )
        )

    def finish(self, code: int) -> None:
        s = self.state
        engine = s.engine
        if engine is not None:
            explored = int(engine.explored_cells)
            percent = 100.0 * explored / max(1, s.reachable_cells)
            self.emit(ev.Coverage(explored, round(percent, 1)))
            self.emit(
                ev.BeliefMap(
                    rows=engine.belief.to_rows(),
                    frontier=engine.frontier_cells().tolist(),
                    victims=[list(c) for c in engine.found_victims],
                )
            )
        self.emit(
            ev.MissionEnd(
                reason=s.end_reason or ("interrupted" if code == 130 else "aborted"),
                victims_found=len(s.victims_seen),
                steps=engine.step if engine is not None else 0,
                mission_time_s=round(self.mission_time(), 3),
            )
        )
        figures = {
            u.id: UavFigures(
                distance_m=u.distance_m,
                battery_percent=_battery_figure(u),
                final_cell=u.vehicle.cell,
                bad_perception_packets=u.decoder.stats.bad_total,
                touchdown=_touchdown(u),
            )
            for u in s.uavs.values()
        }
        report = build_report(s.history, figures, s.reachable_cells)
        write_report(s.records, report)
        self.refresh_view(force=True)
        s.view.close()
        out = s.options.out or stdout()
        out.write("\n" + render_markdown(report))
        out.write(f"\nrecords: {s.records}\n")
        out.flush()
        self._save_qtable()

    def _save_qtable(self) -> None:
        """``planner.qtable_out``: what the planner learnt in this flight, saved as bench does."""
        s = self.state
        path = s.mission.planner.qtable_out
        if path is None or s.engine is None:
            return
        try:
            s.engine.planner.save(path)
        except OSError as exc:
            raise UserError(f"planner.qtable_out: cannot write {path}: {exc.strerror}") from None


def _battery_figure(u: Uav) -> float | None:
    """The lowest reading while armed: PX4's simulated battery refills on disarm, so the last
    reading of a landed UAV says nothing of what the flight used."""
    v = u.vehicle
    return v.battery_min_percent if v.battery_min_percent is not None else v.battery_percent


def _touchdown(u: Uav) -> str:
    """How the UAV was when the controller left it, by the autopilot's word."""
    v = u.vehicle
    if not v.armed:
        told = "landed and disarmed" if u.state == UavState.LANDED or not v.in_air else "disarmed"
    elif v.landed:
        told = "landed, still armed"
    elif u.state == UavState.LANDING:
        told = "landing when the controller left"
    else:
        told = "in the air"
    return told if v.link_ok else f"{told} (last heard; link lost)"


def stdout() -> TextIO:
    """The live view's and the report's stream when ``--out`` is not given (looked up at each
    use: tests swap sys.stdout)."""
    return sys.stdout
