from __future__ import annotations

import pickle
import time

import numpy as np
import pytest

from swarmctl.wire.sensor import SensorModel, observed_cells, scan, visible_free_cells
from swarmctl.world import Collapse, Fire, Smoke, World, generate

SENSOR = SensorModel(range_cells=3, cell_size_m=2.0)


def room() -> np.ndarray:
    """A 9x9 room with an inner wall segment at column 4, rows 2..6."""
    b = np.zeros((9, 9), dtype=bool)
    b[0, :] = b[-1, :] = b[:, 0] = b[:, -1] = True
    b[2:7, 4] = True
    return b


def test_observe_agrees_with_sensor_scan_and_observed_cells():
    w = World(room(), victims=[(4, 2)])
    obs = w.observe((4, 3), 0.0, SENSOR)
    assert obs.scan == scan(w.blocked, (4, 3), SENSOR)
    assert obs.cell == (4, 3)
    free, _ = observed_cells((4, 3), obs.scan, SENSOR, w.shape)
    assert (4, 2) in {tuple(c) for c in free.tolist()}
    assert obs.victims == ((4, 2),)


def test_victim_in_line_of_sight_is_seen_but_not_behind_a_wall():
    w = World(room(), victims=[(4, 6), (4, 1)])
    behind = w.observe((4, 3), 0.0, SENSOR)  # the wall at column 4 hides (4, 6)
    assert behind.victims == ((4, 1),)
    in_sight = w.observe((4, 5), 0.0, SENSOR)
    assert in_sight.victims == ((4, 6),)


def test_smoke_shortens_the_scan_and_fire_blocks_cells_over_time():
    b = room()
    smoke = Smoke(
        (4, 2), start_s=10.0, spread_cells_per_min=0.0, max_radius_cells=0, range_scale=0.5
    )
    fire = Fire((7, 7), start_s=5.0, spread_cells_per_min=0.0, max_radius_cells=0)
    w = World(b, victims=[], hazards=[smoke, fire])
    clear = w.observe((4, 2), 0.0, SENSOR)
    smoky = w.observe((4, 2), 10.0, SENSOR)
    assert w.range_scale_at((4, 2), 10.0) == 0.5
    assert smoky.scan == scan(b, (4, 2), SENSOR, 0.5)
    assert smoky.scan.max_distance_cm == clear.scan.max_distance_cm // 2
    assert not w.blocked_at(4.9)[7, 7] and w.blocked_at(5.0)[7, 7]
    assert w.observe((6, 6), 6.0, SENSOR).scan == scan(w.blocked_at(6.0), (6, 6), SENSOR)
    assert w.observe((6, 6), 6.0, SENSOR) != w.observe((6, 6), 0.0, SENSOR)


def test_observe_is_cached_per_cell_version_and_sensor():
    w = World(generate("roadmap", 3), victims=[(1, 1)], hazards=[Collapse(((1, 3),), at_s=50.0)])
    a = w.observe((1, 1), 0.0, SENSOR)
    assert w.observe((1, 1), 49.0, SENSOR) is a
    assert w.observe((1, 1), 50.0, SENSOR) is not a
    assert w.observe((1, 1), 0.0, SensorModel(range_cells=1)) is not a
    n = 20000
    start = time.perf_counter()
    for _ in range(n):
        w.observe((1, 1), 10.0, SENSOR)
    per_call_us = (time.perf_counter() - start) / n * 1e6
    assert per_call_us < 20  # measured ~1 µs; generous for slow CI machines


def test_a_pickled_world_observes_the_same_without_its_caches():
    w = World(room(), victims=[(4, 1)], hazards=[Smoke((4, 2), 0.0, 30.0, 3, 0.5)])
    first = w.observe((4, 3), 7.0, SENSOR)
    copy = pickle.loads(pickle.dumps(w))
    assert not copy._observations
    assert copy.observe((4, 3), 7.0, SENSOR) == first


def test_blocked_at_combines_walls_and_hazards_read_only():
    b = room()
    w = World(b, victims=[], hazards=[Collapse(((1, 1), (1, 2)), at_s=3.0)])
    assert np.array_equal(w.blocked_at(0.0), b)
    later = w.blocked_at(3.0)
    assert later[1, 1] and later[1, 2] and later[0, 0]
    assert w.blocked_at(9.0) is later
    with pytest.raises(ValueError):
        later[1, 1] = False
    with pytest.raises(ValueError):
        w.blocked[1, 1] = True


def test_reachable_follows_the_map_of_the_time():
    b = np.ones((3, 10), dtype=bool)
    b[1, 1:9] = False
    w = World(b, victims=[], hazards=[Collapse(((1, 5),), at_s=20.0)])
    assert w.reachable([(1, 1)]).sum() == 8
    assert w.reachable([(1, 1)], 20.0).sum() == 4
    assert w.reachable([(1, 1), (1, 8)], 20.0).sum() == 7


@pytest.mark.parametrize("kind", ["maze", "roadmap", "tunnel"])
def test_observable_cells_are_what_the_sensor_can_ever_see(kind):
    blocked = generate(kind, 2)
    start = tuple(int(x) for x in np.argwhere(~blocked)[0])
    w = World(blocked, victims=[])
    for sensor in (SensorModel(range_cells=1), SensorModel(range_cells=2.5, sectors=36)):
        expected = np.zeros_like(blocked)  # per sensor: not the union of both sensors' views
        for r, c in np.argwhere(w.reachable([start])):
            cells = visible_free_cells(blocked, (int(r), int(c)), sensor)
            expected[cells[:, 0], cells[:, 1]] = True
        assert np.array_equal(w.observable_cells([start], sensor), expected)


def test_observable_cells_leave_out_cells_a_hazard_will_block():
    b = np.ones((3, 10), dtype=bool)
    b[1, 1:9] = False
    w = World(b, victims=[], hazards=[Fire((1, 8), 100.0, 1.0, 1)])
    assert w.observable_cells([(1, 1)], SENSOR).sum() == 6


def test_with_victims_shares_the_scans_not_the_victims():
    w = World(room(), victims=[(4, 2)])
    first = w.observe((4, 3), 0.0, SENSOR)
    moved = w.with_victims([(4, 1)])
    other = moved.observe((4, 3), 0.0, SENSOR)
    assert other.scan is first.scan  # one scan per cell for both worlds
    assert first.victims == ((4, 2),) and other.victims == ((4, 1),)
    assert w.observe((4, 3), 0.0, SENSOR).victims == ((4, 2),)
    assert moved.with_victims([]).observe((4, 3), 0.0, SENSOR).victims == ()
