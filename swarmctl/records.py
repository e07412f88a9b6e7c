"""The flight record: a standard ``.tlog`` and an ``events.jsonl``, both flushed as they go.

A ``.tlog`` is what MAVProxy, QGroundControl and pymavlink's ``mavlogdump.py`` read: each raw
MAVLink packet preceded by its receive/send time as an 8-byte big-endian count of microseconds
since the Unix epoch. ``events.jsonl`` holds one JSON object per line (planner decisions, victims,
state changes, faults); the schema is in ``docs/records.md``. Each event is written and flushed
whole as it happens; tlog records are written whole, in batches at most ``TLOG_FLUSH_S`` apart
(one system call per packet was about a tenth of the controller's CPU at 250 vehicles in a
profile), so a crash loses at most the last batch of packets and no event; the readers here stop
cleanly at a truncated tail and say where, and skip (and list) garbage inside a file instead of
stopping.
"""

from __future__ import annotations

import json
import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from pymavlink.dialects.v20 import ardupilotmega as _dialect

_STAMP = struct.Struct(">Q")
#: tlog records wait at most this long (s, from the oldest, checked at each write) or until
#: ``_TLOG_BATCH_BYTES`` are pending before they are written
TLOG_FLUSH_S = 0.1
_TLOG_BATCH_BYTES = 1 << 16
_MAGIC_V1 = 0xFE
_MAGIC_V2 = 0xFD


