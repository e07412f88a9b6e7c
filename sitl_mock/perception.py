"""The tunnel world as a companion computer sees it: perception published over MAVLink.

Each vehicle's perception comes from component 191 (``MAV_COMP_ID_ONBOARD_COMPUTER``) of its
system, exactly as ``docs/architecture.md`` fixes it and ``swarmctl.flight.perception`` decodes it:

* HEARTBEAT (type 18 onboard controller, autopilot 8 invalid) at 1 Hz;
* at ``rate_hz`` (simulated time), from the cell the vehicle is in: one LANDING_TARGET per victim
  the scan sees, then the OBSTACLE_DISTANCE of that scan, all with the same ``time_usec``.

OBSTACLE_DISTANCE uses ``frame = MAV_FRAME_LOCAL_NED`` (value 1): sectors are north-aligned,
sector 0 = north + ``angle_offset``, clockwise. (``MAV_FRAME_BODY_FRD`` is 12 and would make the
sectors follow the vehicle's yaw, which the grid sensor model does not do.)

:class:`WorldPerception` is pure: it turns one vehicle state into the messages. The in-process
fleet drives it from its tick (:class:`FleetPerception`); ``sitl-mock world --attach`` drives it
from telemetry received over MAVLink (``sitl_mock.attach``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from swarmctl.wire.grid import Cell, cell_to_ned, ned_to_cell
from swarmctl.wire.sensor import MAX_SECTORS, SENSOR_TYPE_LASER, Observation, SensorModel

if TYPE_CHECKING:
    from sitl_mock.fleet import MockFleet
    from sitl_mock.vehicle import Vehicle
    from swarmctl.world.truth import World

#: ``MAV_COMP_ID_ONBOARD_COMPUTER``: the companion that publishes perception.
PERCEPTION_COMPONENT = mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER
#: ``UINT16_MAX``: "unknown / not used" sector of OBSTACLE_DISTANCE.
UNUSED_DISTANCE = 65535


@dataclass(frozen=True)
class PerceptionConfig:
    """Rates of the perception publisher, in simulated time.

    Attributes:
        rate_hz: scans (and their detections) per simulated second, per vehicle.
        heartbeat_rate_hz: component-191 heartbeats per simulated second, per vehicle.
    """

    rate_hz: float = 10.0
    heartbeat_rate_hz: float = 1.0

    def __post_init__(self) -> None:
        if self.rate_hz <= 0 or self.heartbeat_rate_hz <= 0:
            raise ValueError("perception rates must be positive")


@dataclass(frozen=True)
class VehicleState:
    """What perception needs to know about one vehicle.

    Attributes:
        start_cell: the vehicle's start cell, origin of its local NED frame.
        position_ned_m: (north, east, down) in that local frame.
        time_boot_s: the vehicle's own clock (simulated): the scan's ``time_usec``.
    """

    start_cell: Cell
    position_ned_m: tuple[float, float, float]
    time_boot_s: float


class WorldPerception:
    """Builds a vehicle's perception messages from the world's truth.

    Args:
        world: a ``swarmctl.world.World`` (``observe``, ``victims``, ``cell_size_m``).
        sensor: the mission's sensor model.
    """

    def __init__(self, world: World, sensor: SensorModel) -> None:
        self.world = world
        self.sensor = sensor
        self.cell_size_m = float(world.cell_size_m)
        self._victim_index = {tuple(v): i for i, v in enumerate(world.victims)}

    def cell_of(self, state: VehicleState) -> Cell:
        """The grid cell the vehicle is in."""
        north, east, _ = state.position_ned_m
        return ned_to_cell(north, east, self.cell_size_m, origin=state.start_cell)

    def observe(self, state: VehicleState, t_world_s: float) -> Observation:
        """What the vehicle perceives now: the world's observation at its cell."""
        return self.world.observe(self.cell_of(state), t_world_s, self.sensor)

    def messages(self, state: VehicleState, t_world_s: float) -> list[mavlink2.MAVLink_message]:
        """LANDING_TARGET per detected victim, then the OBSTACLE_DISTANCE they belong to.

        ``t_world_s`` is the world's (mission) time, which decides hazards; ``time_usec`` of every
        message is the vehicle's clock, so the controller can tie detections to their scan.
        """
        return self.encode(self.observe(state, t_world_s), state)

    def encode(self, obs: Observation, state: VehicleState) -> list[mavlink2.MAVLink_message]:
        """The MAVLink messages of one observation taken in ``state``."""
        time_usec = int(round(state.time_boot_s * 1e6))
        north, east, down = state.position_ned_m
        out: list[mavlink2.MAVLink_message] = []
        for victim in obs.victims:
            x, y = cell_to_ned(victim, self.cell_size_m, origin=state.start_cell)
            out.append(
                mavlink2.MAVLink_landing_target_message(
                    time_usec=time_usec,
                    target_num=self._victim_index.get(tuple(victim), 0) % 256,
                    frame=mavlink2.MAV_FRAME_LOCAL_NED,
                    angle_x=0.0,
                    angle_y=0.0,
                    distance=math.hypot(x - north, y - east),
                    size_x=0.0,
                    size_y=0.0,
                    x=x,
                    y=y,
                    z=down,
                    q=(1.0, 0.0, 0.0, 0.0),
                    type=mavlink2.LANDING_TARGET_TYPE_VISION_OTHER,
                    position_valid=1,
                )
            )
        distances = list(obs.scan.distances_cm) + [UNUSED_DISTANCE] * (
            MAX_SECTORS - len(obs.scan.distances_cm)
        )
        out.append(
            mavlink2.MAVLink_obstacle_distance_message(
                time_usec=time_usec,
                sensor_type=SENSOR_TYPE_LASER,
                distances=distances,
                increment=0,
                min_distance=self.sensor.min_distance_cm,
                max_distance=obs.scan.max_distance_cm,
                increment_f=self.sensor.increment_deg,
                angle_offset=self.sensor.angle_offset_deg,
                frame=mavlink2.MAV_FRAME_LOCAL_NED,
            )
        )
        return out


