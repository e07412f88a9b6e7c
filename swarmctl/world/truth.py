"""The truth of one mission: static walls, victims, hazards over time, and what a UAV perceives.

``bench`` and ``sitl_mock`` both ask this class what a UAV sees, so a belief built from bench
observations equals one built from the MAVLink perception of the mock.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from swarmctl.planning.belief import scan_cells
from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.wire.grid import Cell, in_bounds
from swarmctl.wire.sensor import Observation, Scan, SensorModel, scan
from swarmctl.world.hazards import Hazard, HazardSchedule


class World:
    """Walls, victims and hazards of a mission map.

    Args:
        blocked: static walls (True = blocked); copied and made read-only.
        victims: victim cells ``(row, col)``.
        hazards: :class:`~swarmctl.world.hazards.Fire`, ``Smoke`` and ``Collapse`` items.
        cell_size_m: edge of one cell in metres.
    """

    def __init__(
        self,
        blocked: np.ndarray,
        victims: Sequence[Cell],
        hazards: Sequence[Hazard] = (),
        cell_size_m: float = 2.0,
    ) -> None:
        walls = np.array(blocked, dtype=bool, copy=True)
        if walls.ndim != 2 or 0 in walls.shape:
            raise ValueError(f"a map must be a non-empty 2-D array, got shape {walls.shape}")
        if cell_size_m <= 0:
            raise ValueError(f"cell_size_m must be positive, got {cell_size_m}")
        walls.setflags(write=False)
        self.blocked = walls
        self.shape: tuple[int, int] = (int(walls.shape[0]), int(walls.shape[1]))
        self.victims: tuple[Cell, ...] = tuple((int(r), int(c)) for r, c in victims)
        for v in self.victims:
            if not in_bounds(self.shape, v):
                raise ValueError(f"victim {v} is outside the {self.shape[0]}x{self.shape[1]} map")
        self.hazards = HazardSchedule(walls, hazards)
        self._static = not self.hazards.hazards
        self.cell_size_m = float(cell_size_m)
        self._victim_cells = frozenset(self.victims)
        self._blocked_by_version: dict[int, np.ndarray] = {}
        self._walls_by_version: dict[int, bytes] = {}
        #: (map version, sensor, range scale) -> cell -> observation
        self._observations: dict[tuple[int, SensorModel, float], dict[Cell, Observation]] = {}
        #: the last table of _observations used with its key: consecutive calls mostly share
        #: one (always, on a map without hazards), which spares hashing the sensor model
        self._last_table: tuple[int, SensorModel | None, float, dict[Cell, Observation]] = (
            -1,
            None,
            0.0,
            {},
        )
        self._scans: dict[tuple[Cell, int, SensorModel, float], tuple[Scan, frozenset[int]]] = {}

    def __getstate__(self) -> dict[str, object]:
        """Pickle without the caches (bench ships worlds to worker processes)."""
        state = self.__dict__.copy()
        state["_blocked_by_version"] = {}
        state["_walls_by_version"] = {}
        state["_observations"] = {}
        state["_last_table"] = (-1, None, 0.0, {})
        state["_scans"] = {}
        return state

    def with_victims(self, victims: Sequence[Cell]) -> World:
        """The same map and hazards with other victims (a per-run draw). The scans do not
        depend on the victims, so the new world shares this one's scan cache: a bench worker
        drawing victims for every run scans each cell once, as it does with fixed victims."""
        world = World(self.blocked, victims, self.hazards.hazards, self.cell_size_m)
        world._blocked_by_version = self._blocked_by_version
        world._walls_by_version = self._walls_by_version
        world._scans = self._scans
        return world

    def blocked_at(self, t_s: float) -> np.ndarray:
        """Walls, collapsed and burning cells at ``t_s``: one read-only array per map version."""
        if self._static:
            return self.blocked
        return self._blocked_version(self.hazards.version_at(t_s))

    def walls_at(self, t_s: float) -> bytes:
        """:meth:`blocked_at` as flat bytes (``row * cols + col``, 1 = blocked): a driver that
        checks a few cells per step reads a byte faster than a numpy scalar."""
        version = 0 if self._static else self.hazards.version_at(t_s)
        walls = self._walls_by_version.get(version)
        if walls is None:
            walls = self._blocked_version(version).tobytes()
            self._walls_by_version[version] = walls
        return walls

    def _blocked_version(self, version: int) -> np.ndarray:
        cached = self._blocked_by_version.get(version)
        if cached is None:
            if version == 0 and not self.hazards.version_mask(0).any():
                cached = self.blocked
            else:
                cached = self.blocked | self.hazards.version_mask(version)
                cached.setflags(write=False)
            self._blocked_by_version[version] = cached
        return cached

    def range_scale_at(self, cell: Cell, t_s: float) -> float:
        """Sensor range factor at ``cell`` (smoke), 1.0 in clear air."""
        return self.hazards.range_scale_at(cell, t_s)

    def observe(self, cell: Cell, t_s: float, sensor: SensorModel) -> Observation:
        """What a UAV at ``cell`` perceives at ``t_s``: the range scan on the map of that time
        (shortened in smoke) and the victims on the scan's free cells.

        Cached per (cell, map version, sensor, range scale); equal calls return the same object.
        """
        last_version, last_sensor, last_scale, table = self._last_table
        if self._static:  # the hazard queries below would answer (0, 1.0) every time
            if sensor is last_sensor:
                obs = table.get(cell)
                if obs is not None:
                    return obs
            version, scale = 0, 1.0
        else:
            version = self.hazards.version_at(t_s)
            scale = self.hazards.range_scale_at(cell, t_s)
        if sensor is not last_sensor or version != last_version or scale != last_scale:
            table = self._observations.setdefault((version, sensor, scale), {})
            self._last_table = (version, sensor, scale, table)
        obs = table.get(cell)
        if obs is None:
            s, seen = self._scan((cell, version, sensor, scale), self._blocked_version(version))
            cols = self.shape[1]
            victims = tuple(v for v in self.victims if v[0] * cols + v[1] in seen)
            obs = Observation(cell=(int(cell[0]), int(cell[1])), scan=s, victims=victims)
            table[cell] = obs
        return obs

    def _scan(
        self, key: tuple[Cell, int, SensorModel, float], blocked: np.ndarray
    ) -> tuple[Scan, frozenset[int]]:
        """The range scan at ``key``'s cell and the flat indices of the free cells it shows
        (cached, victim-free)."""
        cached = self._scans.get(key)
        if cached is None:
            cell, _, sensor, scale = key
            s = scan(blocked, cell, sensor, scale)
            free, _ = scan_cells((int(cell[0]), int(cell[1])), s, sensor, self.shape)
            cached = (s, frozenset(free))
            self._scans[key] = cached
        return cached

    def reachable(self, starts: Sequence[Cell], t_s: float = 0.0) -> np.ndarray:
        """Cells reachable from any start on the map of ``t_s`` (starts on blocked cells reach
        nothing)."""
        return distance_field(~self.blocked_at(t_s), list(starts)) != UNREACHABLE

    def observable_cells(self, starts: Sequence[Cell], sensor: SensorModel) -> np.ndarray:
        """Free cells the fleet can see and count on: what "whole map explored" means.

        These are the cells reachable from the starts at t=0 that no hazard ever blocks (fire
        only grows and collapses stay, so a burnt or collapsed cell could never be "known
        free" for good; without hazards this is exactly the t=0 reachable set).

        A ray enters cells through their faces and stops at the first wall, so every free cell
        it shows is joined to the UAV by free, edge-adjacent cells; the cells any sensor sees
        from the reachable cells are therefore exactly the reachable cells, whatever ``sensor``
        is (a test checks this on generated maps).
        """
        del sensor  # see docstring: the visible set does not depend on the sensor
        ever_blocked = self.hazards.version_mask(self.hazards.n_versions - 1)
        return self.reachable(starts, 0.0) & ~ever_blocked
