import numpy as np
import pytest

from swarmctl.wire import sensor


def _corridor() -> np.ndarray:
    blocked = np.ones((7, 9), dtype=bool)
    blocked[3, 1:8] = False  # a 1-cell corridor running east-west
    blocked[2:5, 4] = False  # and a crossing
    return blocked


@pytest.mark.parametrize("range_cells", [1, 2, 3])
def test_observed_cells_inverts_the_scan_exactly(range_cells):
    rng = np.random.default_rng(range_cells)
    blocked = rng.random((15, 15)) < 0.3
    model = sensor.SensorModel(range_cells=range_cells, cell_size_m=2.0)
    for cell in zip(*np.nonzero(~blocked), strict=True):
        cell = (int(cell[0]), int(cell[1]))
        free, walls = sensor.observed_cells(
            cell, sensor.scan(blocked, cell, model), model, blocked.shape
        )
        assert not blocked[free[:, 0], free[:, 1]].any()
        assert blocked[walls[:, 0], walls[:, 1]].all()
        assert tuple(cell) in set(map(tuple, free.tolist()))


def test_radius_one_sees_the_eight_neighbours_in_open_space():
    blocked = np.zeros((5, 5), dtype=bool)
    model = sensor.SensorModel(range_cells=1)
    free, walls = sensor.observed_cells((2, 2), sensor.scan(blocked, (2, 2), model), model, (5, 5))
    assert {tuple(c) for c in free.tolist()} == {(r, c) for r in (1, 2, 3) for c in (1, 2, 3)}
    assert walls.size == 0


def test_walls_block_line_of_sight():
    blocked = _corridor()
    model = sensor.SensorModel(range_cells=3)
    free, walls = sensor.observed_cells(
        (3, 2), sensor.scan(blocked, (3, 2), model), model, blocked.shape
    )
    free = {tuple(c) for c in free.tolist()}
    assert (3, 5) in free  # straight down the corridor
    assert (1, 4) not in free  # round the corner: hidden
    assert (2, 2) in {tuple(c) for c in walls.tolist()}


def test_map_edge_is_a_wall_and_no_obstacle_is_max_plus_one():
    blocked = np.zeros((3, 3), dtype=bool)
    model = sensor.SensorModel(range_cells=1, cell_size_m=2.0)
    s = sensor.scan(blocked, (1, 1), model)
    assert s.max_distance_cm == 200
    assert set(s.distances_cm) == {201}
    s_edge = sensor.scan(blocked, (0, 1), model)
    assert min(s_edge.distances_cm) == 100  # the border half a cell south


def test_smoke_shortens_the_range():
    blocked = np.zeros((9, 9), dtype=bool)
    model = sensor.SensorModel(range_cells=3)
    clear = sensor.visible_free_cells(blocked, (4, 4), model)
    smoky = sensor.visible_free_cells(blocked, (4, 4), model, range_scale=0.4)
    assert len(smoky) < len(clear)
    assert sensor.scan(blocked, (4, 4), model, 0.4).max_distance_cm == 240


def test_real_lidar_distance_inside_a_wall_cell_marks_that_cell():
    model = sensor.SensorModel(range_cells=2, cell_size_m=2.0)
    blocked = np.zeros((5, 5), dtype=bool)
    blocked[4, :] = True  # a wall two cells north
    exact = sensor.scan(blocked, (2, 2), model)
    noisy = sensor.Scan(
        tuple(d + 7 if d <= exact.max_distance_cm else d for d in exact.distances_cm),
        exact.max_distance_cm,
    )
    a = sensor.observed_cells((2, 2), exact, model, blocked.shape)
    b = sensor.observed_cells((2, 2), noisy, model, blocked.shape)
    assert {tuple(c) for c in a[1].tolist()} == {tuple(c) for c in b[1].tolist()}


def test_unknown_sectors_observe_nothing_and_bad_sector_count_is_rejected():
    model = sensor.SensorModel(range_cells=1)
    unknown = sensor.Scan((65535,) * model.sectors, 200)
    free, walls = sensor.observed_cells((1, 1), unknown, model, (3, 3))
    assert free.tolist() == [[1, 1]] and walls.size == 0
    with pytest.raises(ValueError):
        sensor.observed_cells((1, 1), sensor.Scan((201,) * 10, 200), model, (3, 3))
    with pytest.raises(ValueError):
        sensor.SensorModel(sectors=73)
