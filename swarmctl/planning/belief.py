"""The fleet's shared occupancy belief (the command-centre map of the paper, 5.1).

Built only from :class:`~swarmctl.wire.sensor.Observation` scans, with the same inverse sensor model
in bench and in fly, so both drivers hold the same map. The latest observation of a cell wins
(a collapse turns a known-free cell blocked). Which cells a (cell, scan) pair shows is computed
once and cached, since UAVs revisit cells and bench runs repeat the same scans.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from swarmctl.planning.frontier_cells import BLOCKED, FREE, UNKNOWN, FrontierSet
from swarmctl.planning.paths import PathFinder, grid_graph
from swarmctl.wire.grid import Cell
from swarmctl.wire.sensor import Observation, Scan, SensorModel, observed_cell_lists

__all__ = ["BLOCKED", "FREE", "UNKNOWN", "BeliefMap"]

_APPLIED_LIMIT = 1 << 12


@lru_cache(maxsize=1 << 16)
def scan_cells(
    cell: Cell, scan: Scan, sensor: SensorModel, shape: tuple[int, int]
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Flat indices (``row * cols + col``, ascending) of the cells a scan shows free and
    blocked. Cached: bench's World asks it which cells a new scan shows (for the victims in
    them) just before the belief integrates the same scan."""
    free, blocked = observed_cell_lists(cell, scan, sensor, shape)
    cols = shape[1]
    return (
        tuple(int(r) * cols + int(c) for r, c in free),
        tuple(int(r) * cols + int(c) for r, c in blocked),
    )


