"""The debrief of a recorded flight: timeline, per-UAV figures and mission totals.

Built from a ``flightlog.Flight``. Everything the vehicles did comes from the tlog (positions,
modes, arming, STATUSTEXT, battery, range scans); what the controller decided comes from the
events. With events the debrief is tied to the mission grid (``flightlog.grid_tie``); without,
it still gives per-vehicle trajectories in local metres and a timeline of modes, arming and
STATUSTEXT. Times are mission seconds (``flightlog.fit_clock``). ``debrief.render`` turns a
``Debrief`` into Markdown or JSON.
"""

from __future__ import annotations

from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl import events as schema
from swarmctl.debrief.flightlog import (
    Clock,
    Flight,
    FlightFiles,
    GridTie,
    Packet,
    fit_clock,
    grid_tie,
    is_autopilot_heartbeat,
    is_num,
    vehicle_systems,
)
from swarmctl.planning.frontier_cells import BLOCKED, FREE, UNKNOWN, frontier_mask
from swarmctl.wire.grid import Cell, ned_to_cell
from swarmctl.wire.sensor import Scan, SensorModel, observed_cells

_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
#: a heartbeat silence this long (tlog seconds) is shown as a gap when there are no events
HEARTBEAT_GAP_S = 3.0
_CHARGE_STATES = {
    mavlink.MAV_BATTERY_CHARGE_STATE_LOW: "low",
    mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL: "critical",
    mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY: "emergency",
    mavlink.MAV_BATTERY_CHARGE_STATE_FAILED: "failed",
    mavlink.MAV_BATTERY_CHARGE_STATE_UNHEALTHY: "unhealthy",
}


@dataclass
class Track:
    """A vehicle's LOCAL_POSITION_NED trajectory (its own frame: origin at its start cell)."""

    uav: str
    sysid: int
    t_s: np.ndarray
    ned_m: np.ndarray  # (n, 3) north, east, down

    def grid_rc(self, tie: GridTie) -> np.ndarray:
        """Positions in fractional grid (row, col) units; row = north / cell size + start row."""
        start = tie.starts.get(self.uav, (0, 0))
        return np.column_stack(
            [
                start[0] + self.ned_m[:, 0] / tie.cell_size_m,
                start[1] + self.ned_m[:, 1] / tie.cell_size_m,
            ]
        )


@dataclass(frozen=True)
class TimelineEntry:
    """One line of the debrief's timeline."""

    t_s: float
    kind: str
    text: str
    uav: str | None = None
    cell: Cell | None = None


@dataclass
class UavSummary:
    """Per-UAV figures of the debrief (None where the records do not say)."""

    uav: str
    sysid: int
    autopilot: str | None
    distance_m: float
    flight_time_s: float
    cells_discovered: int | None
    victims_found: int
    battery_start_pct: float | None
    battery_end_pct: float | None
    battery_used_pct: float | None
    final_ned_m: tuple[float, float, float] | None
    final_cell: Cell | None
    report_final_cell: Cell | None


@dataclass
class Exploration:
    """What the fleet came to know of the grid.

    ``first_seen_t``/``first_seen_by`` come from integrating every range scan in the tlog at the
    cell the vehicle was in (``sensor.observed_cells``); the final map is the controller's own
    ``belief`` event when present (authoritative), else the integrated one. ``known``: -1
    unknown, 0 free, 1 blocked.
    """

    known: np.ndarray
    first_seen_t: np.ndarray
    first_seen_by: np.ndarray  # index into Debrief.uavs, -1 never seen
    frontier: list[Cell]
    victims: list[Cell]
    source: str


@dataclass(frozen=True)
class CutOff:
    """Where a record ends that has events but no ``mission_end``: the controller was killed, or
    the machine lost power, mid-mission. Times are mission seconds (None: no such record)."""

    last_event_t_s: float
    last_event_type: str
    last_packet_t_s: float | None
    last_packet_unix_s: float | None

    @property
    def utc(self) -> str | None:
        """The last packet's wall time, ISO 8601 UTC to the millisecond."""
        if self.last_packet_unix_s is None:
            return None
        stamp = datetime.fromtimestamp(self.last_packet_unix_s, UTC)
        return stamp.isoformat(timespec="milliseconds").replace("+00:00", "Z")

    @property
    def text(self) -> str:
        where = f"last event {self.last_event_type} at {self.last_event_t_s:.2f} s"
        if self.last_packet_t_s is not None:
            where += f", last packet at {self.last_packet_t_s:.2f} s ({self.utc})"
        return f"record ends without mission_end (controller killed or power lost?): {where}"


