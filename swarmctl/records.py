"""The flight record: a standard ``.tlog`` and an ``events.jsonl``, both flushed as written.

A ``.tlog`` is what MAVProxy, QGroundControl and pymavlink's ``mavlogdump.py`` read: each raw
MAVLink packet preceded by its receive/send time as an 8-byte big-endian count of microseconds
since the Unix epoch. ``events.jsonl`` holds one JSON object per line (planner decisions, victims,
state changes, faults); the schema is in ``docs/records.md``. Each record is written and flushed
whole, so a crash loses at most the record being written, and the readers here stop cleanly at a
truncated tail and say where.
"""

from __future__ import annotations

import json
import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

_STAMP = struct.Struct(">Q")
_MAGIC_V1 = 0xFE
_MAGIC_V2 = 0xFD


class TlogWriter:
    """Appends timestamped raw MAVLink packets to a ``.tlog`` file, flushing each one."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: IO[bytes] | None = open(self.path, "ab", buffering=0)  # noqa: SIM115
        self.packets = 0

    def write(self, packet: bytes, t_unix_s: float | None = None) -> None:
        """Record one whole MAVLink packet (as sent or received) at ``t_unix_s`` (now if None)."""
        if self._file is None:
            return
        stamp = int((time.time() if t_unix_s is None else t_unix_s) * 1e6)
        self._file.write(_STAMP.pack(stamp) + bytes(packet))
        self.packets += 1

    def close(self) -> None:
        if self._file is not None:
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
    """Result of reading a tlog: the whole records, and where and why reading stopped early."""

    records: list[TlogRecord]
    size: int
    stopped_at: int | None = None  # byte offset of the first incomplete or unreadable record
    reason: str = ""


def _packet_length(buf: bytes, pos: int) -> int | None:
    """Length of the MAVLink packet starting at ``pos`` from its header, or None if unknown."""
    if pos + 2 > len(buf):
        return None
    magic, payload = buf[pos], buf[pos + 1]
    if magic == _MAGIC_V1:
        return 6 + payload + 2
    if magic == _MAGIC_V2:
        if pos + 3 > len(buf):
            return None
        incompat = buf[pos + 2]
        return 10 + payload + 2 + (13 if incompat & 0x01 else 0)
    return -1


def read_tlog(path: str | Path) -> TlogScan:
    """Read the whole records of a tlog, tolerating a truncated tail.

    Raises:
        ValueError: the file does not start like a tlog (no MAVLink magic after the first stamp).
    """
    data = Path(path).read_bytes()
    records: list[TlogRecord] = []
    pos = 0
    while pos < len(data):
        if pos + 8 > len(data):
            return TlogScan(records, len(data), pos, "truncated timestamp")
        (stamp,) = _STAMP.unpack_from(data, pos)
        length = _packet_length(data, pos + 8)
        if length is None:
            return TlogScan(records, len(data), pos, "truncated packet header")
        if length < 0:
            if not records:
                raise ValueError("not a MAVLink telemetry log (.tlog): no MAVLink packet at start")
            return TlogScan(records, len(data), pos, "unreadable bytes (no MAVLink magic)")
        end = pos + 8 + length
        if end > len(data):
            return TlogScan(records, len(data), pos, "truncated packet")
        records.append(TlogRecord(stamp / 1e6, pos, data[pos + 8 : end]))
        pos = end
    return TlogScan(records, len(data))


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
    """Result of reading an events file: the whole events and where reading stopped early."""

    events: list[dict[str, Any]]
    stopped_at_line: int | None = None
    reason: str = ""


def read_events(path: str | Path) -> EventScan:
    """Read ``events.jsonl`` up to its last whole line; a cut or garbled tail is reported."""
    events: list[dict[str, Any]] = []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for lineno, line in enumerate(fh, start=1):
            if not line.endswith("\n"):
                return EventScan(events, lineno, "truncated last line")
            try:
                event = json.loads(line)
            except json.JSONDecodeError:
                return EventScan(events, lineno, "line is not JSON")
            if not isinstance(event, dict) or "type" not in event:
                return EventScan(events, lineno, "line is not an event object")
            events.append(event)
    return EventScan(events)


def iter_events(scan: EventScan, type_: str) -> Iterator[dict[str, Any]]:
    """Events of one type, in order."""
    return (e for e in scan.events if e.get("type") == type_)
