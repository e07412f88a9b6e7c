"""Shortest paths on the 8-connected grid without corner cutting (Dijkstra of Eq. 1 with unit
step costs, i.e. breadth-first search, since every move is one step of the mission clock)."""

from __future__ import annotations

from collections import deque

import numpy as np

from swarmctl.grid import ACTIONS, Cell

UNREACHABLE = -1


def distance_field(passable: np.ndarray, sources: list[Cell] | tuple[Cell, ...]) -> np.ndarray:
    """Steps from the nearest source to every cell (``UNREACHABLE`` where none reaches).

    ``passable`` is a bool array; a diagonal step needs both side cells passable.
    """
    rows, cols = passable.shape
    dist = np.full(passable.shape, UNREACHABLE, dtype=np.int32)
    queue: deque[Cell] = deque()
    for cell in sources:
        if passable[cell] and dist[cell] == UNREACHABLE:
            dist[cell] = 0
            queue.append(cell)
    moves = ACTIONS[1:]
    while queue:
        r, c = queue.popleft()
        d = dist[r, c] + 1
        for dr, dc in moves:
            nr, nc = r + dr, c + dc
            if not (0 <= nr < rows and 0 <= nc < cols) or not passable[nr, nc]:
                continue
            if dist[nr, nc] != UNREACHABLE:
                continue
            if dr and dc and not (passable[r + dr, c] and passable[r, c + dc]):
                continue
            dist[nr, nc] = d
            queue.append((nr, nc))
    return dist