def heartbeat() -> mavlink2.MAVLink_heartbeat_message:
    """The companion's HEARTBEAT: onboard controller, no autopilot, active."""
    return mavlink2.MAVLink_heartbeat_message(
        type=mavlink2.MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot=mavlink2.MAV_AUTOPILOT_INVALID,
        base_mode=0,
        custom_mode=0,
        system_status=mavlink2.MAV_STATE_ACTIVE,
        mavlink_version=3,
    )


class RateGate:
    """Says when a periodic message is due in simulated time, at most once per call.

    Falling behind (coarse ticks at high speedup) never produces a burst: the rate is capped at
    the caller's tick rate, as for the vehicles' telemetry.
    """

    def __init__(self, rate_hz: float) -> None:
        self.period_s = 1.0 / rate_hz
        self._next_s: float | None = None
        # clocks in whole milliseconds land on the period up to rounding: count those as due
        self._slack_s = self.period_s * 1e-3

    def due(self, t_s: float) -> bool:
        if self._next_s is not None and t_s < self._next_s - self._slack_s:
            return False
        behind = self._next_s is None or t_s - self._next_s >= self.period_s
        self._next_s = (t_s if behind else self._next_s) + self.period_s
        return True


class FleetPerception:
    """Publishes perception for every vehicle of an in-process ``MockFleet`` from its tick.

    A vehicle that crashed or failed publishes nothing; ``suppressed`` holds system ids whose
    sensor is out (the ``sensor_dropout`` fault), which stops their scans and detections while
    the companion's heartbeat goes on.
    """

    def __init__(
        self, fleet: MockFleet, perception: WorldPerception, config: PerceptionConfig
    ) -> None:
        self.fleet = fleet
        self.perception = perception
        self.config = config
        self.suppressed: set[int] = set()
        self._scan_gates: dict[int, RateGate] = {}
        self._hb_gates: dict[int, RateGate] = {}
        self._heartbeat = heartbeat()

    def tick(self, t_sim: float) -> None:
        """Send whatever is due for each live vehicle at fleet time ``t_sim``."""
        for vehicle in self.fleet.vehicles:
            if vehicle.crashed:
                continue
            sysid = vehicle.sysid
            hb = self._hb_gates.setdefault(sysid, RateGate(self.config.heartbeat_rate_hz))
            if hb.due(t_sim):
                vehicle.send_as(PERCEPTION_COMPONENT, self._heartbeat)
            gate = self._scan_gates.setdefault(sysid, RateGate(self.config.rate_hz))
            if gate.due(t_sim) and sysid not in self.suppressed:
                for msg in self.perception.messages(state_of(vehicle), t_sim):
                    vehicle.send_as(PERCEPTION_COMPONENT, msg)


def state_of(vehicle: Vehicle) -> VehicleState:
    """The :class:`VehicleState` of an in-process mock ``Vehicle``."""
    n, e, d = (float(v) for v in vehicle.position_ned)
    return VehicleState(tuple(vehicle.start_cell), (n, e, d), float(vehicle.time_boot_s))


def install(fleet: MockFleet, config: PerceptionConfig | None = None) -> FleetPerception:
    """Publish ``fleet.mission``'s world as perception from every vehicle of ``fleet``.

    Registers the publisher on ``fleet.on_tick`` and returns it (faults use its
    ``suppressed`` set). The fleet must have a mission: open space has nothing to perceive.
    """
    mission = fleet.mission
    if mission is None:
        raise ValueError("perception needs a mission (a world to perceive)")
    publisher = FleetPerception(
        fleet, WorldPerception(mission.world, mission.sensor), config or PerceptionConfig()
    )
    fleet.on_tick.append(publisher.tick)
    return publisher
