"""MAVLink perception -> :class:`swarmctl.wire.sensor.Observation` (docs/architecture.md).

A UAV's companion (component 191: ``sitl_mock``, ``sitl-mock world --attach`` or a real lidar and
detector) publishes each range scan as OBSTACLE_DISTANCE and, just before it, one LANDING_TARGET
per victim it detects, carrying the scan's ``time_usec``. :class:`PerceptionDecoder` turns those
messages back into the Observation the planner integrates, with the same ``sensor.observed_cells``
inverse that ``bench`` uses, so fly's belief equals bench's.

Packets are validated against the mission's sensor model (frame, sector count, angle offset,
units); a bad packet is counted per reason, reported once per reason through ``on_bad`` and never
raises.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import cast

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.wire.grid import Cell, in_bounds, ned_to_cell
from swarmctl.wire.sensor import Observation, Scan, SensorModel

#: ``MAV_FRAME_LOCAL_NED``: north-aligned sectors (sector 0 = north) and local NED positions.
FRAME_LOCAL_NED = 1
#: ``UINT16_MAX``: "unknown / not used" in OBSTACLE_DISTANCE.distances.
UNUSED_DISTANCE = 65535
#: Component id of the companion computer that publishes perception.
PERCEPTION_COMPONENT = 191
_ANGLE_TOLERANCE_DEG = 1e-3


@dataclass
class PerceptionStats:
    """Counters of one decoder: scans and victim detections accepted, bad packets per reason."""

    scans: int = 0
    detections: int = 0
    bad: dict[str, int] = field(default_factory=dict)

    @property
    def bad_total(self) -> int:
        return sum(self.bad.values())


class PerceptionDecoder:
    """Decodes one vehicle's OBSTACLE_DISTANCE and LANDING_TARGET messages.

    The vehicle's local NED frame has its origin at the centre of ``start_cell``; detections are
    mapped to grid cells through it. ``feed`` returns an :class:`Observation` for every valid scan
    (with the victims whose LANDING_TARGET carried the same ``time_usec``), else None.

    Args:
        uav: fleet id, used in bad-packet reports.
        start_cell: the vehicle's start cell (origin of its local frame).
        sensor: the mission's sensor model; scans must match its sectors and offset.
        shape: grid shape; detections outside it are bad packets.
        on_bad: called once per distinct reason with a one-line description.
    """

    def __init__(
        self,
        uav: str,
        start_cell: Cell,
        sensor: SensorModel,
        shape: tuple[int, int],
        on_bad: Callable[[str, str], None] | None = None,
    ) -> None:
        self.uav = uav
        self.start_cell = start_cell
        self.sensor = sensor
        self.shape = shape
        self.on_bad = on_bad
        self.stats = PerceptionStats()
        self._pending_time_usec: int | None = None
        self._pending_victims: list[Cell] = []

    def feed(self, msg: mavlink.MAVLink_message, cell: Cell) -> Observation | None:
        """Consume one message; ``cell`` is where the vehicle is (the scan's cell)."""
        kind = msg.get_type()
        if kind == "LANDING_TARGET":
            self._landing_target(cast(mavlink.MAVLink_landing_target_message, msg))
            return None
        if kind == "OBSTACLE_DISTANCE":
            scan = self.decode_scan(cast(mavlink.MAVLink_obstacle_distance_message, msg))
            if scan is None:
                return None
            victims: tuple[Cell, ...] = ()
            if self._pending_time_usec == msg.time_usec:
                victims = tuple(dict.fromkeys(self._pending_victims))
            self._pending_time_usec, self._pending_victims = None, []
            self.stats.scans += 1
            return Observation(cell, scan, victims)
        return None

    def decode_scan(self, msg: mavlink.MAVLink_obstacle_distance_message) -> Scan | None:
        """The :class:`Scan` an OBSTACLE_DISTANCE carries, or None (counted) if it is invalid.

        Distances beyond the model's range are read as "no obstacle" and ``max_distance`` is
        clipped to the model's, since the belief only integrates cells within the model's range.
        """
        model = self.sensor
        if msg.frame != FRAME_LOCAL_NED:
            return self._bad("frame", f"OBSTACLE_DISTANCE frame {msg.frame}, expected 1")
        increment = msg.increment_f if msg.increment_f > 0 else float(msg.increment)
        if abs(increment - model.increment_deg) > _ANGLE_TOLERANCE_DEG:
            return self._bad(
                "sectors",
                f"OBSTACLE_DISTANCE increment {increment:g} deg, sensor model has "
                f"{model.sectors} sectors of {model.increment_deg:g} deg",
            )
        if abs(msg.angle_offset - model.angle_offset_deg) > _ANGLE_TOLERANCE_DEG:
            return self._bad(
                "angle_offset",
                f"OBSTACLE_DISTANCE angle_offset {msg.angle_offset:g} deg, sensor model has "
                f"{model.angle_offset_deg:g}",
            )
        if msg.max_distance <= 0 or msg.min_distance > msg.max_distance:
            return self._bad(
                "units",
                f"OBSTACLE_DISTANCE min/max distance {msg.min_distance}/{msg.max_distance} cm "
                "is not a valid range",
            )
        distances = list(msg.distances[: model.sectors])
        if len(distances) < model.sectors:
            return self._bad("sectors", f"OBSTACLE_DISTANCE has {len(distances)} distances")
        max_cm = min(int(msg.max_distance), model.max_distance_cm())
        clipped = tuple(d if d == UNUSED_DISTANCE or d <= max_cm else max_cm + 1 for d in distances)
        return Scan(clipped, max_cm)

    def _landing_target(self, msg: mavlink.MAVLink_landing_target_message) -> None:
        if msg.frame != FRAME_LOCAL_NED:
            self._bad("frame", f"LANDING_TARGET frame {msg.frame}, expected 1")
            return
        if not msg.position_valid:
            self._bad("position_valid", "LANDING_TARGET without a valid position")
            return
        if not (math.isfinite(msg.x) and math.isfinite(msg.y)):
            self._bad("position", "LANDING_TARGET position is not finite")
            return
        victim = ned_to_cell(msg.x, msg.y, self.sensor.cell_size_m, origin=self.start_cell)
        if not in_bounds(self.shape, victim):
            self._bad("outside", f"LANDING_TARGET at cell {victim} is outside the map")
            return
        if self._pending_time_usec != msg.time_usec:
            self._pending_time_usec, self._pending_victims = msg.time_usec, []
        self._pending_victims.append(victim)
        self.stats.detections += 1

    def _bad(self, reason: str, detail: str) -> None:
        count = self.stats.bad.get(reason, 0)
        self.stats.bad[reason] = count + 1
        if count == 0 and self.on_bad is not None:
            self.on_bad(reason, f"{self.uav}: {detail}")
        return None
