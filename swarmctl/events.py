"""The events of ``events.jsonl`` as types: what ``swarmctl fly`` writes, one frozen dataclass per
``type``, so the schema lives in code; docs/records.md's table lists the same types and fields
(a test holds them together).

A field's name is its JSON key; ``from_`` is written ``from`` (a Python keyword). Cells are
``[row, col]`` lists, as written."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import ClassVar


@dataclass(frozen=True)
class Event:
    """One line of events.jsonl, without the ``t``/``wall``/``type`` every event has."""

    TYPE: ClassVar[str]

    def fields(self) -> dict[str, object]:
        """The event's JSON fields in declaration order."""
        return {f.name.rstrip("_"): getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name.rstrip("_") for f in dataclasses.fields(cls))


@dataclass(frozen=True)
class MissionStart(Event):
    TYPE: ClassVar[str] = "mission_start"
    mission: str
    algorithm: str
    seed: int | None
    agents: list[str]
    victims_total: int
    rows: int
    cols: int
    cell_size_m: float
    starts: dict[str, list[int]]
    speedup: float
    #: the mission file flown, so ``fly --resume`` can find it again
    mission_file: str


@dataclass(frozen=True)
class VehicleSeen(Event):
    TYPE: ClassVar[str] = "vehicle"
    uav: str
    sysid: int | None
    autopilot: str | None
    endpoint: str


@dataclass(frozen=True)
class StateChange(Event):
    TYPE: ClassVar[str] = "state"
    uav: str
    from_: str
    to: str


@dataclass(frozen=True)
class TakeOff(Event):
    TYPE: ClassVar[str] = "takeoff"
    uav: str
    cell: list[int]


@dataclass(frozen=True)
class Landed(Event):
    TYPE: ClassVar[str] = "landed"
    uav: str
    cell: list[int]
    disarmed: bool


@dataclass(frozen=True)
class Waiting(Event):
    TYPE: ClassVar[str] = "waiting"
    uav: str
    waiting_for: str


@dataclass(frozen=True)
class Retry(Event):
    TYPE: ClassVar[str] = "retry"
    uav: str
    call: str
    reason: str


@dataclass(frozen=True)
class StreamRequest(Event):
    TYPE: ClassVar[str] = "stream_request"
    uav: str
    message: str
    rate_hz: float
    method: str
    result: str


@dataclass(frozen=True)
class Decision(Event):
    TYPE: ClassVar[str] = "decision"
    step: int
    uav: str
    from_: list[int]
    to: list[int]
    action: int


@dataclass(frozen=True)
class Arrived(Event):
    TYPE: ClassVar[str] = "arrived"
    step: int
    uav: str
    cell: list[int]
    #: the range scan taken there, as the engine integrated it: ``fly --resume`` rebuilds the
    #: belief from these
    scan_cm: list[int]
    max_cm: int


@dataclass(frozen=True)
class VictimFound(Event):
    TYPE: ClassVar[str] = "victim_found"
    uav: str
    cell: list[int]
    step: int


@dataclass(frozen=True)
class Coverage(Event):
    TYPE: ClassVar[str] = "coverage"
    explored_cells: int
    percent: float


@dataclass(frozen=True)
class LinkLost(Event):
    TYPE: ClassVar[str] = "link_lost"
    uav: str


@dataclass(frozen=True)
class LinkRegained(Event):
    TYPE: ClassVar[str] = "link_regained"
    uav: str


@dataclass(frozen=True)
class Failsafe(Event):
    TYPE: ClassVar[str] = "failsafe"
    uav: str
    kind: str
    detail: str


@dataclass(frozen=True)
class Battery(Event):
    TYPE: ClassVar[str] = "battery"
    uav: str
    level: str
    percent: float


@dataclass(frozen=True)
class SetpointRefused(Event):
    TYPE: ClassVar[str] = "setpoint_refused"
    uav: str
    cell: list[int]
    reason: str


@dataclass(frozen=True)
class SourceConflict(Event):
    TYPE: ClassVar[str] = "source_conflict"
    uav: str
    sysid: int
    source: str
    bound: str


@dataclass(frozen=True)
class BadTelemetry(Event):
    TYPE: ClassVar[str] = "bad_telemetry"
    uav: str
    message: str
    reason: str
    count: int


@dataclass(frozen=True)
class Failed(Event):
    TYPE: ClassVar[str] = "failed"
    uav: str
    reason: str


@dataclass(frozen=True)
class BeliefMap(Event):
    TYPE: ClassVar[str] = "belief"
    rows: list[str]
    frontier: list[list[int]]
    victims: list[list[int]]


@dataclass(frozen=True)
class Resumed(Event):
    TYPE: ClassVar[str] = "resumed"
    #: the record's last event before the controller was cut off
    after_t: float
    after_event: str
    step: int
    airborne: list[str]
    landed: list[str]


@dataclass(frozen=True)
class MissionEnd(Event):
    TYPE: ClassVar[str] = "mission_end"
    reason: str
    victims_found: int
    steps: int
    mission_time_s: float


#: a type the report and replay count but fly does not write (docs/records.md)
COLLISION = "collision"

#: every event type fly writes, by its ``type``
EVENT_TYPES: dict[str, type[Event]] = {
    cls.TYPE: cls
    for cls in (
        MissionStart,
        VehicleSeen,
        StateChange,
        TakeOff,
        Landed,
        Waiting,
        Retry,
        StreamRequest,
        Decision,
        Arrived,
        VictimFound,
        Coverage,
        LinkLost,
        LinkRegained,
        Failsafe,
        Battery,
        SetpointRefused,
        SourceConflict,
        BadTelemetry,
        Failed,
        BeliefMap,
        Resumed,
        MissionEnd,
    )
}