class BeliefMap:
    """Per-cell ``UNKNOWN``/``FREE``/``BLOCKED`` plus the incrementally maintained frontier.

    ``cells`` is the flat byte map (fast scalar access for the planners), ``state`` a read-only
    ``(rows, cols)`` numpy view of the same memory. ``version`` grows with every change.
    """

    def __init__(self, shape: tuple[int, int], sensor: SensorModel) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.sensor = sensor
        self.graph = grid_graph(self.shape)
        self.cells = bytearray(self.graph.size)
        state = np.frombuffer(self.cells, dtype=np.uint8).reshape(self.shape)
        state.setflags(write=False)
        self.state = state
        self.frontier = FrontierSet(self.graph, self.cells)
        #: nearest-frontier searches on the known-free cells (trees cached per version)
        self.paths = PathFinder(self.graph, self.cells, FREE)
        self.free_count = 0
        self.version = 0
        #: known-free cells that turned blocked so far (a collapse, a wall seen again): while it
        #: stays the same, the known-free cells only grow
        self.closed = 0
        #: id(observation) -> (observation, free, blocked, version after its last integration
        #: or -1 where free and blocked overlap). Drivers hand the same cached Observation
        #: object again and again (bench's World): hashing its 72-ray scan for the shared cache
        #: costs more than the rest of an integration, and integrating it again while nothing
        #: changed since (same version) changes nothing. The entry holds the object, so its id
        #: cannot be reused while the entry lives.
        self._applied: dict[int, tuple[Observation, tuple[int, ...], tuple[int, ...], int]] = {}
        #: cell -> version at its last :meth:`blacklist_unobservable` (same version: same
        #: frontier, and the blacklist only grows, so a repeat adds nothing)
        self._blacklisted_at: dict[Cell, int] = {}
        #: frontier cells found unobservable (reached their approach cell, still unknown) or
        #: whose route hit an unseen wall: the shared unreachable-frontier blacklist.
        self.blacklist: set[int] = set()
        self._framed: tuple[tuple[int, int], np.ndarray] | None = None  # see unknown_framed

    def integrate(self, observation: Observation) -> list[int]:
        """Apply one scan; returns the flat cells whose state changed."""
        known = self._applied.get(id(observation))
        if known is not None and known[0] is observation:
            if known[3] == self.version:
                return []
            _, free, blocked, settled = known
            flips = settled < 0
        else:
            free, blocked = scan_cells(observation.cell, observation.scan, self.sensor, self.shape)
            # a cell both free and blocked flips at every integration: never a no-op
            flips = not set(free).isdisjoint(blocked)
            if len(self._applied) >= _APPLIED_LIMIT:  # fly: a new object per scan
                self._applied.clear()
        cells = self.cells
        changed: list[int] = []
        for i in free:
            if cells[i] != FREE:
                cells[i] = FREE
                changed.append(i)
        opened = len(changed)
        self.free_count += opened
        closed = []  # known-free cells turned blocked
        for i in blocked:
            old = cells[i]
            if old != BLOCKED:
                if old == FREE:
                    closed.append(i)
                cells[i] = BLOCKED
                changed.append(i)
        if changed:
            self.version += 1
            self.frontier.update(changed)
        if opened or closed:
            self.free_count -= len(closed)
            self.closed += len(closed)
            # paths run on the known-free cells only: an unknown cell seen blocked moves none
            self.paths.changed(changed[:opened] + closed if closed else changed[:opened])
        self._applied[id(observation)] = (observation, free, blocked, -1 if flips else self.version)
        return changed

    def perceive(self, observations: list[Observation], cells: list[Cell]) -> None:
        """A joint step's perception, in fleet order: :meth:`integrate` each observation, then
        :meth:`blacklist_unobservable` at the cell its UAV is in. The calls the two caches
        answer with nothing (same observation or cell, same version) are not made: that is
        most UAVs at most steps."""
        applied, blacklisted_at = self._applied, self._blacklisted_at
        for obs, cell in zip(observations, cells, strict=True):
            known = applied.get(id(obs))  # integrate's own test for a repeat changing nothing
            if known is None or known[0] is not obs or known[3] != self.version:
                self.integrate(obs)
            if blacklisted_at.get(cell) != self.version:
                self.blacklist_unobservable(cell)

    def blacklist_unobservable(self, cell: Cell) -> None:
        """After integrating the scan taken at ``cell``: any frontier bordering ``cell`` is still
        unknown although a UAV stands next to it (smoke, too short a range), so it is
        blacklisted rather than chased forever."""
        if self._blacklisted_at.get(cell) == self.version:
            return
        self._blacklisted_at[cell] = self.version
        front = self.frontier.cells
        for f in self.graph.faces[self.graph.index(cell)]:
            if f in front:
                self.blacklist.add(f)

    def unknown_framed(self, radius: int) -> np.ndarray:
        """``(rows + 2 radius, cols + 2 radius)`` bool, read-only: the unknown cells, in a frame
        of ``radius`` cells counted known. Cached per version: every UAV that picks a target
        in one joint step scores its candidates on the same map, and building the frame costs
        more than scoring a dozen candidates."""
        key = (self.version, radius)
        if self._framed is None or self._framed[0] != key:
            rows, cols = self.shape
            framed = np.zeros((rows + 2 * radius, cols + 2 * radius), dtype=bool)
            framed[radius : radius + rows, radius : radius + cols] = self.state == UNKNOWN
            framed.setflags(write=False)
            self._framed = (key, framed)
        return self._framed[1]

    @property
    def frontier_key(self) -> tuple[int, int]:
        """Changes whenever the frontier less the blacklist or the known-free cells may have
        (every change of the map bumps ``version``, and the blacklist only grows): the
        ``goals_key`` of the planners' frontier searches."""
        return (self.version, len(self.blacklist))

    def is_free(self, cell: Cell) -> bool:
        return self.cells[self.graph.index(cell)] == FREE

    def move_allowed(self, a: Cell, b: Cell) -> bool:
        """A move (or hold) to neighbour ``b`` is admissible on the belief: ``b`` known free and,
        for a diagonal, both side cells known free (unknown corners are not cut either)."""
        rows, cols = self.shape
        br, bc = b
        if not (0 <= br < rows and 0 <= bc < cols):
            return False
        ar, ac = a
        dr, dc = br - ar, bc - ac
        if not (-1 <= dr <= 1 and -1 <= dc <= 1):
            return False
        cells = self.cells
        if cells[br * cols + bc] != FREE:
            return False
        if dr and dc:
            return cells[br * cols + ac] == FREE and cells[ar * cols + bc] == FREE
        return True

    def frontier_cells(self) -> np.ndarray:
        """Frontier cells as a sorted ``(n, 2)`` int array."""
        idx = np.array(sorted(self.frontier.cells), dtype=np.int64)
        return (
            np.stack(np.divmod(idx, self.shape[1]), axis=1)
            if idx.size
            else np.zeros((0, 2), np.int64)
        )

    def to_rows(self) -> list[str]:
        """Row strings (row 0 first): ``?`` unknown, ``.`` free, ``#`` blocked (events.jsonl)."""
        chars = np.array(["?", ".", "#"])[self.state]
        return ["".join(r) for r in chars]
