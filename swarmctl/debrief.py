"""The debrief of a recorded flight: timeline, per-UAV figures and mission totals.

Input is a flight folder written by ``swarmctl fly`` (``flight.tlog``, ``events.jsonl``,
``report.json``) or a lone ``.tlog``. Everything the vehicles did comes from the tlog (positions,
modes, arming, STATUSTEXT, battery, range scans); what the controller decided comes from the
events. With events the debrief is tied to the mission grid (the ``mission_start`` event's starts
and cell size); without, it still gives per-vehicle trajectories in local metres and a timeline
of modes, arming and STATUSTEXT. Truncated records are read up to the last whole record and the
debrief says where reading stopped.

Times in the debrief are mission seconds: tlog stamps are mapped onto the events' mission clock
(``fit_clock``), so packets before the mission clock started (preflight) get negative times;
without events they are seconds since the first packet.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError
from swarmctl.grid import Cell, ned_to_cell
from swarmctl.planning.frontier import BLOCKED, FREE, UNKNOWN, frontier_mask
from swarmctl.records import EventScan, TlogRecord, TlogScan, read_events, read_tlog
from swarmctl.sensor import Scan, SensorModel, observed_cells

TLOG_NAME = "flight.tlog"
EVENTS_NAME = "events.jsonl"
REPORT_NAME = "report.json"

#: components whose HEARTBEAT is not an autopilot (perception companions, GCSs)
_NOT_AUTOPILOT = mavlink.MAV_AUTOPILOT_INVALID
_GCS_TYPE = mavlink.MAV_TYPE_GCS
_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
_PERCEPTION_COMPONENT = mavlink.MAV_COMP_ID_ONBOARD_COMPUTER
#: a heartbeat silence this long (tlog seconds) is shown as a gap when there are no events
HEARTBEAT_GAP_S = 3.0
_CHARGE_STATES = {
    mavlink.MAV_BATTERY_CHARGE_STATE_LOW: "low",
    mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL: "critical",
    mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY: "emergency",
    mavlink.MAV_BATTERY_CHARGE_STATE_FAILED: "failed",
    mavlink.MAV_BATTERY_CHARGE_STATE_UNHEALTHY: "unhealthy",
}


# --------------------------------------------------------------------------- loading


@dataclass(frozen=True)
class FlightFiles:
    """The record files of one flight; any of them may be absent, not all."""

    folder: Path
    tlog: Path | None
    events: Path | None
    report: Path | None


@dataclass(frozen=True)
class Packet:
    """One decoded tlog packet. ``msg`` is None when the bytes did not decode (bad CRC)."""

    t_unix_s: float
    raw: bytes
    sysid: int
    compid: int
    msg: Any


@dataclass
class Flight:
    """A flight's records as read from disk, with what was cut off."""

    files: FlightFiles
    packets: list[Packet]
    undecodable: int
    events: list[dict[str, Any]]
    report: dict[str, Any] | None
    notes: list[str] = field(default_factory=list)


def locate(path: str | Path) -> FlightFiles:
    """Find a flight's records from a folder or a ``.tlog`` path.

    A ``.tlog`` path takes the ``events.jsonl`` and ``report.json`` beside it when present.

    Raises:
        UserError: the path does not exist or holds no flight records.
    """
    p = Path(path)
    if not p.exists():
        raise UserError(f"{p}: no such file or directory")
    if p.is_dir():
        folder = p
        tlog: Path | None = p / TLOG_NAME
        if not tlog.is_file():
            others = sorted(p.glob("*.tlog"))
            tlog = others[0] if len(others) == 1 else None
    else:
        folder, tlog = p.parent, p
    events = folder / EVENTS_NAME
    report = folder / REPORT_NAME
    files = FlightFiles(
        folder,
        tlog,
        events if events.is_file() else None,
        report if report.is_file() else None,
    )
    if files.tlog is None and files.events is None:
        raise UserError(f"{p}: no flight records here (expected {TLOG_NAME} or {EVENTS_NAME})")
    return files


