"""Hazards that change the tunnel over mission time (seconds): fire, smoke and collapses.

Fire and smoke spread from a seat over free cells by graph distance (8-connected moves without
corner cutting, measured on the static walls), one cell of radius every
``60 / spread_cells_per_min`` seconds after ``start_s``, up to ``max_radius_cells``. Burning and
collapsed cells are no-fly (blocked); smoke leaves cells free but scales the sensor range.

Everything that depends on time is precomputed once: the map only changes at finitely many
instants, so :class:`HazardSchedule` keeps one mask per *version* and answers each query with a
binary search.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.wire.grid import Cell, in_bounds


@dataclass(frozen=True)
class Fire:
    """A fire: burning cells are blocked. ``spread_cells_per_min`` 0 keeps it at its seat."""

    cell: Cell
    start_s: float
    spread_cells_per_min: float
    max_radius_cells: int


@dataclass(frozen=True)
class Smoke:
    """Smoke: cells inside it shorten the sensor range by ``range_scale`` in (0, 1]."""

    cell: Cell
    start_s: float
    spread_cells_per_min: float
    max_radius_cells: int
    range_scale: float


@dataclass(frozen=True)
class Collapse:
    """A collapse: ``cells`` become blocked at ``at_s`` and stay blocked."""

    cells: tuple[Cell, ...]
    at_s: float


Hazard = Fire | Smoke | Collapse


def _radius_thresholds(start_s: float, spread_cells_per_min: float, max_radius: int) -> list[float]:
    """Time at which each radius 0..max is reached (radius k at ``start + 60 k / spread``)."""
    if spread_cells_per_min <= 0:
        return [start_s]
    step_s = 60.0 / spread_cells_per_min
    return [start_s + k * step_s for k in range(max_radius + 1)]


class _Spread:
    """A spreading hazard's graph distances from its seat and its radius schedule."""

    def __init__(self, walls: np.ndarray, hazard: Fire | Smoke) -> None:
        if not in_bounds(walls.shape, hazard.cell) or walls[hazard.cell]:
            raise ValueError(f"hazard seat {hazard.cell} is not a free cell of the map")
        if hazard.max_radius_cells < 0 or hazard.spread_cells_per_min < 0:
            raise ValueError("hazard spread rate and max radius must not be negative")
        self.dist = distance_field(~walls, [hazard.cell])
        self.thresholds = _radius_thresholds(
            hazard.start_s, hazard.spread_cells_per_min, hazard.max_radius_cells
        )

    def radius_at(self, t_s: float) -> int:
        """Current radius in cells, -1 before the hazard starts."""
        return bisect_right(self.thresholds, t_s) - 1

    def mask_at(self, t_s: float) -> np.ndarray:
        r = self.radius_at(t_s)
        return (self.dist != UNREACHABLE) & (self.dist <= r)

    def covers(self, cell: Cell, t_s: float) -> bool:
        d = self.dist[cell]
        return d != UNREACHABLE and d <= self.radius_at(t_s)


class HazardSchedule:
    """The hazards of one map, answering time queries cheaply.

    Guarantees: ``version_at(t)`` is non-decreasing in ``t`` and changes exactly at the instants
    where ``blocked_at(t)`` changes; ``blocked_at`` returns the same read-only array object for
    every time of one version.
    """

    def __init__(self, walls: np.ndarray, hazards: Sequence[Hazard] = ()) -> None:
        self.hazards: tuple[Hazard, ...] = tuple(hazards)
        walls = np.asarray(walls, dtype=bool)
        self._fires = [_Spread(walls, h) for h in self.hazards if isinstance(h, Fire)]
        self._smokes = [
            (_Spread(walls, h), h.range_scale) for h in self.hazards if isinstance(h, Smoke)
        ]
        self._collapses = [h for h in self.hazards if isinstance(h, Collapse)]
        for h in self._collapses:
            for cell in h.cells:
                if not in_bounds(walls.shape, cell):
                    raise ValueError(f"collapse cell {cell} is outside the map")
        for _, scale in self._smokes:
            if not 0 < scale <= 1:
                raise ValueError(f"smoke range_scale must be in (0, 1], got {scale}")
        self._build_versions(walls)

    def _extra_at(self, walls: np.ndarray, t_s: float) -> np.ndarray:
        extra = np.zeros(walls.shape, dtype=bool)
        for fire in self._fires:
            extra |= fire.mask_at(t_s)
        for h in self._collapses:
            if t_s >= h.at_s:
                for cell in h.cells:
                    extra[cell] = True
        extra &= ~walls
        return extra

    def _build_versions(self, walls: np.ndarray) -> None:
        candidates = {t for f in self._fires for t in f.thresholds}
        candidates |= {h.at_s for h in self._collapses}
        first = np.zeros(walls.shape, dtype=bool)
        first.setflags(write=False)
        self._times: list[float] = []
        self._masks: list[np.ndarray] = [first]
        for t in sorted(candidates):
            extra = self._extra_at(walls, t)
            if not np.array_equal(extra, self._masks[-1]):
                extra.setflags(write=False)
                self._times.append(t)
                self._masks.append(extra)

    @property
    def change_times_s(self) -> tuple[float, ...]:
        """The instants at which the map changes (version ``k`` starts at index ``k - 1``)."""
        return tuple(self._times)

    @property
    def n_versions(self) -> int:
        return len(self._masks)

    def version_at(self, t_s: float) -> int:
        """Map version at ``t_s``: 0 before any change, +1 at each change."""
        return bisect_right(self._times, t_s) if self._times else 0

    def blocked_at(self, t_s: float) -> np.ndarray:
        """Cells blocked by hazards (not the static walls) at ``t_s``; read-only."""
        return self._masks[self.version_at(t_s)]

    def version_mask(self, version: int) -> np.ndarray:
        """The hazard mask of one version (see :meth:`blocked_at`)."""
        return self._masks[version]

    def range_scale_at(self, cell: Cell, t_s: float) -> float:
        """Sensor range factor at ``cell``: the smallest ``range_scale`` of the smokes covering
        it, 1.0 outside smoke."""
        scale = 1.0
        for spread, s in self._smokes:
            if s < scale and spread.covers(cell, t_s):
                scale = s
        return scale

    def next_change_after(self, t_s: float) -> float:
        """The next instant after ``t_s`` at which the map changes (``math.inf`` if none)."""
        i = bisect_right(self._times, t_s)
        return self._times[i] if i < len(self._times) else math.inf
