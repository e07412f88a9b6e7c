"""Perception decoding: OBSTACLE_DISTANCE / LANDING_TARGET packed by pymavlink -> Observation."""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.flight.perception import PerceptionDecoder
from swarmctl.wire.grid import cell_to_ned
from swarmctl.wire.sensor import SensorModel, observed_cells, scan

MODEL = SensorModel(range_cells=2, cell_size_m=2.0)
SHAPE = (8, 10)


def _blocked() -> np.ndarray:
    blocked = np.zeros(SHAPE, dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    blocked[3, 4] = True
    return blocked


def _wire(msg):
    """Pack and re-parse as a real receiver would."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=191)
    return mav.parse_char(msg.pack(mav))


def _obstacle(distances, max_cm, time_usec=1000, frame=1, increment_f=None, offset=None):
    padded = list(distances) + [65535] * (72 - len(distances))
    return _wire(
        mavlink.MAVLink_obstacle_distance_message(
            time_usec,
            0,
            padded,
            0,
            MODEL.min_distance_cm,
            max_cm,
            MODEL.increment_deg if increment_f is None else increment_f,
            MODEL.angle_offset_deg if offset is None else offset,
            frame,
        )
    )


def _target(north, east, time_usec=1000, frame=1, valid=1):
    return _wire(
        mavlink.MAVLink_landing_target_message(
            time_usec, 0, frame, 0, 0, 0, 0, 0, north, east, -1.5, [1, 0, 0, 0], 3, valid
        )
    )


def test_scan_round_trips_through_mavlink_and_integrates_like_bench():
    blocked, cell = _blocked(), (3, 3)
    truth = scan(blocked, cell, MODEL)
    decoder = PerceptionDecoder("uav1", (1, 1), MODEL, SHAPE)
    obs = decoder.feed(_obstacle(truth.distances_cm, truth.max_distance_cm), cell)
    assert obs is not None and obs.scan == truth and obs.cell == cell
    free_a, blk_a = observed_cells(cell, obs.scan, MODEL, SHAPE)
    free_b, blk_b = observed_cells(cell, truth, MODEL, SHAPE)
    assert np.array_equal(free_a, free_b) and np.array_equal(blk_a, blk_b)
    assert [3, 4] in blk_a.tolist()


def test_landing_targets_with_the_scan_time_become_victims_in_grid_cells():
    start = (1, 1)
    decoder = PerceptionDecoder("uav1", start, MODEL, SHAPE)
    north, east = cell_to_ned((2, 5), MODEL.cell_size_m, origin=start)
    assert decoder.feed(_target(north + 0.4, east - 0.3, time_usec=5000), (2, 4)) is None
    truth = scan(_blocked(), (2, 4), MODEL)
    obs = decoder.feed(_obstacle(truth.distances_cm, truth.max_distance_cm, 5000), (2, 4))
    assert obs is not None and obs.victims == ((2, 5),)
    # a detection belonging to an older scan is not attached to a newer one
    decoder.feed(_target(north, east, time_usec=6000), (2, 4))
    obs = decoder.feed(_obstacle(truth.distances_cm, truth.max_distance_cm, 7000), (2, 4))
    assert obs is not None and obs.victims == ()


def test_bad_packets_are_counted_and_reported_once_per_reason():
    reports: list[tuple[str, str]] = []
    decoder = PerceptionDecoder(
        "uav2", (1, 1), MODEL, SHAPE, on_bad=lambda r, d: reports.append((r, d))
    )
    good = scan(_blocked(), (3, 3), MODEL)
    d, m = good.distances_cm, good.max_distance_cm
    for _ in range(3):
        assert decoder.feed(_obstacle(d, m, frame=12), (3, 3)) is None
    assert decoder.feed(_obstacle(d, m, increment_f=10.0), (3, 3)) is None
    assert decoder.feed(_obstacle(d, m, offset=0.0), (3, 3)) is None
    assert decoder.feed(_obstacle(d, 0), (3, 3)) is None
    assert decoder.feed(_target(0, 0, valid=0), (3, 3)) is None
    assert decoder.feed(_target(500.0, 0), (3, 3)) is None
    assert decoder.stats.bad == {
        "frame": 3,
        "sectors": 1,
        "angle_offset": 1,
        "units": 1,
        "position_valid": 1,
        "outside": 1,
    }
    assert [r for r, _ in reports] == list(decoder.stats.bad)
    assert all(d.startswith("uav2: ") for _, d in reports)
    assert decoder.stats.scans == 0


def test_a_longer_range_lidar_is_clipped_to_the_sensor_model():
    blocked, cell = _blocked(), (3, 3)
    truth = scan(blocked, cell, MODEL)
    # the same surroundings seen by a 20 m lidar: far walls beyond the model range
    far = [d if d <= truth.max_distance_cm else 1500 for d in truth.distances_cm]
    obs = PerceptionDecoder("uav1", (1, 1), MODEL, SHAPE).feed(_obstacle(far, 2000), cell)
    assert obs is not None and obs.scan.max_distance_cm == truth.max_distance_cm
    seen = observed_cells(cell, obs.scan, MODEL, SHAPE)[0]
    assert np.array_equal(seen, observed_cells(cell, truth, MODEL, SHAPE)[0])