@dataclass(frozen=True)
class Resumption:
    """Where ``fly --resume`` took a cut-off record over: the record's last event before the
    cut, and the mission time and joint step the search went on from."""

    at_t_s: float
    after_t_s: float
    after_event: str
    step: int

    @property
    def text(self) -> str:
        return (
            f"controller cut off after {self.after_event} at {self.after_t_s:.2f} s; "
            f"resumed (fly --resume) at {self.at_t_s:.2f} s from joint step {self.step}"
        )


@dataclass(frozen=True)
class Damage:
    """What reading the records skipped: garbage in the tlog, broken lines in the events."""

    tlog_bytes: int
    tlog_places: int
    event_lines: int


@dataclass
class Debrief:
    """Everything ``replay`` prints, writes and plots."""

    files: FlightFiles
    notes: list[str]
    mission: dict[str, Any] | None
    timeline: list[TimelineEntry]
    uavs: list[UavSummary]
    totals: dict[str, Any]
    tracks: dict[str, Track]
    grid: GridTie | None
    exploration: Exploration | None
    end_t_s: float
    cut_off: CutOff | None = None
    damage: Damage = Damage(0, 0, 0)
    resumes: tuple[Resumption, ...] = ()


def build_debrief(flight: Flight) -> Debrief:
    """Derive the debrief from the records (pure: no I/O)."""
    clock = fit_clock(flight.events, flight.packets)
    systems = vehicle_systems(flight)
    tie = grid_tie(flight.events)
    tracks = _tracks(flight.packets, systems, clock)
    timeline = _tlog_timeline(flight.packets, systems, clock, tlog_only=not flight.events)
    timeline += _event_timeline(flight.events, clock)
    timeline.sort(key=lambda e: e.t_s)
    exploration = _exploration(flight, systems, tracks, tie, clock) if tie else None
    uavs = _uav_summaries(flight, systems, tracks, tie, clock, exploration)
    end_t = max(
        [e.t_s for e in timeline]
        + [float(tr.t_s[-1]) for tr in tracks.values() if len(tr.t_s)]
        + [0.0]
    )
    mission = next((e for e in flight.events if e["type"] == schema.MissionStart.TYPE), None)
    cut = cut_off(flight, clock)
    notes = list(flight.notes)
    resumes = tuple(
        Resumption(
            round(_event_time(e, clock), 3),
            float(e["after_t"]) if is_num(e.get("after_t")) else 0.0,
            str(e.get("after_event")),
            int(e["step"]) if is_num(e.get("step")) else 0,
        )
        for e in flight.events
        if e["type"] == schema.Resumed.TYPE
    )
    notes += [r.text for r in resumes]
    if cut is not None:
        notes.append(cut.text)
        at = max(cut.last_event_t_s, cut.last_packet_t_s or cut.last_event_t_s)
        timeline.append(TimelineEntry(at, "cut_off", "record ends here: no mission end"))
        timeline.sort(key=lambda e: e.t_s)
        end_t = max(end_t, at)
    totals = _totals(flight, uavs, exploration, end_t)
    damage = Damage(
        sum(n for _, n in flight.tlog_skipped),
        len(flight.tlog_skipped),
        len(flight.events_skipped),
    )
    return Debrief(
        flight.files,
        notes,
        mission,
        timeline,
        uavs,
        totals,
        tracks,
        tie,
        exploration,
        end_t,
        cut,
        damage,
        resumes,
    )


def cut_off(flight: Flight, clock: Clock) -> CutOff | None:
    """Where the record stops if it has events but no ``mission_end`` (None otherwise, and for a
    tlog alone, which cannot say whether its mission ended)."""
    if not flight.events or any(e["type"] == schema.MissionEnd.TYPE for e in flight.events):
        return None
    last = flight.events[-1]
    unix = flight.packets[-1].t_unix_s if flight.packets else None
    return CutOff(
        round(_event_time(last, clock), 3),
        str(last["type"]),
        None if unix is None else round(clock.mission_s(unix), 3),
        unix,
    )