class TlogWriter:
    """Appends timestamped raw MAVLink packets to a ``.tlog`` file, in batches: written once
    ``TLOG_FLUSH_S`` has passed since the oldest pending record (seen at the next write: a
    flight writes its GCS heartbeat every second) or 64 KiB are pending, and at ``close``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[bytes] | None = open(self.path, "ab", buffering=0)  # noqa: SIM115
        self._pending = bytearray()
        self._oldest_s = 0.0  # monotonic time of the oldest pending record
        self.packets = 0

    def write(self, packet: bytes, t_unix_s: float | None = None) -> None:
        """Record one whole MAVLink packet (as sent or received) at ``t_unix_s`` (now if None)."""
        if self._file is None:
            return
        now = time.monotonic()
        if not self._pending:
            self._oldest_s = now
        self._pending += _STAMP.pack(int((time.time() if t_unix_s is None else t_unix_s) * 1e6))
        self._pending += packet
        self.packets += 1
        if now - self._oldest_s >= TLOG_FLUSH_S or len(self._pending) >= _TLOG_BATCH_BYTES:
            self.flush()

    def flush(self) -> None:
        """Write every pending record now."""
        if self._file is not None and self._pending:
            self._file.write(self._pending)
            self._pending.clear()

    def close(self) -> None:
        if self._file is not None:
            self.flush()
            self._file.close()
            self._file = None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class TlogRecord:
    """One packet of a tlog: its time (Unix seconds), byte offset in the file and raw bytes."""

    t_unix_s: float
    offset: int
    packet: bytes


@dataclass
class TlogScan:
    """Result of reading a tlog: the whole records, the unreadable byte runs skipped on the way,
    and where and why reading stopped early (a cut tail)."""

    records: list[TlogRecord]
    size: int
    stopped_at: int | None = None  # byte offset of the incomplete or unreadable tail
    reason: str = ""
    skipped: list[tuple[int, int]] = field(default_factory=list)  # (offset, length) of garbage

    @property
    def skipped_bytes(self) -> int:
        return sum(length for _, length in self.skipped)


#: how far a record's stamp may step back (a wall clock set back) or ahead (a silent link) of the
#: last whole record's before it is taken for garbage
_STAMP_BACK_US = 600 * 1_000_000
_STAMP_AHEAD_US = 86_400 * 1_000_000
_V2_KNOWN_INCOMPAT = 0x01  # MAVLINK_IFLAG_SIGNED, the only incompatibility flag defined


def _record_end(data: bytes, pos: int, last_stamp: int | None) -> int | str | None:
    """End offset of a plausible record at ``pos`` (a stamp near the last one, a MAVLink magic,
    a known header), a reason string if one starts there but the file ends inside it, or None."""
    if pos + 8 > len(data):
        return "truncated timestamp"
    (stamp,) = _STAMP.unpack_from(data, pos)
    if last_stamp is not None and not (
        last_stamp - _STAMP_BACK_US <= stamp <= last_stamp + _STAMP_AHEAD_US
    ):
        return None
    p = pos + 8
    if p >= len(data) or data[p] not in (_MAGIC_V1, _MAGIC_V2):
        return None if p < len(data) else "truncated packet header"
    if p + 3 > len(data):
        return "truncated packet header"
    if data[p] == _MAGIC_V1:
        length = 6 + data[p + 1] + 2
    else:
        incompat = data[p + 2]
        if incompat & ~_V2_KNOWN_INCOMPAT:
            return None
        length = 10 + data[p + 1] + 2 + (13 if incompat & 0x01 else 0)
    end = p + length
    return end if end <= len(data) else "truncated packet"


def _checksum_ok(packet: bytes) -> bool:
    """Whether the packet's CRC holds for a message of the ArduPilot dialect (common included).

    A frame found by resynchronisation must prove itself this way: an unknown message id
    cannot, and 16 bits of CRC make a false match in garbage a 1-in-65,536 event per candidate.
    """
    v2 = packet[0] == _MAGIC_V2
    header = 10 if v2 else 6
    msgid = (packet[7] | packet[8] << 8 | packet[9] << 16) if v2 else packet[5]
    message = _dialect.mavlink_map.get(msgid)
    end = header + packet[1]
    if message is None or len(packet) < end + 2:
        return False
    crc = _dialect.x25crc(packet[1:end])
    crc.accumulate(bytes([message.crc_extra]))
    return crc.crc == packet[end] | packet[end + 1] << 8


def _resync(data: bytes, start: int, last_stamp: int | None) -> int | None:
    """Offset of the next record at or after ``start`` with a plausible stamp and a packet whose
    checksum holds, or None: only bytes that could be a magic are tried."""
    at = start + 8
    while True:
        hits = [h for h in (data.find(b"\xfd", at), data.find(b"\xfe", at)) if h >= 0]
        if not hits:
            return None
        magic = min(hits)
        pos = magic - 8
        end = _record_end(data, pos, last_stamp)
        if isinstance(end, int) and _checksum_ok(data[pos + 8 : end]):
            return pos
        at = magic + 1


def read_tlog(path: str | Path) -> TlogScan:
    """Read the whole records of a tlog, skipping garbage and tolerating a truncated tail.

    Records are framed by their MAVLink header. Where that fails (bytes that are not a record,
    a stamp far from the last one, a record whose successor does not frame and whose checksum
    fails), reading resumes at the next frame whose stamp is plausible and whose checksum holds;
    the bytes in between are listed in ``skipped``.

    Raises:
        ValueError: the file does not start like a tlog (no MAVLink magic after the first stamp).
    """
    data = Path(path).read_bytes()
    records: list[TlogRecord] = []
    skipped: list[tuple[int, int]] = []
    pos, last_stamp = 0, None
    ahead: int | str | None = _record_end(data, 0, None)  # the record at pos, framed
    while pos < len(data):
        end = ahead
        if isinstance(end, int):
            (stamp,) = _STAMP.unpack_from(data, pos)
            ahead = _record_end(data, end, stamp) if end < len(data) else None
            if end == len(data) or ahead is not None or _checksum_ok(data[pos + 8 : end]):
                records.append(TlogRecord(stamp / 1e6, pos, data[pos + 8 : end]))
                pos, last_stamp = end, stamp
                continue
        if not records:
            raise ValueError("not a MAVLink telemetry log (.tlog): no MAVLink packet at start")
        resume = _resync(data, pos + 1, last_stamp)
        if resume is None:
            if isinstance(end, str):
                return TlogScan(records, len(data), pos, end, skipped)
            skipped.append((pos, len(data) - pos))
            return TlogScan(records, len(data), pos, "unreadable bytes to the end", skipped)
        skipped.append((pos, resume - pos))
        pos = resume
        ahead = _record_end(data, pos, last_stamp)
    return TlogScan(records, len(data), skipped=skipped)


class EventLog:
    """Appends mission events as JSON lines, flushing each line.

    Every event has ``t`` (mission time in seconds), ``wall`` (Unix time) and ``type``; the
    other fields depend on the type (``docs/records.md``).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[str] | None = open(self.path, "a", encoding="utf-8")  # noqa: SIM115
        self.count = 0

    def emit(self, type_: str, t: float, **fields: Any) -> dict[str, Any]:
        """Write one event and return it."""
        event = {"t": round(float(t), 6), "wall": round(time.time(), 6), "type": type_, **fields}
        if self._file is not None:
            self._file.write(json.dumps(event, separators=(",", ":"), default=_jsonable) + "\n")
            self._file.flush()
            self.count += 1
        return event

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> EventLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _jsonable(value: Any) -> Any:
    """JSON for tuples of numpy ints and the like."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


@dataclass
class EventScan:
    """Result of reading an events file: the events, the broken lines skipped (line number and
    why) and where reading stopped early (a cut last line)."""

    events: list[dict[str, Any]]
    stopped_at_line: int | None = None
    reason: str = ""
    skipped: list[tuple[int, str]] = field(default_factory=list)


def read_events(path: str | Path) -> EventScan:
    """Read ``events.jsonl``: broken lines are skipped and listed, every later event is kept; a
    cut last line (no newline: the writer stopped mid-line) is reported as where reading stopped.
    """
    scan = EventScan([])
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            if not line.endswith("\n"):
                scan.stopped_at_line, scan.reason = lineno, "truncated last line"
                break
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                scan.skipped.append((lineno, "line is not JSON"))
                continue
            if not isinstance(event, dict) or not isinstance(event.get("type"), str):
                scan.skipped.append((lineno, "line is not an event object"))
                continue
            scan.events.append(event)
    return scan


def iter_events(scan: EventScan, type_: str) -> Iterator[dict[str, Any]]:
    """Events of one type, in order."""
    return (e for e in scan.events if e.get("type") == type_)