def decode_records(records: list[TlogRecord]) -> tuple[list[Packet], int]:
    """Decode raw tlog packets (MAVLink 1 and 2, ArduPilot dialect, which includes common)."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    packets: list[Packet] = []
    bad = 0
    for rec in records:
        raw = rec.packet
        v2 = raw[0] == 0xFD
        sysid, compid = (raw[5], raw[6]) if v2 else (raw[3], raw[4])
        try:
            msg = parser.decode(bytearray(raw))
        except Exception:  # pymavlink raises bare MAVError and struct errors on bad bytes
            msg = None
            bad += 1
        packets.append(Packet(rec.t_unix_s, raw, sysid, compid, msg))
    return packets, bad


def load_flight(path: str | Path) -> Flight:
    """Read a flight's records, tolerating truncated tails (noted in ``Flight.notes``).

    Raises:
        UserError: missing path, no records, a file that is not a tlog or events log.
    """
    files = locate(path)
    notes: list[str] = []
    packets: list[Packet] = []
    undecodable = 0
    if files.tlog is not None:
        try:
            scan: TlogScan = read_tlog(files.tlog)
        except ValueError as exc:
            raise UserError(f"{files.tlog}: {exc}") from None
        except OSError as exc:
            raise UserError(f"{files.tlog}: cannot read ({exc.strerror})") from None
        if scan.stopped_at is not None:
            notes.append(
                f"{files.tlog.name}: stopped at byte {scan.stopped_at} of {scan.size} "
                f"({scan.reason}); {len(scan.records)} whole packets read"
            )
        packets, undecodable = decode_records(scan.records)
        if undecodable:
            notes.append(f"{files.tlog.name}: {undecodable} packets did not decode (ignored)")
    events: list[dict[str, Any]] = []
    if files.events is not None:
        try:
            escan: EventScan = read_events(files.events)
        except OSError as exc:
            raise UserError(f"{files.events}: cannot read ({exc.strerror})") from None
        if escan.stopped_at_line is not None:
            if not escan.events and escan.stopped_at_line == 1 and not packets:
                raise UserError(f"{files.events}:1: not an events log ({escan.reason})")
            notes.append(
                f"{files.events.name}: stopped at line {escan.stopped_at_line} ({escan.reason}); "
                f"{len(escan.events)} whole events read"
            )
        events = escan.events
    if not packets and not events:
        where = files.tlog if files.tlog is not None else files.events
        raise UserError(f"{where}: empty flight record (no packets, no events)")
    report = _read_report(files.report, notes)
    return Flight(files, packets, undecodable, events, report, notes)


def _read_report(path: Path | None, notes: list[str]) -> dict[str, Any] | None:
    """The mission report if present and whole (a flight cut short has none, or a partial one)."""
    if path is None:
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        notes.append(f"{path.name}: unreadable, ignored ({exc})")
        return None
    return data if isinstance(data, dict) else None


# --------------------------------------------------------------------------- derived data


@dataclass(frozen=True)
class Clock:
    """Maps tlog Unix stamps to mission seconds: ``t = t0 + (unix - wall0) * scale``."""

    wall0: float
    t0: float
    scale: float

    def mission_s(self, unix_s: float) -> float:
        return self.t0 + (unix_s - self.wall0) * self.scale


def fit_clock(events: list[dict[str, Any]], packets: list[Packet]) -> Clock:
    """The events' mission clock, or seconds since the first packet without events.

    ``fly`` stamps events with vehicle time since the end of preflight, and with 0 before that,
    so the clock is anchored on the events whose ``t`` has started running: the rate is the
    ``mission_start`` speedup (simulated time = wall time x speedup; without one, a fit of those
    events' ``(wall, t)``), the origin the median of their ``wall - t / rate``.
    """
    timed = [e for e in events if _is_num(e.get("wall")) and _is_num(e.get("t"))]
    if not timed:
        return Clock(packets[0].t_unix_s if packets else 0.0, 0.0, 1.0)
    start = next((e for e in timed if e["type"] == "mission_start"), timed[0])
    running = [e for e in timed if e["t"] > start["t"]]
    walls = np.array([e["wall"] for e in running], dtype=float)
    ts = np.array([e["t"] for e in running], dtype=float)
    speedup = start.get("speedup")
    if _is_num(speedup) and speedup > 0:
        scale = float(speedup)
    elif len(running) >= 2 and np.ptp(walls) > 0 and np.ptp(ts) > 0:
        scale = float(np.polyfit(walls - walls[0], ts, 1)[0])
    else:
        scale = 1.0
    if not running or scale <= 0:
        return Clock(float(start["wall"]), float(start["t"]), scale if scale > 0 else 1.0)
    return Clock(float(np.median(walls - ts / scale)), 0.0, scale)


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class GridTie:
    """How vehicle-local NED frames sit on the mission grid (from ``mission_start``)."""

    rows: int
    cols: int
    cell_size_m: float
    starts: dict[str, Cell]


def grid_tie(events: list[dict[str, Any]]) -> GridTie | None:
    start = next((e for e in events if e["type"] == "mission_start"), None)
    if start is None:
        return None
    try:
        starts = {str(k): (int(v[0]), int(v[1])) for k, v in start["starts"].items()}
        return GridTie(int(start["rows"]), int(start["cols"]), float(start["cell_size_m"]), starts)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError):
        return None


def vehicle_systems(flight: Flight) -> dict[int, str]:
    """Vehicle system ids and their UAV names, in fleet order.

    From ``vehicle`` events when present; otherwise every system that sent an autopilot
    HEARTBEAT (not a GCS, not autopilot-invalid), named ``sys<N>``.
    """
    named = {}
    for e in flight.events:
        if e["type"] == "vehicle" and _is_num(e.get("sysid")):
            named[int(e["sysid"])] = str(e.get("uav", f"sys{int(e['sysid'])}"))
    if named:
        return named
    found: dict[int, str] = {}
    for p in flight.packets:
        if _is_autopilot_heartbeat(p) and p.sysid not in found:
            found[p.sysid] = f"sys{p.sysid}"
    return dict(sorted(found.items()))


def _is_autopilot_heartbeat(p: Packet) -> bool:
    m = p.msg
    return (
        m is not None
        and m.get_type() == "HEARTBEAT"
        and m.autopilot != _NOT_AUTOPILOT
        and m.type != _GCS_TYPE
    )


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
    mission = next((e for e in flight.events if e["type"] == "mission_start"), None)
    totals = _totals(flight, uavs, exploration, end_t)
    return Debrief(
        flight.files,
        list(flight.notes),
        mission,
        timeline,
        uavs,
        totals,
        tracks,
        tie,
        exploration,
        end_t,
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
        if kind == "HEARTBEAT" and _is_autopilot_heartbeat(p):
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
            if m.charge_state in _CHARGE_STATES:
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
    if isinstance(v, list | tuple) and len(v) == 2 and all(_is_num(x) for x in v):
        return (int(v[0]), int(v[1]))
    return None


def _event_text(e: dict[str, Any]) -> str | None:
    """The timeline line of a controller event, or None for events not shown (decisions...)."""
    kind, cell = e["type"], _cell(e.get("cell"))
    at = f" at {list(cell)}" if cell else ""
    texts = {
        "mission_start": f"mission {e.get('mission')} start: {e.get('algorithm')}, seed "
        f"{e.get('seed')}, {len(e.get('agents', []))} UAVs, "
        f"{e.get('victims_total')} victims",
        "takeoff": f"takeoff{at}",
        "landed": f"landed{at}",
        "victim_found": f"victim found{at} (step {e.get('step')})",
        "coverage": f"coverage {e.get('percent')} % ({e.get('explored_cells')} cells)",
        "link_lost": "link lost",
        "link_regained": "link regained",
        "failsafe": f"failsafe {e.get('kind')}: {e.get('detail', '')}".rstrip(": "),
        "battery": f"battery {e.get('level')} ({e.get('percent')} %)",
        "setpoint_refused": f"setpoint refused{at}: {e.get('reason')}",
        "collision": f"collision ({e.get('kind')}){at}",
        "failed": f"failed: {e.get('reason')}",
        "mission_end": f"mission end: {e.get('reason')}, {e.get('victims_found')} victims, "
        f"{e.get('steps')} steps, {e.get('mission_time_s')} s",
    }
    return texts.get(kind)


def _event_timeline(events: list[dict[str, Any]], clock: Clock) -> list[TimelineEntry]:
    """Controller events on the timeline; those stamped before the mission clock ran (t = 0,
    preflight) are placed by their wall time, so they sort among the tlog's preflight packets."""
    out = []
    for e in events:
        text = _event_text(e)
        if text is not None and _is_num(e.get("t")):
            uav = e.get("uav")
            t = float(e["t"])
            if t == 0.0 and _is_num(e.get("wall")):
                t = min(0.0, clock.mission_s(float(e["wall"])))
            out.append(
                TimelineEntry(
                    t,
                    e["type"],
                    text,
                    str(uav) if uav is not None else None,
                    _cell(e.get("cell")),
                )
            )
    return out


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
        if e["type"] == "victim_found"
        if (c := _cell(e.get("cell"))) is not None
    ]
    belief = next((e for e in reversed(flight.events) if e["type"] == "belief"), None)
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
        if p.sysid != sysid or not _is_autopilot_heartbeat(p):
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
        str(e.get("uav")): str(e.get("autopilot")) for e in flight.events if e["type"] == "vehicle"
    }
    for p in flight.packets:
        if (
            systems.get(p.sysid)
            and systems[p.sysid] not in autopilots
            and _is_autopilot_heartbeat(p)
        ):
            autopilots[systems[p.sysid]] = _autopilot_name(p.msg.autopilot)
    victims: dict[str, int] = {}
    for e in flight.events:
        if e["type"] == "victim_found":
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

    start = next((e for e in ev if e["type"] == "mission_start"), {})
    end = next((e for e in reversed(ev) if e["type"] == "mission_end"), None)
    coverage = [e for e in ev if e["type"] == "coverage"]
    totals: dict[str, Any] = {
        "uavs": len(uavs),
        "packets": len(flight.packets),
        "distance_m": round(sum(u.distance_m for u in uavs), 2),
        "mission_time_s": end.get("mission_time_s") if end else round(end_t, 2),
        "end_reason": end.get("reason") if end else None,
        "victims_found": end.get("victims_found") if end else count("victim_found"),
        "victims_total": start.get("victims_total"),
        "coverage_percent": coverage[-1].get("percent") if coverage else None,
        "link_losses": count("link_lost"),
        "failsafes": count("failsafe"),
        "battery_warnings": count("battery"),
        "collisions": count("collision"),
        "setpoints_refused": count("setpoint_refused"),
        "failed_uavs": count("failed"),
    }
    if exploration is not None:
        totals["known_cells"] = int((exploration.known >= 0).sum())
        totals["explored_free_cells"] = int((exploration.known == 0).sum())
        totals["frontier_cells"] = len(exploration.frontier)
    return totals