def _tracks(packets: list[Packet], systems: dict[int, str], clock: Clock) -> dict[str, Track]:
    rows: dict[int, list[tuple[float, float, float, float]]] = {s: [] for s in systems}
    for p in packets:
        if p.sysid in rows and p.msg is not None and p.msg.get_type() == "LOCAL_POSITION_NED":
            rows[p.sysid].append((clock.mission_s(p.t_unix_s), p.msg.x, p.msg.y, p.msg.z))
    tracks = {}
    for sysid, pts in rows.items():
        arr = np.array(pts, dtype=float).reshape(-1, 4)
        tracks[systems[sysid]] = Track(systems[sysid], sysid, arr[:, 0], arr[:, 1:])
    return tracks


def _autopilot_name(code: int) -> str:
    return {mavlink.MAV_AUTOPILOT_PX4: "px4", mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA: "ardupilot"}.get(
        code,
        mavlink.enums["MAV_AUTOPILOT"][code].name
        if code in mavlink.enums["MAV_AUTOPILOT"]
        else str(code),
    )


def _tlog_timeline(
    packets: list[Packet], systems: dict[int, str], clock: Clock, tlog_only: bool
) -> list[TimelineEntry]:
    """Modes, arming, STATUSTEXT and battery charge states of the vehicles, from the tlog.

    ``tlog_only`` (no events to say better) adds heartbeat gaps and LANDING_TARGET detections.
    """
    out: list[TimelineEntry] = []
    mode: dict[int, str] = {}
    armed: dict[int, bool] = {}
    charge: dict[int, int] = {}
    last_hb: dict[int, float] = {}
    severities = mavlink.enums["MAV_SEVERITY"]
    for p in packets:
        if p.sysid not in systems or p.msg is None:
            continue
        uav, m, t = systems[p.sysid], p.msg, clock.mission_s(p.t_unix_s)
        kind = m.get_type()
        if kind == "HEARTBEAT" and is_autopilot_heartbeat(p):
            if p.sysid not in mode:
                out.append(
                    TimelineEntry(
                        t,
                        "vehicle",
                        f"seen: {_autopilot_name(m.autopilot)} (system {p.sysid})",
                        uav,
                    )
                )
            prev = last_hb.get(p.sysid)
            if tlog_only and prev is not None and p.t_unix_s - prev > HEARTBEAT_GAP_S:
                out.append(
                    TimelineEntry(
                        t, "heartbeat_gap", f"no heartbeat for {p.t_unix_s - prev:.1f} s", uav
                    )
                )
            last_hb[p.sysid] = p.t_unix_s
            name = mavutil.mode_string_v10(m)
            if mode.get(p.sysid) != name:
                mode[p.sysid] = name
                out.append(TimelineEntry(t, "mode", f"mode {name}", uav))
            is_armed = bool(m.base_mode & _ARMED)
            if armed.get(p.sysid, False) != is_armed:
                out.append(
                    TimelineEntry(
                        t,
                        "armed" if is_armed else "disarmed",
                        "armed" if is_armed else "disarmed",
                        uav,
                    )
                )
            armed[p.sysid] = is_armed
        elif kind == "LANDING_TARGET" and tlog_only:
            text = f"victim detected: target {m.target_num} at north {m.x:.1f} m, east {m.y:.1f} m"
            out.append(TimelineEntry(t, "detection", text + " (LANDING_TARGET)", uav))
        elif kind == "STATUSTEXT":
            sev = (
                severities[m.severity].name.removeprefix("MAV_SEVERITY_")
                if m.severity in severities
                else str(m.severity)
            )
            out.append(TimelineEntry(t, "statustext", f"STATUSTEXT {sev}: {m.text}", uav))
        elif kind == "BATTERY_STATUS" and charge.get(p.sysid) != m.charge_state:
            charge[p.sysid] = m.charge_state
            # -1 % is "not known yet" (ArduPilot before its battery monitor starts, whatever
            # charge state it sends with it): no fault to report
            if m.charge_state in _CHARGE_STATES and m.battery_remaining >= 0:
                out.append(
                    TimelineEntry(
                        t,
                        "battery_state",
                        f"battery "
                        f"{_CHARGE_STATES[m.charge_state]} "
                        f"({m.battery_remaining} %, vehicle)",
                        uav,
                    )
                )
    return out


