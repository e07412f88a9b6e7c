"""The figures of a drill, taken from its record and the mission's truth, not from the
controller's own account: what the vehicles said (tlog), what the controller sent (its setpoints
in the tlog) and what reading the record back gives.

- victims: cells of ``victim_found`` events, of the victims the fleet can reach from its starts
  (``World.observable_cells``: reachable at t=0 and never burnt or collapsed);
- collisions: a vehicle's own word that it hit a wall (its STATUSTEXT ``crash: wall``), plus
  each time two airborne vehicles' reported positions came within ``NEAR_MISS_M``;
- setpoints into walls or hazards: each new position target the controller sent whose cell was
  blocked in truth (walls, fire, collapse) at the vehicle's time when it was sent;
- events and packets: how many the controller wrote against how many reading the record back
  gives (whole, not skipped);
- UAVs left armed: vehicles whose last autopilot HEARTBEAT in the record says armed.

Frames a drill forged itself (``exclude``) are not the vehicles' word and are left out.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl import events as ev
from swarmctl.debrief.flightlog import Flight, is_autopilot_heartbeat, load_flight
from swarmctl.mission import Mission
from swarmctl.wire.grid import Cell, ned_to_cell

#: two airborne vehicles closer than this (metres, horizontal) count as a collision
NEAR_MISS_M = 0.5
#: below this altitude a vehicle is on the ground (the near-miss check ignores it)
AIRBORNE_M = 0.5
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_POSITION_IGNORED = (
    mavlink.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink.POSITION_TARGET_TYPEMASK_Y_IGNORE
)


@dataclass(frozen=True)
class Figures:
    """One drill's figures (docs/reliability.md explains each)."""

    victims_found: int
    victims_reachable: int
    collisions: int
    bad_setpoints: int
    #: None: not known (the controller crashed before it could tell)
    events_written: int | None
    events_read: int
    packets_written: int | None
    packets_read: int
    left_armed: int
    end_reason: str | None
    #: every event read back (the drills' own checks look at them)
    events: tuple[dict[str, object], ...]


def known(n: int | None) -> str:
    """A count as shown, ``?`` when it is not known."""
    return "?" if n is None else str(n)


def audit(
    folder: Path,
    mission: Mission,
    events_written: int | None,
    packets_written: int | None,
    exclude: Collection[bytes] = (),
) -> Figures:
    """The figures of the flight recorded in ``folder`` (``exclude``: raw frames forged by
    the drill, not the vehicles')."""
    flight = load_flight(folder)
    packets_read = len(flight.packets)
    flight.packets = [p for p in flight.packets if p.raw not in exclude]
    systems = {
        int(e["sysid"]): str(e["uav"])
        for e in flight.events
        if e["type"] == ev.VehicleSeen.TYPE and isinstance(e.get("sysid"), int)
    }
    found = {
        (int(e["cell"][0]), int(e["cell"][1]))
        for e in flight.events
        if e["type"] == ev.VictimFound.TYPE
    }
    observable = mission.world.observable_cells(list(mission.starts.values()), mission.sensor)
    reachable = [v for v in mission.world.victims if observable[v[0], v[1]]]
    end = next((e for e in reversed(flight.events) if e["type"] == ev.MissionEnd.TYPE), None)
    return Figures(
        victims_found=len(found & {(int(r), int(c)) for r, c in reachable}),
        victims_reachable=len(reachable),
        collisions=_collisions(flight, systems, mission),
        bad_setpoints=_bad_setpoints(flight, systems, mission),
        events_written=events_written,
        events_read=len(flight.events),
        packets_written=packets_written,
        packets_read=packets_read,
        left_armed=_left_armed(flight, systems),
        end_reason=str(end["reason"]) if end is not None else None,
        events=tuple(flight.events),
    )


def _grid_ne(mission: Mission, uav: str, n: float, e: float) -> tuple[float, float]:
    """A vehicle's local NED position in metres of the mission grid (its frame is centred on
    its start cell)."""
    start = mission.starts[uav]
    cs = mission.cell_size_m
    return start[0] * cs + n, start[1] * cs + e


def _collisions(flight: Flight, systems: dict[int, str], mission: Mission) -> int:
    walls = 0
    close: set[frozenset[int]] = set()
    episodes = 0
    where: dict[int, tuple[float, float, float]] = {}
    for p in flight.packets:
        if p.sysid not in systems or p.msg is None:
            continue
        kind = p.msg.get_type()
        if kind == "STATUSTEXT" and str(p.msg.text).startswith("crash: wall"):
            walls += 1
        elif kind == "LOCAL_POSITION_NED":
            n, e = _grid_ne(mission, systems[p.sysid], p.msg.x, p.msg.y)
            where[p.sysid] = (n, e, -p.msg.z)
            for other, (on, oe, alt) in where.items():
                if other == p.sysid:
                    continue
                pair = frozenset((p.sysid, other))
                near = (
                    -p.msg.z > AIRBORNE_M
                    and alt > AIRBORNE_M
                    and math.hypot(n - on, e - oe) < NEAR_MISS_M
                )
                if near and pair not in close:
                    episodes += 1
                    close.add(pair)
                elif not near:
                    close.discard(pair)
    return walls + episodes


def _bad_setpoints(flight: Flight, systems: dict[int, str], mission: Mission) -> int:
    """New position targets into cells blocked in truth at the vehicle's time of sending."""
    boot_s: dict[int, float] = {}
    last_target: dict[int, Cell] = {}
    rows, cols = mission.world.shape
    bad = 0
    for p in flight.packets:
        m = p.msg
        if m is None:
            continue
        kind = m.get_type()
        if p.sysid in systems:
            if hasattr(m, "time_boot_ms"):
                boot_s[p.sysid] = m.time_boot_ms / 1000.0
            continue
        if kind != "SET_POSITION_TARGET_LOCAL_NED" or m.target_system not in systems:
            continue
        if m.type_mask & _POSITION_IGNORED:
            continue
        uav = systems[m.target_system]
        cell = ned_to_cell(m.x, m.y, mission.cell_size_m, origin=mission.starts[uav])
        if last_target.get(m.target_system) == cell:
            continue
        last_target[m.target_system] = cell
        inside = 0 <= cell[0] < rows and 0 <= cell[1] < cols
        t = boot_s.get(m.target_system, 0.0)
        if not inside or mission.world.blocked_at(t)[cell]:
            bad += 1
    return bad


def _left_armed(flight: Flight, systems: dict[int, str]) -> int:
    armed: dict[int, bool] = {}
    for p in flight.packets:
        if p.sysid in systems and is_autopilot_heartbeat(p):
            armed[p.sysid] = bool(p.msg.base_mode & _ARMED)
    return sum(armed.values())
