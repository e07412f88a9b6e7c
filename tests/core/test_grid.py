import numpy as np
import pytest

from swarmctl.wire import grid


def test_actions_are_stay_then_eight_neighbours_clockwise_from_north():
    assert grid.ACTIONS[grid.STAY] == (0, 0)
    assert len(set(grid.ACTIONS)) == 9
    # north is +row, east is +col
    assert grid.ACTIONS[1] == (1, 0) and grid.ACTIONS[3] == (0, 1)
    for i, delta in enumerate(grid.ACTIONS):
        assert grid.action_between((5, 5), (5 + delta[0], 5 + delta[1])) == i


def test_action_between_rejects_non_neighbours():
    with pytest.raises(ValueError):
        grid.action_between((0, 0), (2, 0))


def test_diagonal_move_may_not_cut_a_wall_corner():
    blocked = np.zeros((3, 3), dtype=bool)
    assert grid.move_allowed(blocked, (1, 1), (2, 2))
    blocked[2, 1] = True
    assert not grid.move_allowed(blocked, (1, 1), (2, 2))
    assert grid.move_allowed(blocked, (1, 1), (1, 2))
    assert not grid.move_allowed(blocked, (1, 1), (2, 1))
    assert not grid.move_allowed(blocked, (0, 0), (-1, 0))


def test_allowed_actions_always_include_stay():
    blocked = np.ones((3, 3), dtype=bool)
    blocked[1, 1] = False
    assert grid.allowed_actions(blocked, (1, 1)) == [grid.STAY]


def test_ned_round_trip_in_a_frame_tied_to_the_start_cell():
    start = (4, 7)
    for cell in [(4, 7), (0, 0), (10, 3), (5, 8)]:
        north, east = grid.cell_to_ned(cell, 2.0, origin=start)
        assert grid.ned_to_cell(north, east, 2.0, origin=start) == cell
        # anywhere inside the cell maps back to it
        assert grid.ned_to_cell(north + 0.99, east - 0.99, 2.0, origin=start) == cell
    assert grid.cell_to_ned((5, 7), 2.0, origin=start) == (2.0, 0.0)
