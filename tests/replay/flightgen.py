"""A synthetic two-UAV flight, recorded the way ``swarmctl fly`` records one.

The tlog holds real pymavlink-packed MAVLink 2 packets written through ``TlogWriter``: a PX4
vehicle (sysid 1) and an ArduPilot vehicle (sysid 2), each with its autopilot (component 1:
HEARTBEAT with modes and arming, LOCAL_POSITION_NED, SYS_STATUS, BATTERY_STATUS, STATUSTEXT) and
its perception companion (component 191: HEARTBEAT, OBSTACLE_DISTANCE from ``sensor.scan``,
LANDING_TARGET), plus the controller (sysid 255: HEARTBEAT, COMMAND_LONG, setpoints). Events
follow docs/records.md, with their wall clock tied to the tlog at speedup 2.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.debrief.summary import frontier_cells
from swarmctl.records import TlogWriter
from swarmctl.wire.grid import Cell, action_between, cell_to_ned
from swarmctl.wire.sensor import SensorModel, observed_cells, scan, visible_free_cells

MAP = (
    "#########",
    "#.......#",
    "#.##.##.#",
    "#.......#",
    "#.#...#.#",
    "#...#...#",
    "#########",
)
CELL_SIZE_M = 2.0
SPEEDUP = 2.0
WALL0 = 1_750_000_000.0
TICK_S = 0.5  # mission seconds between telemetry ticks
STEP_TICKS = 4  # one grid move = 2 s of mission time
ARM_TICK, CLIMB_TICKS = 4, 4
ALT_M = 2.0
SENSOR = SensorModel(range_cells=1.5, cell_size_m=CELL_SIZE_M)
VICTIMS: tuple[Cell, ...] = ((4, 3), (5, 7))
PATHS: dict[str, list[Cell]] = {
    "uav1": [(1, 1), (2, 1), (3, 1), (4, 1), (5, 1), (5, 2), (5, 3)],
    "uav2": [(1, 7), (1, 6), (1, 5), (1, 4), (2, 4), (3, 4), (3, 5), (4, 5), (5, 5), (5, 6)],
}
SYSIDS = {"uav1": 1, "uav2": 2}
AUTOPILOTS = {"uav1": "px4", "uav2": "ardupilot"}
CONTROLLER_SYSID = 255
DRAIN_PCT_PER_S = {"uav1": 1.5, "uav2": 2.5}
LOW_BATTERY_PCT = 50


def px4_mode(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


#: (before arm, takeoff, search, land) custom_mode per flavour
MODES = {
    "px4": (px4_mode(4, 3), px4_mode(4, 2), px4_mode(6), px4_mode(4, 6)),
    "ardupilot": (0, 4, 4, 9),
}


@dataclass
class SyntheticFlight:
    """What was written, for tests to compare against."""

    folder: Path
    tlog: Path
    events: Path
    report: Path
    offsets: list[int] = field(default_factory=list)  # byte offset of every tlog record
    counts: Counter = field(default_factory=Counter)  # message type -> packets written
    vehicle_packets: list[tuple[int, int, str, int]] = field(default_factory=list)
    final_cells: dict[str, Cell] = field(default_factory=dict)
    belief_rows: list[str] = field(default_factory=list)
    event_types: list[str] = field(default_factory=list)


def _blocked() -> np.ndarray:
    return np.array([[ch == "#" for ch in row] for row in MAP])


class _Recorder:
    def __init__(self, flight: SyntheticFlight) -> None:
        self.flight = flight
        self.tlog = TlogWriter(flight.tlog)
        self.links: dict[tuple[int, int], mavlink.MAVLink] = {}
        self.events = open(flight.events, "w", encoding="utf-8")  # noqa: SIM115
        self.n = 0

    def wall(self, t: float) -> float:
        return WALL0 + t / SPEEDUP

    def send(self, sysid: int, compid: int, msg: mavlink.MAVLink_message, t: float) -> None:
        link = self.links.setdefault((sysid, compid), mavlink.MAVLink(None, sysid, compid))
        seq = link.seq
        raw = msg.pack(link)
        self.tlog.flush()  # the offset of this record is the file's size before it
        self.flight.offsets.append(self.tlog.path.stat().st_size)
        self.n += 1
        self.tlog.write(raw, self.wall(t) + self.n * 1e-5)
        self.flight.counts[msg.get_type()] += 1
        if sysid != CONTROLLER_SYSID:
            self.flight.vehicle_packets.append((sysid, compid, msg.get_type(), seq))

    def emit(self, type_: str, t: float, **fields: object) -> None:
        event = {"t": round(t, 6), "wall": round(self.wall(t), 6), "type": type_, **fields}
        self.events.write(json.dumps(event, separators=(",", ":")) + "\n")
        self.flight.event_types.append(type_)

    def close(self) -> None:
        self.tlog.close()
        self.events.close()


def _position(path: list[Cell], tick: int, cs: float) -> tuple[float, float, float]:
    """Local NED of a UAV at ``tick`` (its frame: origin at its start cell)."""
    start = path[0]
    if tick < ARM_TICK:
        return (0.0, 0.0, 0.0)
    if tick < ARM_TICK + CLIMB_TICKS:
        return (0.0, 0.0, -ALT_M * (tick - ARM_TICK) / CLIMB_TICKS)
    k, frac = divmod(tick - ARM_TICK - CLIMB_TICKS, STEP_TICKS)
    if k >= len(path) - 1:
        n, e = cell_to_ned(path[-1], cs, start)
        return (n, e, -ALT_M)
    a = cell_to_ned(path[k], cs, start)
    b = cell_to_ned(path[k + 1], cs, start)
    f = frac / STEP_TICKS
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, -ALT_M)


def build_flight(folder: Path) -> SyntheticFlight:
    """Write the synthetic flight into ``folder`` and say what was written."""
    blocked = _blocked()
    shape = blocked.shape
    free_total = int((~blocked).sum())
    flight = SyntheticFlight(
        folder, folder / "flight.tlog", folder / "events.jsonl", folder / "report.json"
    )
    rec = _Recorder(flight)
    steps = max(len(p) for p in PATHS.values()) - 1
    search_start = ARM_TICK + CLIMB_TICKS
    land_start = search_start + steps * STEP_TICKS
    end_tick = land_start + CLIMB_TICKS + 2
    known = np.full(shape, -1, dtype=np.int8)
    milestones = [25, 50, 75, 100]
    found: set[Cell] = set()
    low_sent: set[str] = set()

    def integrate(cell: Cell) -> None:
        free, blk = observed_cells(cell, scan(blocked, cell, SENSOR), SENSOR, shape)
        known[free[:, 0], free[:, 1]] = 0
        if len(blk):
            known[blk[:, 0], blk[:, 1]] = 1

    def coverage(t: float) -> None:
        pct = 100.0 * int((known == 0).sum()) / free_total
        while milestones and pct >= milestones[0]:
            rec.emit("coverage", t, explored_cells=int((known == 0).sum()), percent=milestones[0])
            milestones.pop(0)

    def cell_at(uav: str, tick: int) -> Cell:
        n, e, _ = _position(PATHS[uav], tick, CELL_SIZE_M)
        start = PATHS[uav][0]
        return (
            start[0] + math.floor(n / CELL_SIZE_M + 0.5),
            start[1] + math.floor(e / CELL_SIZE_M + 0.5),
        )

    rec.emit(
        "mission_start",
        0.0,
        mission="synthetic",
        algorithm="gwo-iql",
        seed=7,
        agents=list(PATHS),
        victims_total=len(VICTIMS),
        rows=shape[0],
        cols=shape[1],
        cell_size_m=CELL_SIZE_M,
        starts={u: list(p[0]) for u, p in PATHS.items()},
        speedup=SPEEDUP,
    )
    for uav in PATHS:
        rec.emit(
            "vehicle",
            0.0,
            uav=uav,
            sysid=SYSIDS[uav],
            autopilot=AUTOPILOTS[uav],
            endpoint="udpin://127.0.0.1:14540",
        )
    for tick in range(end_tick + 1):
        t = tick * TICK_S
        whole_second = tick % 2 == 0
        if whole_second:
            rec.send(
                CONTROLLER_SYSID,
                190,
                mavlink.MAVLink_heartbeat_message(
                    mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3
                ),
                t,
            )
        if tick == ARM_TICK - 1:
            for sysid in SYSIDS.values():
                rec.send(
                    CONTROLLER_SYSID,
                    190,
                    mavlink.MAVLink_command_long_message(
                        sysid, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
                    ),
                    t,
                )
        for uav, sysid in SYSIDS.items():
            path = PATHS[uav]
            flavour = AUTOPILOTS[uav]
            armed = ARM_TICK <= tick < end_tick
            phase = (
                0
                if tick < ARM_TICK
                else 1
                if tick < search_start
                else 2
                if tick < land_start
                else 3
            )
            n, e, d = _position(path, tick, CELL_SIZE_M)
            if tick >= land_start:
                d = -ALT_M * max(0.0, 1 - (tick - land_start) / CLIMB_TICKS)
            battery = round(100 - DRAIN_PCT_PER_S[uav] * max(0.0, t - ARM_TICK * TICK_S))
            if whole_second:
                base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
                    mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0
                )
                autopilot = (
                    mavlink.MAV_AUTOPILOT_PX4
                    if flavour == "px4"
                    else mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA
                )
                rec.send(
                    sysid,
                    1,
                    mavlink.MAVLink_heartbeat_message(
                        mavlink.MAV_TYPE_QUADROTOR,
                        autopilot,
                        base,
                        MODES[flavour][phase],
                        mavlink.MAV_STATE_ACTIVE if armed else mavlink.MAV_STATE_STANDBY,
                        3,
                    ),
                    t,
                )
                rec.send(
                    sysid,
                    191,
                    mavlink.MAVLink_heartbeat_message(
                        mavlink.MAV_TYPE_ONBOARD_CONTROLLER,
                        mavlink.MAV_AUTOPILOT_INVALID,
                        0,
                        0,
                        mavlink.MAV_STATE_ACTIVE,
                        3,
                    ),
                    t,
                )
                rec.send(
                    sysid,
                    1,
                    mavlink.MAVLink_sys_status_message(
                        0, 0, 0, 500, 12000, -1, battery, 0, 0, 0, 0, 0, 0
                    ),
                    t,
                )
                charge = (
                    mavlink.MAV_BATTERY_CHARGE_STATE_LOW
                    if battery < LOW_BATTERY_PCT
                    else mavlink.MAV_BATTERY_CHARGE_STATE_OK
                )
                rec.send(
                    sysid,
                    1,
                    mavlink.MAVLink_battery_status_message(
                        0, 0, 0, 2500, [4000] * 10, 500, -1, -1, battery, 0, charge
                    ),
                    t,
                )
                if charge == mavlink.MAV_BATTERY_CHARGE_STATE_LOW and uav not in low_sent:
                    low_sent.add(uav)
                    rec.emit("battery", t, uav=uav, level="low", percent=battery)
                    rec.emit(
                        "failsafe", t, uav=uav, kind="battery_low", detail=f"battery {battery} %"
                    )
            rec.send(
                sysid,
                1,
                mavlink.MAVLink_local_position_ned_message(int(t * 1000), n, e, d, 0, 0, 0),
                t,
            )
            if tick == ARM_TICK:
                rec.emit("state", t, uav=uav, **{"from": "preflight", "to": "armed"})
            if tick == search_start:
                text = "Takeoff detected" if flavour == "px4" else "Reached takeoff altitude"
                rec.send(
                    sysid,
                    1,
                    mavlink.MAVLink_statustext_message(mavlink.MAV_SEVERITY_INFO, text.encode()),
                    t,
                )
                rec.emit("takeoff", t, uav=uav, cell=list(path[0]))
            cell = cell_at(uav, tick)
            searching = search_start <= tick <= land_start
            arrival = searching and (tick - search_start) % STEP_TICKS == 0
            if arrival:
                step = (tick - search_start) // STEP_TICKS
                integrate(cell)
                for v in VICTIMS:
                    if v in found:
                        continue
                    if any((v == tuple(c)) for c in visible_free_cells(blocked, cell, SENSOR)):
                        found.add(v)
                        vn, ve = cell_to_ned(v, CELL_SIZE_M, path[0])
                        rec.send(
                            sysid,
                            191,
                            mavlink.MAVLink_landing_target_message(
                                int(t * 1e6),
                                VICTIMS.index(v),
                                mavlink.MAV_FRAME_LOCAL_NED,
                                0,
                                0,
                                0,
                                0,
                                0,
                                vn,
                                ve,
                                0.0,
                                (1, 0, 0, 0),
                                mavlink.LANDING_TARGET_TYPE_VISION_OTHER,
                                1,
                            ),
                            t,
                        )
                        rec.emit("victim_found", t, uav=uav, cell=list(v), step=step)
                if step > 0:
                    rec.emit("arrived", t, step=step, uav=uav, cell=list(cell))
                coverage(t)
                if tick < land_start:
                    k = min(step + 1, len(path) - 1)
                    nxt = path[k]
                    here = path[min(step, len(path) - 1)]
                    rec.emit(
                        "decision",
                        t,
                        step=step + 1,
                        uav=uav,
                        **{"from": list(here)},
                        to=list(nxt),
                        action=action_between(here, nxt),
                    )
            if whole_second or arrival:
                s = scan(blocked, cell, SENSOR)
                distances = list(s.distances_cm) + [65535] * (72 - len(s.distances_cm))
                rec.send(
                    sysid,
                    191,
                    mavlink.MAVLink_obstacle_distance_message(
                        int(t * 1e6),
                        0,
                        distances,
                        0,
                        SENSOR.min_distance_cm,
                        s.max_distance_cm,
                        SENSOR.increment_deg,
                        SENSOR.angle_offset_deg,
                        mavlink.MAV_FRAME_LOCAL_NED,
                    ),
                    t,
                )
            if searching and tick < land_start:
                tn, te = cell_to_ned(
                    path[min((tick - search_start) // STEP_TICKS + 1, len(path) - 1)],
                    CELL_SIZE_M,
                    path[0],
                )
                rec.send(
                    CONTROLLER_SYSID,
                    190,
                    mavlink.MAVLink_set_position_target_local_ned_message(
                        int(t * 1000),
                        sysid,
                        1,
                        mavlink.MAV_FRAME_LOCAL_NED,
                        0x0FF8,
                        tn,
                        te,
                        -ALT_M,
                        0,
                        0,
                        0,
                        0,
                        0,
                        0,
                        0,
                        0,
                    ),
                    t,
                )
            if tick == 2 * ARM_TICK + 8 and uav == "uav2":
                rec.emit("setpoint_refused", t, uav=uav, cell=[2, 5], reason="wall")
            if tick == 2 * ARM_TICK + 4 and uav == "uav1":
                rec.emit("link_lost", t, uav=uav)
            if tick == 2 * ARM_TICK + 6 and uav == "uav1":
                rec.emit("link_regained", t, uav=uav)
            if tick == end_tick - 1:
                rec.emit("landed", t, uav=uav, cell=list(path[-1]))
    t_end = end_tick * TICK_S
    flight.belief_rows = ["".join("?.#"[v + 1] for v in row) for row in known]
    frontier = [list(c) for c in frontier_cells(known)]
    rec.emit(
        "belief",
        t_end,
        rows=flight.belief_rows,
        frontier=frontier,
        victims=[list(v) for v in sorted(found)],
    )
    rec.emit(
        "mission_end",
        t_end,
        reason="max_steps",
        victims_found=len(found),
        steps=steps,
        mission_time_s=t_end,
    )
    rec.close()
    flight.final_cells = {u: p[-1] for u, p in PATHS.items()}
    report = {  # the part of docs/report.md's schema 1 that replay reads
        "schema": 1,
        "uavs": [
            {"id": u, "sysid": SYSIDS[u], "final_cell": list(c)}
            for u, c in flight.final_cells.items()
        ],
    }
    flight.report.write_text(json.dumps(report), encoding="utf-8")
    return flight
