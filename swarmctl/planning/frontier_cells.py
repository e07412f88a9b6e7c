"""Frontier cells (Eq. 23): unknown cells that share an edge with a known-free cell.

"Bordering" is read as edge-adjacent (4-neighbourhood): sensor rays enter cells through their
faces, so an unknown cell touching known-free space only at a corner, between two walls, can
never be seen from there and is not a frontier. The set is maintained incrementally: only the
cells whose state changed and their edge neighbours are re-examined.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from swarmctl.planning.paths import GridGraph

UNKNOWN = 0
FREE = 1
BLOCKED = 2


class FrontierSet:
    """The frontier of a belief byte map (``UNKNOWN``/``FREE``/``BLOCKED`` per flat cell)."""

    def __init__(self, graph: GridGraph, cells: bytearray) -> None:
        self._faces = graph.faces
        self._cells = cells
        self.cells: set[int] = set()

    def update(self, changed: Iterable[int]) -> None:
        """Re-examine ``changed`` cells and their edge neighbours after a belief update.

        Each cell is examined once, at its first mention (a scan changes a patch of adjacent
        cells, so most are mentioned several times): the answers depend on the final bytes
        only, and the set sees the same additions and removals in the same order."""
        faces = self._faces
        cells = self._cells
        front = self.cells
        add, discard = front.add, front.discard
        examined: set[int] = set()
        for x in changed:
            for y in (x, *faces[x]):
                if y in examined:
                    continue
                examined.add(y)
                if cells[y] == UNKNOWN:
                    for z in faces[y]:
                        if cells[z] == FREE:
                            add(y)
                            break
                    else:
                        discard(y)
                else:
                    discard(y)


def frontier_mask(state: np.ndarray) -> np.ndarray:
    """Reference whole-grid form of Eq. 23 on a ``(rows, cols)`` state array (tests, views)."""
    free = state == FREE
    near = np.zeros_like(free)
    near[1:, :] |= free[:-1, :]
    near[:-1, :] |= free[1:, :]
    near[:, 1:] |= free[:, :-1]
    near[:, :-1] |= free[:, 1:]
    return (state == UNKNOWN) & near