def _cell(v: Any) -> Cell | None:
    if isinstance(v, list | tuple) and len(v) == 2 and all(is_num(x) for x in v):
        return (int(v[0]), int(v[1]))
    return None


def _event_text(e: dict[str, Any]) -> str | None:
    """The timeline line of a controller event, or None for events not shown (decisions...)."""
    kind, cell = e["type"], _cell(e.get("cell"))
    at = f" at {list(cell)}" if cell else ""
    texts = {
        schema.MissionStart.TYPE: f"mission {e.get('mission')} start: {e.get('algorithm')}, seed "
        f"{e.get('seed')}, {len(e.get('agents', []))} UAVs, "
        f"{e.get('victims_total')} victims",
        schema.TakeOff.TYPE: f"takeoff{at}",
        schema.Landed.TYPE: f"landed{at}",
        schema.VictimFound.TYPE: f"victim found{at} (step {e.get('step')})",
        schema.Coverage.TYPE: f"coverage {e.get('percent')} % ({e.get('explored_cells')} cells)",
        schema.LinkLost.TYPE: "link lost",
        schema.LinkRegained.TYPE: "link regained",
        schema.Failsafe.TYPE: f"failsafe {e.get('kind')}: {e.get('detail', '')}".rstrip(": "),
        schema.Battery.TYPE: f"battery {e.get('level')} ({e.get('percent')} %)",
        schema.SetpointRefused.TYPE: f"setpoint refused{at}: {e.get('reason')}",
        schema.COLLISION: f"collision ({e.get('kind')}){at}",
        schema.Failed.TYPE: f"failed: {e.get('reason')}",
        schema.Resumed.TYPE: f"resumed after the controller was cut off at {e.get('after_t')} s "
        f"({e.get('after_event')}): step {e.get('step')}, airborne {e.get('airborne')}, "
        f"landed {e.get('landed')}",
        schema.MissionEnd.TYPE: f"mission end: {e.get('reason')}, "
        f"{e.get('victims_found')} victims, {e.get('steps')} steps, {e.get('mission_time_s')} s",
    }
    return texts.get(kind)


def _event_timeline(events: list[dict[str, Any]], clock: Clock) -> list[TimelineEntry]:
    """Controller events on the timeline; those stamped before the mission clock ran (t = 0,
    preflight) are placed by their wall time, so they sort among the tlog's preflight packets."""
    out = []
    for e in events:
        text = _event_text(e)
        if text is not None and is_num(e.get("t")):
            uav = e.get("uav")
            out.append(
                TimelineEntry(
                    _event_time(e, clock),
                    e["type"],
                    text,
                    str(uav) if uav is not None else None,
                    _cell(e.get("cell")),
                )
            )
    return out


def _event_time(e: dict[str, Any], clock: Clock) -> float:
    """An event's mission time; one stamped before the clock ran (t = 0) is placed by its wall
    time, so it sorts among the tlog's preflight packets."""
    t = float(e["t"]) if is_num(e.get("t")) else 0.0
    if t == 0.0 and is_num(e.get("wall")):
        t = min(0.0, clock.mission_s(float(e["wall"])))
    return t


def _scan_of(msg: Any) -> tuple[Scan, SensorModel] | None:
    """An OBSTACLE_DISTANCE as a Scan plus the sensor model it implies (cell size filled later)."""
    inc = msg.increment_f if msg.increment_f > 0 else float(msg.increment)
    if inc <= 0:
        return None
    sectors = round(360.0 / inc)
    if not 1 <= sectors <= len(msg.distances):
        return None
    return (
        Scan(tuple(int(d) for d in msg.distances[:sectors]), int(msg.max_distance)),
        SensorModel(
            sectors=sectors,
            angle_offset_deg=float(msg.angle_offset),
            min_distance_cm=int(msg.min_distance),
        ),
    )


