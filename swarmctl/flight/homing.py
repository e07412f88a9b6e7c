"""Bringing UAVs home along known-free cells, never the autopilot's straight-line RTL.

In a tunnel the straight line home crosses walls, so a UAV that leaves the search (mission done,
battery low) flies a shortest path on the fleet's **belief** (cells known free) to its start cell,
one neighbour cell per joint step like the search. Several UAVs homing at once move in order of
remaining distance and never end a step in a cell another UAV occupies or has claimed, nor swap
through each other; a UAV that cannot move holds.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.wire.grid import ACTIONS, Cell, in_bounds, move_allowed


def home_moves(
    known_free: np.ndarray,
    positions: Mapping[str, Cell],
    homes: Mapping[str, Cell],
    others: frozenset[Cell] = frozenset(),
    fields: HomeFields | None = None,
) -> dict[str, Cell]:
    """Next cell of each homing UAV (its own cell when it holds or is home).

    Args:
        known_free: bool array, True where the belief knows the cell is free.
        positions: current cell of every homing UAV.
        homes: start cell of every homing UAV.
        others: cells occupied or claimed by UAVs that are not homing (still searching).
        fields: the distance fields of earlier steps, reused while ``known_free`` is the same.

    A UAV whose home is not reachable on known-free cells holds (the caller lands it).
    """
    fields = fields or HomeFields()
    fields.over(known_free)
    dist_to = {uid: fields.to(homes[uid]) for uid in positions}
    order = sorted(positions, key=lambda uid: (_remaining(dist_to[uid], positions[uid]), uid))
    # a UAV moves only into a cell nobody holds or has claimed, so no two swap cells
    claimed: set[Cell] = set(others) | set(positions.values())
    moves: dict[str, Cell] = {}
    blocked = ~known_free
    for uid in order:
        here = positions[uid]
        dist = dist_to[uid]
        best = here
        if _remaining(dist, here) > 0:
            for dr, dc in ACTIONS[1:]:
                nxt = (here[0] + dr, here[1] + dc)
                if not in_bounds(dist.shape, nxt) or dist[nxt] == UNREACHABLE:
                    continue
                if nxt in claimed:
                    continue
                if not move_allowed(blocked, here, nxt):
                    continue
                if dist[nxt] < dist[best]:
                    best = nxt
        moves[uid] = best
        if best != here:
            claimed.discard(here)
            claimed.add(best)
    return moves


class HomeFields:
    """Distance fields to home cells over the known-free cells, kept while those cells stay the
    same (the belief seldom changes on the way home, over cells already explored). Built anew
    each joint step, the 250 fields of a 250-UAV homecoming held the loop, and every setpoint
    stream with it, for 0.2-0.5 s per step (``benchmarks/bench_fleet.py``)."""

    def __init__(self) -> None:
        self._known_free = np.zeros((0, 0), dtype=bool)
        self._key = b""
        self._fields: dict[Cell, np.ndarray] = {}

    def over(self, known_free: np.ndarray) -> None:
        """The known-free cells of this step (once per step: comparing them is the cost)."""
        key = known_free.tobytes()
        if key != self._key or known_free.shape != self._known_free.shape:
            self._known_free, self._key, self._fields = known_free.copy(), key, {}

    def to(self, home: Cell) -> np.ndarray:
        """The distance field to ``home`` over the cells given to :meth:`over`."""
        field = self._fields.get(home)
        if field is None:
            field = self._fields[home] = _field(self._known_free, home)
        return field


def _field(known_free: np.ndarray, home: Cell) -> np.ndarray:
    passable = known_free.copy()
    passable[home] = True
    return distance_field(passable, [home])


def _remaining(dist: np.ndarray, cell: Cell) -> int:
    return int(dist[cell]) if in_bounds(dist.shape, cell) else UNREACHABLE
