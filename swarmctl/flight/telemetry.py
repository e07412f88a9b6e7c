"""Telemetry the flight refuses: positions off the mission map, and the records of what the
fleet refused (bad telemetry, frames claiming a UAV from another source).

The fleet drops values that cannot be true for any vehicle (``swarmctl.fleet.vehicle``); only
the flight knows the map, so it adds the one check that needs it: a position more than one cell
outside the map (one cell of slack: a UAV on an edge cell may overshoot it a little) is refused
before it becomes the UAV's cell, so it never reaches the planner or the belief."""

from __future__ import annotations

import functools

from swarmctl import events as ev
from swarmctl.flight.recorder import Recorder
from swarmctl.flight.state import FlightState
from swarmctl.flight.uav import Uav
from swarmctl.wire.grid import Cell, ned_to_cell


def off_map(
    ned: tuple[float, float, float], cell_size_m: float, start: Cell, shape: tuple[int, int]
) -> str | None:
    """``"off_map"`` for a local position more than one cell outside a map of ``shape``."""
    row, col = ned_to_cell(ned[0], ned[1], cell_size_m, origin=start)
    return None if -1 <= row <= shape[0] and -1 <= col <= shape[1] else "off_map"


def guard_telemetry(state: FlightState, recorder: Recorder) -> None:
    """Install the map check on every UAV and record what the fleet refuses."""
    shape = state.mission.world.shape
    for u in state.uavs.values():
        v = u.vehicle

        def conflict(source: str, bound: str, u: Uav = u) -> None:
            recorder.emit(ev.SourceConflict(u.id, u.vehicle.sysid, source, bound))
            state.view.note(f"{u.id}: frames claiming system {u.vehicle.sysid} from {source}")

        def bad(message: str, reason: str, count: int, u: Uav = u) -> None:
            recorder.emit(ev.BadTelemetry(u.id, message, reason, count))

        v.position_guard = functools.partial(
            off_map, cell_size_m=v.cell_size_m, start=u.start, shape=shape
        )
        v.on_source_conflict = conflict
        v.on_bad_telemetry = bad
        for source, bound in v.conflicting_sources:  # heard before the flight began
            conflict(source, bound)