def _exploration(
    flight: Flight, systems: dict[int, str], tracks: dict[str, Track], tie: GridTie, clock: Clock
) -> Exploration:
    """Integrate every range scan at the cell its vehicle was in, in time order."""
    shape = (tie.rows, tie.cols)
    order = {uav: i for i, uav in enumerate(systems.values())}
    known = np.full(shape, -1, dtype=np.int8)
    first_t = np.full(shape, np.nan)
    first_by = np.full(shape, -1, dtype=np.int32)
    last_pos: dict[int, tuple[float, float]] = {}
    integrated: set[tuple[Cell, Scan, SensorModel]] = set()
    cm_per_cell = tie.cell_size_m * 100.0
    for p in flight.packets:
        if p.sysid not in systems or p.msg is None:
            continue
        kind = p.msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            last_pos[p.sysid] = (p.msg.x, p.msg.y)
        elif kind == "OBSTACLE_DISTANCE" and p.sysid in last_pos:
            parsed = _scan_of(p.msg)
            if parsed is None or parsed[0].max_distance_cm <= 0:
                continue
            scan, model = parsed
            model = SensorModel(
                scan.max_distance_cm / cm_per_cell,
                tie.cell_size_m,
                model.sectors,
                model.angle_offset_deg,
                model.min_distance_cm,
            )
            uav = systems[p.sysid]
            cell = ned_to_cell(*last_pos[p.sysid], tie.cell_size_m, tie.starts.get(uav, (0, 0)))
            if not (0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]):
                continue
            if (cell, scan, model) in integrated:  # a repeat can reveal nothing new
                continue
            integrated.add((cell, scan, model))
            free, blocked = observed_cells(cell, scan, model, shape)
            t = clock.mission_s(p.t_unix_s)
            for cells, value in ((free, 0), (blocked, 1)):
                if len(cells) == 0:
                    continue
                r, c = cells[:, 0], cells[:, 1]
                new = known[r, c] == -1
                first_t[r[new], c[new]] = t
                first_by[r[new], c[new]] = order[uav]
                known[r, c] = np.where(known[r, c] == -1, value, known[r, c])
    victims = [
        c
        for e in flight.events
        if e["type"] == schema.VictimFound.TYPE
        if (c := _cell(e.get("cell"))) is not None
    ]
    belief = next((e for e in reversed(flight.events) if e["type"] == schema.BeliefMap.TYPE), None)
    if belief is not None and _belief_shape_ok(belief, shape):
        final = np.array(
            [[{"?": -1, ".": 0, "#": 1}.get(ch, -1) for ch in row] for row in belief["rows"]],
            dtype=np.int8,
        )
        frontier = [c for v in belief.get("frontier", []) if (c := _cell(v)) is not None]
        victims = sorted(
            {*victims, *(c for v in belief.get("victims", []) if (c := _cell(v)) is not None)}
        )
        return Exploration(final, first_t, first_by, frontier, victims, "belief event")
    return Exploration(
        known,
        first_t,
        first_by,
        frontier_cells(known),
        sorted(set(victims)),
        "range scans in the tlog",
    )


def _belief_shape_ok(belief: dict[str, Any], shape: tuple[int, int]) -> bool:
    rows = belief.get("rows")
    return (
        isinstance(rows, list)
        and len(rows) == shape[0]
        and all(isinstance(r, str) and len(r) == shape[1] for r in rows)
    )


def frontier_cells(known: np.ndarray) -> list[Cell]:
    """The planner's frontier (Eq. 23, ``planning.frontier``) of a -1/0/1 known map."""
    state = np.select([known == 0, known == 1], [FREE, BLOCKED], UNKNOWN)
    return [(int(r), int(c)) for r, c in np.argwhere(frontier_mask(state))]


def _battery(packets: list[Packet], sysid: int) -> tuple[float | None, float | None]:
    """First and last battery percentage a vehicle reported (BATTERY_STATUS, else SYS_STATUS)."""
    for kind in ("BATTERY_STATUS", "SYS_STATUS"):
        vals = [
            p.msg.battery_remaining
            for p in packets
            if p.sysid == sysid
            and p.msg is not None
            and p.msg.get_type() == kind
            and p.msg.battery_remaining >= 0
        ]
        if vals:
            return float(vals[0]), float(vals[-1])
    return None, None


def _armed_time(packets: list[Packet], sysid: int, clock: Clock) -> float:
    """Mission seconds the vehicle's autopilot heartbeat showed it armed."""
    total, since = 0.0, None
    last_t = None
    for p in packets:
        if p.sysid != sysid or not is_autopilot_heartbeat(p):
            continue
        t = clock.mission_s(p.t_unix_s)
        last_t = t
        if p.msg.base_mode & _ARMED:
            since = t if since is None else since
        elif since is not None:
            total += t - since
            since = None
    if since is not None and last_t is not None:
        total += last_t - since
    return total


