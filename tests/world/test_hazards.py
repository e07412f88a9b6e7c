from __future__ import annotations

import math

import numpy as np
import pytest

from swarmctl.world import Collapse, Fire, HazardSchedule, Smoke


def corridor(length: int = 20) -> np.ndarray:
    """A one-cell corridor along row 1, walls elsewhere."""
    walls = np.ones((3, length), dtype=bool)
    walls[1, 1:-1] = False
    return walls


def test_fire_spreads_one_cell_per_interval_and_stops_at_max_radius():
    walls = corridor()
    fire = Fire(cell=(1, 10), start_s=30.0, spread_cells_per_min=2.0, max_radius_cells=3)
    h = HazardSchedule(walls, [fire])
    assert not h.blocked_at(29.99).any()
    assert np.argwhere(h.blocked_at(30.0)).tolist() == [[1, 10]]
    # 2 cells per minute: radius 1 at 60 s, 2 at 90 s, 3 at 120 s, never more
    for t, radius in [(59.9, 0), (60.0, 1), (89.9, 1), (90.0, 2), (120.0, 3), (1e6, 3)]:
        burning = h.blocked_at(t)
        assert burning.sum() == 2 * radius + 1, t
        assert burning[1, 10 - radius] and burning[1, 10 + radius]


def test_fire_spreads_by_graph_distance_not_through_walls():
    walls = np.ones((7, 7), dtype=bool)
    walls[1, 1:6] = False  # south corridor
    walls[1:6, 5] = False  # east leg
    walls[5, 1:6] = False  # north corridor: (5, 1) is 2 rows from (1, 1) but 12 steps away
    h = HazardSchedule(walls, [Fire((1, 1), 0.0, 60.0, 6)])
    late = h.blocked_at(1e6)
    assert late[1, 5] and late[3, 5] and not late[5, 1]


def test_collapse_blocks_its_cells_at_its_time_and_stays():
    walls = corridor()
    h = HazardSchedule(walls, [Collapse(cells=((1, 4), (1, 5)), at_s=100.0)])
    assert not h.blocked_at(99.0).any()
    assert np.argwhere(h.blocked_at(100.0)).tolist() == [[1, 4], [1, 5]]
    assert h.blocked_at(5000.0)[1, 4]


def test_smoke_scales_range_inside_only_and_overlaps_take_the_smallest():
    walls = corridor()
    light = Smoke(
        (1, 5), start_s=0.0, spread_cells_per_min=60.0, max_radius_cells=2, range_scale=0.8
    )
    thick = Smoke(
        (1, 8), start_s=10.0, spread_cells_per_min=0.0, max_radius_cells=0, range_scale=0.4
    )
    h = HazardSchedule(walls, [light, thick])
    assert h.range_scale_at((1, 5), 0.0) == 0.8
    assert h.range_scale_at((1, 6), 0.5) == 1.0  # radius 1 only at 1 s
    assert h.range_scale_at((1, 7), 2.0) == 0.8
    assert h.range_scale_at((1, 8), 9.0) == 1.0
    assert h.range_scale_at((1, 8), 10.0) == 0.4
    assert h.range_scale_at((1, 12), 100.0) == 1.0
    assert not h.blocked_at(100.0).any()  # smoke never blocks
    assert h.n_versions == 1


def test_version_changes_exactly_when_the_map_changes():
    walls = corridor()
    walls[1, 1:4] = True  # corridor starts at column 4: a fire at (1, 5) soon hits the end
    fire = Fire((1, 5), start_s=0.0, spread_cells_per_min=60.0, max_radius_cells=4)
    collapse = Collapse(cells=((1, 6),), at_s=2.0)  # (1, 6) already burns since 1 s
    h = HazardSchedule(walls, [fire, collapse])
    # radius 0..4 at 0..4 s; radius 2 still adds (1, 7); radius 3 adds (1, 8); radius 4 (1, 9)
    assert h.change_times_s == (0.0, 1.0, 2.0, 3.0, 4.0)
    h2 = HazardSchedule(walls, [Fire((1, 5), 0.0, 60.0, 4), Collapse(((1, 4),), 0.5)])
    assert h2.change_times_s == (0.0, 0.5, 1.0, 2.0, 3.0, 4.0)
    h3 = HazardSchedule(walls, [Fire((1, 5), 0.0, 60.0, 2), Collapse(((1, 4),), 1.5)])
    assert h3.change_times_s == (0.0, 1.0, 2.0)  # (1, 4) burns at 1 s, the collapse adds nothing
    pocket = np.ones((3, 8), dtype=bool)
    pocket[1, 4:6] = False
    h4 = HazardSchedule(pocket, [Fire((1, 5), 0.0, 60.0, 4)])
    assert h4.change_times_s == (0.0, 1.0)  # radius 2..4 reach no new cell
    assert h4.version_at(10.0) == 2
    versions = [h.version_at(t / 10) for t in range(-10, 60)]
    assert versions == sorted(versions)
    masks = {}
    for t in np.linspace(-1.0, 6.0, 71):
        v = h.version_at(float(t))
        m = h.blocked_at(float(t))
        assert masks.setdefault(v, m) is m  # one array per version
    arrays = list(masks.values())
    assert all(not np.array_equal(a, b) for a, b in zip(arrays, arrays[1:], strict=False))
    assert h.next_change_after(2.5) == 3.0 and h.next_change_after(4.0) == math.inf


def test_masks_are_read_only_and_bad_hazards_are_rejected():
    walls = corridor()
    h = HazardSchedule(walls, [Fire((1, 3), 0.0, 1.0, 1)])
    with pytest.raises(ValueError):
        h.blocked_at(10.0)[1, 3] = False
    with pytest.raises(ValueError, match="not a free cell"):
        HazardSchedule(walls, [Fire((0, 3), 0.0, 1.0, 1)])
    with pytest.raises(ValueError, match="outside the map"):
        HazardSchedule(walls, [Collapse(((5, 5),), 1.0)])
    with pytest.raises(ValueError, match="range_scale"):
        HazardSchedule(walls, [Smoke((1, 3), 0.0, 1.0, 1, 0.0)])
