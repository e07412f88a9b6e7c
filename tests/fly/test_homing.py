"""Homing on the belief: shortest known-free path, no shared cells, no swaps, no wall corners."""

from __future__ import annotations

import numpy as np

from swarmctl.flight.homing import HomeFields, home_moves
from swarmctl.wire.grid import move_allowed


def _corridor() -> np.ndarray:
    free = np.zeros((5, 9), dtype=bool)
    free[1, 1:8] = True  # a corridor along row 1
    free[2:4, 7] = True  # turning north at column 7
    return free


def _fly_home(free, positions, homes, steps=30):
    for _ in range(steps):
        moves = home_moves(free, positions, homes)
        assert len(set(moves.values())) == len(moves)  # never two UAVs in one cell
        for uid, cell in moves.items():
            assert move_allowed(~free, positions[uid], cell)
        positions = moves
        if positions == dict(homes):
            break
    return positions


def test_two_uavs_in_a_convoy_reach_their_homes_without_sharing_a_cell():
    free = _corridor()
    # b leads down the corridor to the far home, a follows into the cells b leaves
    homes = {"a": (1, 2), "b": (1, 1)}
    end = _fly_home(free, {"a": (3, 7), "b": (2, 7)}, homes)
    assert end == homes


def test_homing_follows_known_free_cells_only():
    free = _corridor()
    # the straight line from (3, 7) to (1, 1) crosses unknown cells: the path turns the corner
    first = home_moves(free, {"a": (3, 7)}, {"a": (1, 1)})
    assert first == {"a": (2, 7)}
    # (0, 0) is not known free: no way home from there, so the UAV holds (the caller lands it)
    assert home_moves(free, {"a": (0, 0)}, {"a": (1, 1)}) == {"a": (0, 0)}


def test_a_searching_uav_blocks_the_cell_it_holds():
    free = _corridor()
    moves = home_moves(free, {"a": (1, 4)}, {"a": (1, 1)}, others=frozenset({(1, 3)}))
    assert moves == {"a": (1, 4)}


def test_two_uavs_face_to_face_never_pass_through_each_other():
    """Each one's home lies behind the other in a one-cell corridor: neither moves into the
    other's cell, so they never swap (the caller lands UAVs that cannot get home)."""
    free = _corridor()
    positions = {"a": (1, 3), "b": (1, 4)}
    homes = {"a": (1, 7), "b": (1, 1)}
    assert home_moves(free, positions, homes) == positions


def test_distance_fields_are_reused_while_the_known_cells_stay_the_same():
    free = _corridor()
    fields = HomeFields()
    fields.over(free)
    first = fields.to((1, 1))
    fields.over(free.copy())
    assert fields.to((1, 1)) is first
    wider = free.copy()
    wider[2, 1] = True
    fields.over(wider)
    again = fields.to((1, 1))
    assert again is not first and again[2, 1] == 1
    positions, homes = {"a": (3, 7), "b": (1, 4)}, {"a": (1, 1), "b": (1, 2)}
    assert home_moves(free, positions, homes, fields=fields) == home_moves(free, positions, homes)