def _report_final_cells(report: dict[str, Any] | None) -> dict[str, Cell]:
    """Per-UAV final cells from report.json (docs/report.md: ``uavs[].id``, ``final_cell``)."""
    uavs = report.get("uavs") if report else None
    if not isinstance(uavs, list):
        return {}
    return {
        str(u["id"]): cell
        for u in uavs
        if isinstance(u, dict) and "id" in u and (cell := _cell(u.get("final_cell"))) is not None
    }


def _uav_summaries(
    flight: Flight,
    systems: dict[int, str],
    tracks: dict[str, Track],
    tie: GridTie | None,
    clock: Clock,
    exploration: Exploration | None,
) -> list[UavSummary]:
    autopilots = {
        str(e.get("uav")): str(e.get("autopilot"))
        for e in flight.events
        if e["type"] == schema.VehicleSeen.TYPE
    }
    for p in flight.packets:
        if (
            systems.get(p.sysid)
            and systems[p.sysid] not in autopilots
            and is_autopilot_heartbeat(p)
        ):
            autopilots[systems[p.sysid]] = _autopilot_name(p.msg.autopilot)
    victims: dict[str, int] = {}
    for e in flight.events:
        if e["type"] == schema.VictimFound.TYPE:
            victims[str(e.get("uav"))] = victims.get(str(e.get("uav")), 0) + 1
    report_cells = _report_final_cells(flight.report)
    out = []
    for i, (sysid, uav) in enumerate(systems.items()):
        tr = tracks[uav]
        dist = (
            float(np.linalg.norm(np.diff(tr.ned_m, axis=0), axis=1).sum()) if len(tr.t_s) else 0.0
        )
        final_ned = tuple(float(x) for x in tr.ned_m[-1]) if len(tr.t_s) else None
        final_cell = None
        if final_ned is not None and tie is not None:
            final_cell = ned_to_cell(
                final_ned[0], final_ned[1], tie.cell_size_m, tie.starts.get(uav, (0, 0))
            )
        b0, b1 = _battery(flight.packets, sysid)
        discovered = int((exploration.first_seen_by == i).sum()) if exploration else None
        out.append(
            UavSummary(
                uav,
                sysid,
                autopilots.get(uav),
                round(dist, 2),
                round(_armed_time(flight.packets, sysid, clock), 2),
                discovered,
                victims.get(uav, 0),
                b0,
                b1,
                None if b0 is None or b1 is None else b0 - b1,
                final_ned,
                final_cell,
                report_cells.get(uav),
            )
        )
    return out


def _totals(
    flight: Flight, uavs: list[UavSummary], exploration: Exploration | None, end_t: float
) -> dict[str, Any]:
    ev = flight.events

    def count(kind: str) -> int:
        return sum(1 for e in ev if e["type"] == kind)

    start = next((e for e in ev if e["type"] == schema.MissionStart.TYPE), {})
    end = next((e for e in reversed(ev) if e["type"] == schema.MissionEnd.TYPE), None)
    coverage = [e for e in ev if e["type"] == schema.Coverage.TYPE]
    totals: dict[str, Any] = {
        "uavs": len(uavs),
        "packets": len(flight.packets),
        "distance_m": round(sum(u.distance_m for u in uavs), 2),
        "mission_time_s": end.get("mission_time_s") if end else round(end_t, 2),
        "end_reason": end.get("reason") if end else None,
        "victims_found": end.get("victims_found") if end else count(schema.VictimFound.TYPE),
        "victims_total": start.get("victims_total"),
        "coverage_percent": coverage[-1].get("percent") if coverage else None,
        "link_losses": count(schema.LinkLost.TYPE),
        "failsafes": count(schema.Failsafe.TYPE),
        "battery_warnings": count(schema.Battery.TYPE),
        "collisions": count(schema.COLLISION),
        "setpoints_refused": count(schema.SetpointRefused.TYPE),
        "failed_uavs": count(schema.Failed.TYPE),
    }
    if exploration is not None:
        totals["known_cells"] = int((exploration.known >= 0).sum())
        totals["explored_free_cells"] = int((exploration.known == 0).sum())
        totals["frontier_cells"] = len(exploration.frontier)
    return totals
