"""Records of ``swarmctl fly``: events with mission time (docs/records.md), the live view, and
at the end the report (docs/report.md) and the planner's Q-table."""

from __future__ import annotations

import time
from typing import Any, TextIO

from swarmctl.errors import UserError
from swarmctl.flight.uav import Uav, UavState
from swarmctl.liveview import Snapshot, UavRow
from swarmctl.report import UavFigures, build_report, render_markdown, write_report

#: coverage milestones reported as events (percent of the mission map's reachable cells)
COVERAGE_MILESTONES = (25, 50, 75, 100)


class Recording:
    """Mission time, events, the live view, and the report and Q-table at the end.

    State lives in :class:`swarmctl.flight.loop.MissionLoop`, which combines the parts."""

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

    def _set_state(self, u: Uav, state: UavState) -> None:
        if u.state != state:
            self._emit("state", uav=u.id, **{"from": u.state.value, "to": state.value})
            u.state = state

    def _refresh_view(self) -> None:
        engine = self.engine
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
                battery_percent=_battery_figure(u),
                final_cell=u.vehicle.cell,
                bad_perception_packets=u.decoder.stats.bad_total,
                touchdown=_touchdown(u),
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


def _battery_figure(u: Uav) -> float | None:
    """The lowest reading in flight: PX4's simulated battery refills on disarm, so the last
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


def _stdout() -> TextIO:
    import sys

    return sys.stdout
