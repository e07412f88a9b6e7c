"""A recorded flight as read from disk: locate the records, decode the tlog, read the events.

Input is a flight folder written by ``swarmctl fly`` (``flight.tlog``, ``events.jsonl``,
``report.json``) or a lone ``.tlog``. Truncated records are read up to the last whole record,
garbage inside the tlog and broken event lines are skipped, and ``Flight.notes`` says where
reading stopped and what was skipped.

Also what ties the records together: the mission clock (``fit_clock``: tlog stamps mapped onto
the events' mission seconds, so packets before the mission clock started get negative times;
without events, seconds since the first packet), the vehicles' systems and the grid tie (the
``mission_start`` event's starts and cell size).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.errors import UserError
from swarmctl.records import EventScan, TlogRecord, TlogScan, read_events, read_tlog
from swarmctl.wire.grid import Cell

TLOG_NAME = "flight.tlog"
EVENTS_NAME = "events.jsonl"
REPORT_NAME = "report.json"

#: components whose HEARTBEAT is not an autopilot (perception companions, GCSs)
_NOT_AUTOPILOT = mavlink.MAV_AUTOPILOT_INVALID
_GCS_TYPE = mavlink.MAV_TYPE_GCS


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
    """A flight's records as read from disk, with what was cut off or skipped as unreadable."""

    files: FlightFiles
    packets: list[Packet]
    undecodable: int
    events: list[dict[str, Any]]
    report: dict[str, Any] | None
    notes: list[str] = field(default_factory=list)
    tlog_skipped: list[tuple[int, int]] = field(default_factory=list)  # (byte offset, length)
    events_skipped: list[int] = field(default_factory=list)  # line numbers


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
    tlog_skipped: list[tuple[int, int]] = []
    if files.tlog is not None:
        try:
            scan: TlogScan = read_tlog(files.tlog)
        except ValueError as exc:
            raise UserError(f"{files.tlog}: {exc}") from None
        except OSError as exc:
            raise UserError(f"{files.tlog}: cannot read ({exc.strerror})") from None
        tlog_skipped = scan.skipped
        inside = [(off, n) for off, n in scan.skipped if off != scan.stopped_at]
        if inside:
            notes.append(
                f"{files.tlog.name}: skipped {sum(n for _, n in inside)} unreadable bytes in "
                f"{len(inside)} places (first at byte {inside[0][0]}), resuming at the next "
                f"valid packet each time"
            )
        if scan.stopped_at is not None:
            notes.append(
                f"{files.tlog.name}: stopped at byte {scan.stopped_at} of {scan.size} "
                f"({scan.reason}); {len(scan.records)} whole packets read"
            )
        packets, undecodable = decode_records(scan.records)
        if undecodable:
            notes.append(f"{files.tlog.name}: {undecodable} packets did not decode (ignored)")
    events: list[dict[str, Any]] = []
    events_skipped: list[int] = []
    if files.events is not None:
        try:
            escan: EventScan = read_events(files.events)
        except OSError as exc:
            raise UserError(f"{files.events}: cannot read ({exc.strerror})") from None
        if not escan.events and not packets and (escan.skipped or escan.stopped_at_line):
            line, reason = (escan.skipped or [(escan.stopped_at_line, escan.reason)])[0]
            raise UserError(f"{files.events}:{line}: not an events log ({reason})")
        events_skipped = [line for line, _ in escan.skipped]
        if escan.skipped:
            shown = ", ".join(str(n) for n in events_skipped[:5])
            more = ", ..." if len(events_skipped) > 5 else ""
            notes.append(
                f"{files.events.name}: skipped {len(escan.skipped)} broken "
                f"line{'' if len(escan.skipped) == 1 else 's'} "
                f"(line {shown}{more}: {escan.skipped[0][1]}); the events after them are kept"
            )
        if escan.stopped_at_line is not None:
            notes.append(
                f"{files.events.name}: stopped at line {escan.stopped_at_line} ({escan.reason}); "
                f"{len(escan.events)} whole events read"
            )
        events = escan.events
    if not packets and not events:
        where = files.tlog if files.tlog is not None else files.events
        raise UserError(f"{where}: empty flight record (no packets, no events)")
    report = _read_report(files.report, notes)
    return Flight(files, packets, undecodable, events, report, notes, tlog_skipped, events_skipped)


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
    timed = [e for e in events if is_num(e.get("wall")) and is_num(e.get("t"))]
    if not timed:
        return Clock(packets[0].t_unix_s if packets else 0.0, 0.0, 1.0)
    start = next((e for e in timed if e["type"] == "mission_start"), timed[0])
    running = [e for e in timed if e["t"] > start["t"]]
    walls = np.array([e["wall"] for e in running], dtype=float)
    ts = np.array([e["t"] for e in running], dtype=float)
    speedup = start.get("speedup")
    if is_num(speedup) and speedup > 0:
        scale = float(speedup)
    elif len(running) >= 2 and np.ptp(walls) > 0 and np.ptp(ts) > 0:
        scale = float(np.polyfit(walls - walls[0], ts, 1)[0])
    else:
        scale = 1.0
    if not running or scale <= 0:
        return Clock(float(start["wall"]), float(start["t"]), scale if scale > 0 else 1.0)
    return Clock(float(np.median(walls - ts / scale)), 0.0, scale)


def is_num(v: Any) -> bool:
    """A finite int or float from JSON (not a bool, not NaN)."""
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class GridTie:
    """How vehicle-local NED frames sit on the mission grid (from ``mission_start``)."""

    rows: int
    cols: int
    cell_size_m: float
    starts: dict[str, Cell]


def grid_tie(events: list[dict[str, Any]]) -> GridTie | None:
    """The grid tie of the ``mission_start`` event; None without one or when it is malformed."""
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
        if e["type"] == "vehicle" and is_num(e.get("sysid")):
            named[int(e["sysid"])] = str(e.get("uav", f"sys{int(e['sysid'])}"))
    if named:
        return named
    found: dict[int, str] = {}
    for p in flight.packets:
        if is_autopilot_heartbeat(p) and p.sysid not in found:
            found[p.sysid] = f"sys{p.sysid}"
    return dict(sorted(found.items()))


def is_autopilot_heartbeat(p: Packet) -> bool:
    """A HEARTBEAT from an autopilot (not a GCS, not a companion with autopilot INVALID)."""
    m = p.msg
    return (
        m is not None
        and m.get_type() == "HEARTBEAT"
        and m.autopilot != _NOT_AUTOPILOT
        and m.type != _GCS_TYPE
    )
