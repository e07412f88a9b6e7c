"""WorldPerception: the messages the companion publishes, decoded by pymavlink and by fly's
decoder, against the world's truth."""

from __future__ import annotations

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from sitl_mock.perception import (
    PERCEPTION_COMPONENT,
    RateGate,
    VehicleState,
    WorldPerception,
    heartbeat,
)
from swarmctl.flight.perception import PerceptionDecoder
from swarmctl.wire.grid import cell_to_ned
from swarmctl.wire.sensor import SensorModel, scan
from swarmctl.world import Smoke, World

SENSOR = SensorModel(range_cells=3, cell_size_m=2.0)


def _room() -> np.ndarray:
    """A 9x9 room with walls around and an inner wall at column 4, rows 0..5."""
    blocked = np.zeros((9, 9), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[:6, 4] = True
    return blocked


def _wire(messages: list, sysid: int = 3) -> list:
    """Pack as component 191 of ``sysid`` and parse back with a fresh pymavlink parser."""
    sender = mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=PERCEPTION_COMPONENT)
    data = b"".join(m.pack(sender) for m in messages)
    return mavlink2.MAVLink(None).parse_buffer(data) or []


def _state(world: World, cell, start=(1, 1), down=-1.5, t=12.5) -> VehicleState:
    n, e = cell_to_ned(cell, world.cell_size_m, origin=start)
    return VehicleState(start_cell=start, position_ned_m=(n, e, down), time_boot_s=t)


def test_scan_decodes_with_pymavlink_and_distances_equal_the_sensor_scan():
    world = World(_room(), victims=[], cell_size_m=2.0)
    perception = WorldPerception(world, SENSOR)
    decoded = _wire(perception.messages(_state(world, (3, 2)), t_world_s=0.0))
    assert [m.get_type() for m in decoded] == ["OBSTACLE_DISTANCE"]
    od = decoded[0]
    expected = scan(world.blocked, (3, 2), SENSOR)
    assert od.get_srcSystem() == 3 and od.get_srcComponent() == 191
    assert list(od.distances) == list(expected.distances_cm)
    assert od.max_distance == expected.max_distance_cm == 600
    assert od.min_distance == SENSOR.min_distance_cm
    assert od.frame == mavlink2.MAV_FRAME_LOCAL_NED == 1
    assert od.sensor_type == 0 and od.increment == 0
    assert od.increment_f == 5.0 and od.angle_offset == 2.5
    assert od.time_usec == 12_500_000


def test_unused_sectors_are_65535_when_the_sensor_has_fewer_than_72():
    sensor = SensorModel(range_cells=2, cell_size_m=2.0, sectors=36, angle_offset_deg=5.0)
    world = World(_room(), victims=[], cell_size_m=2.0)
    (od,) = _wire(WorldPerception(world, sensor).messages(_state(world, (3, 2)), 0.0))
    assert list(od.distances[:36]) == list(scan(world.blocked, (3, 2), sensor).distances_cm)
    assert set(od.distances[36:]) == {65535}
    assert od.increment_f == 10.0


def test_victim_is_reported_only_in_line_of_sight():
    victims = [(3, 5), (7, 5)]
    walled = WorldPerception(World(_room(), victims, cell_size_m=2.0), SENSOR)
    open_room = _room()
    open_room[:6, 4] = False
    control = WorldPerception(World(open_room, victims, cell_size_m=2.0), SENSOR)
    # (3, 5) is two cells east of (3, 3): seen in the open room, hidden by the inner wall
    behind = _wire(walled.messages(_state(walled.world, (3, 3)), 0.0))
    assert [m.get_type() for m in behind] == ["OBSTACLE_DISTANCE"]
    clear = _wire(control.messages(_state(control.world, (3, 3)), 0.0))
    assert [(m.get_type(), getattr(m, "target_num", None)) for m in clear] == [
        ("LANDING_TARGET", 0),
        ("OBSTACLE_DISTANCE", None),
    ]
    # from (7, 3) the wall ends below row 6: (7, 5) is in view
    seen = _wire(walled.messages(_state(walled.world, (7, 3), start=(1, 1), down=-1.5), 0.0))
    assert [m.get_type() for m in seen] == ["LANDING_TARGET", "OBSTACLE_DISTANCE"]
    lt, od = seen
    assert lt.target_num == 1  # index of (7, 5) in world.victims
    assert (lt.x, lt.y, lt.z) == (12.0, 8.0, -1.5)  # victim centre in the frame of start (1, 1)
    assert lt.frame == 1 and lt.position_valid == 1 and lt.type == 3
    assert lt.time_usec == od.time_usec


def test_fly_decoder_rebuilds_the_world_observation_exactly():
    world = World(_room(), victims=[(6, 6), (2, 7)], cell_size_m=2.0)
    perception = WorldPerception(world, SENSOR)
    start = (1, 1)
    decoder = PerceptionDecoder("uav1", start, SENSOR, world.shape)
    for cell in [(1, 1), (6, 5), (7, 7), (3, 7)]:
        observations = [
            decoder.feed(m, cell) for m in _wire(perception.messages(_state(world, cell), 0.0))
        ]
        assert observations[-1] == world.observe(cell, 0.0, SENSOR)
        assert observations[:-1] == [None] * (len(observations) - 1)
    assert decoder.stats.bad_total == 0
    assert decoder.stats.detections >= 2


def test_smoke_shortens_max_distance():
    smoke = Smoke(
        cell=(3, 2), start_s=10.0, spread_cells_per_min=0, max_radius_cells=0, range_scale=0.5
    )
    world = World(_room(), victims=[], hazards=[smoke], cell_size_m=2.0)
    perception = WorldPerception(world, SENSOR)
    (clear,) = _wire(perception.messages(_state(world, (3, 2)), t_world_s=5.0))
    (smoky,) = _wire(perception.messages(_state(world, (3, 2)), t_world_s=20.0))
    assert clear.max_distance == 600
    assert smoky.max_distance == 300
    assert max(smoky.distances[:72]) <= 301


def test_position_rounds_to_the_nearest_cell():
    world = World(_room(), victims=[], cell_size_m=2.0)
    perception = WorldPerception(world, SENSOR)
    state = VehicleState(start_cell=(1, 1), position_ned_m=(4.9, 1.2, -1.5), time_boot_s=0.0)
    assert perception.cell_of(state) == (3, 2)


def test_heartbeat_is_an_onboard_controller():
    (hb,) = _wire([heartbeat()])
    assert hb.type == 18 and hb.autopilot == 8 and hb.get_srcComponent() == 191


def test_rate_gate_keeps_the_rate_and_never_bursts():
    gate = RateGate(10.0)
    ticks = [i * 0.02 for i in range(500)]  # 10 s at 50 Hz
    assert sum(gate.due(t) for t in ticks) in (100, 101)
    ms_clock = RateGate(10.0)  # a vehicle clock in whole ms, reported exactly at the rate
    assert all(ms_clock.due(ms / 1000.0) for ms in range(0, 5000, 100))
    coarse = RateGate(10.0)
    # ticks of 0.5 s (far coarser than the period): one message per tick, no catch-up burst
    assert [coarse.due(t * 0.5) for t in range(6)] == [True] * 6
