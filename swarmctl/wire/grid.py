"""Grid geometry shared by the world, the planners, the simulator and the controller.

Conventions (one place, so every module agrees):

* A cell is ``(row, col)``; ``blocked`` arrays are ``bool`` of shape ``(rows, cols)``.
* Row grows to the north, column to the east: cell ``(r, c)`` has its centre at
  ``north = r * cell_size_m``, ``east = c * cell_size_m`` in the mission frame.
* The nine actions of the paper (Fig. 2): index 0 is *stay*, 1..8 the eight neighbours
  clockwise from north. Diagonal moves may not cut a blocked corner.
"""

from __future__ import annotations

import math

import numpy as np

Cell = tuple[int, int]

#: (d_row, d_col) of the nine grid actions; index 0 is "stay", then N, NE, E, SE, S, SW, W, NW.
ACTIONS: tuple[Cell, ...] = (
    (0, 0),
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
)
ACTION_NAMES: tuple[str, ...] = ("stay", "N", "NE", "E", "SE", "S", "SW", "W", "NW")
STAY = 0
N_ACTIONS = len(ACTIONS)

_ACTION_INDEX = {delta: i for i, delta in enumerate(ACTIONS)}


def in_bounds(shape: tuple[int, int], cell: Cell) -> bool:
    """True when ``cell`` lies inside a grid of ``shape``."""
    return 0 <= cell[0] < shape[0] and 0 <= cell[1] < shape[1]


def apply_action(cell: Cell, action: int) -> Cell:
    """The cell that ``action`` leads to from ``cell`` (no checks)."""
    dr, dc = ACTIONS[action]
    return (cell[0] + dr, cell[1] + dc)


def action_between(a: Cell, b: Cell) -> int:
    """Index of the action that moves from ``a`` to the neighbouring (or same) cell ``b``."""
    try:
        return _ACTION_INDEX[(b[0] - a[0], b[1] - a[1])]
    except KeyError:
        raise ValueError(f"cells {a} and {b} are not neighbours") from None


def move_allowed(blocked: np.ndarray, cell: Cell, target: Cell) -> bool:
    """A move to a neighbour (or staying) is allowed when the target is free and, for a
    diagonal, both side cells are free: a UAV never cuts a wall corner."""
    if not in_bounds(blocked.shape, target) or blocked[target]:
        return False
    dr, dc = target[0] - cell[0], target[1] - cell[1]
    if abs(dr) > 1 or abs(dc) > 1:
        return False
    if dr != 0 and dc != 0:
        return not blocked[cell[0] + dr, cell[1]] and not blocked[cell[0], cell[1] + dc]
    return True


def allowed_actions(blocked: np.ndarray, cell: Cell) -> list[int]:
    """Indices of the actions allowed from ``cell`` on ``blocked`` (stay is always allowed)."""
    return [a for a in range(N_ACTIONS) if move_allowed(blocked, cell, apply_action(cell, a))]


def cell_to_ned(cell: Cell, cell_size_m: float, origin: Cell = (0, 0)) -> tuple[float, float]:
    """Centre of ``cell`` as (north, east) metres in a local frame whose origin is the centre of
    ``origin`` (each vehicle's local frame is tied to its own start cell)."""
    return ((cell[0] - origin[0]) * cell_size_m, (cell[1] - origin[1]) * cell_size_m)


def ned_to_cell(north_m: float, east_m: float, cell_size_m: float, origin: Cell = (0, 0)) -> Cell:
    """The cell containing a local (north, east) point of a frame centred on ``origin``."""
    return (
        origin[0] + math.floor(north_m / cell_size_m + 0.5),
        origin[1] + math.floor(east_m / cell_size_m + 0.5),
    )