# --------------------------------------------------------------------------- output


def _fmt_t(t: float) -> str:
    sign = "-" if t < 0 else ""
    t = abs(t)
    return f"{sign}{int(t // 60):02d}:{t % 60:05.2f}"


def _na(v: Any, fmt: str = "{}") -> str:
    return "—" if v is None else fmt.format(v)


def to_markdown(d: Debrief) -> str:
    """The debrief as Markdown (also what ``replay`` prints)."""
    lines = [f"# Debrief: {d.files.folder.name}", ""]
    if d.mission:
        m = d.mission
        lines += [
            f"Mission `{m.get('mission')}`, planner `{m.get('algorithm')}`, seed "
            f"{m.get('seed')}, grid {m.get('rows')}×{m.get('cols')} cells of "
            f"{m.get('cell_size_m')} m, speedup {m.get('speedup')}.",
            "",
        ]
    else:
        lines += [
            "No events: times are seconds since the first packet; positions are each "
            "vehicle's local NED metres.",
            "",
        ]
    if d.notes:
        lines += ["## Records", ""] + [f"- {n}" for n in d.notes] + [""]
    lines += ["## Timeline", "", "| time | UAV | event |", "| --- | --- | --- |"]
    lines += [f"| {_fmt_t(e.t_s)} | {e.uav or ''} | {e.text} |" for e in d.timeline]
    lines += [
        "",
        "## Per UAV",
        "",
        "| UAV | sysid | autopilot | distance (m) | flight time (s) | cells discovered "
        "| victims | battery used (%) | final cell (or local NED, m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for u in d.uavs:
        final = (
            list(u.final_cell)
            if u.final_cell
            else (_na(u.final_ned_m and tuple(round(x, 1) for x in u.final_ned_m)))
        )
        lines.append(
            f"| {u.uav} | {u.sysid} | {_na(u.autopilot)} | {u.distance_m:.1f} | "
            f"{u.flight_time_s:.1f} | {_na(u.cells_discovered)} | {u.victims_found} | "
            f"{_na(u.battery_used_pct, '{:.0f}')} | {final} |"
        )
    lines += ["", "## Totals", ""]
    lines += [f"- {k.replace('_', ' ')}: {_na(v)}" for k, v in d.totals.items()]
    return "\n".join(lines) + "\n"


def to_json(d: Debrief) -> dict[str, Any]:
    """The debrief as plain JSON data (schema in docs/replay.md)."""
    return {
        "schema": "swarmctl.debrief/1",
        "folder": str(d.files.folder),
        "records": {
            "tlog": d.files.tlog.name if d.files.tlog else None,
            "events": d.files.events.name if d.files.events else None,
            "report": d.files.report.name if d.files.report else None,
            "notes": d.notes,
        },
        "mission": None
        if d.mission is None
        else {
            k: d.mission.get(k)
            for k in (
                "mission",
                "algorithm",
                "seed",
                "agents",
                "victims_total",
                "rows",
                "cols",
                "cell_size_m",
                "speedup",
            )
        },
        "timeline": [
            {
                "t": round(e.t_s, 3),
                "kind": e.kind,
                "uav": e.uav,
                "cell": list(e.cell) if e.cell else None,
                "text": e.text,
            }
            for e in d.timeline
        ],
        "uavs": [_uav_json(u) for u in d.uavs],
        "totals": d.totals,
        "victims": [list(c) for c in d.exploration.victims] if d.exploration else [],
    }


def _uav_json(u: UavSummary) -> dict[str, Any]:
    out = asdict(u)
    for key in ("final_cell", "report_final_cell", "final_ned_m"):
        out[key] = list(out[key]) if out[key] is not None else None
    return out
