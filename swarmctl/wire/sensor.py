"""The range sensor, as a MAVLink OBSTACLE_DISTANCE scan on the grid.

One model serves every driver: ``bench`` builds a scan from the true map and integrates it into
the belief; ``sitl_mock`` builds the same scan and sends it as OBSTACLE_DISTANCE; ``fly``
receives it and integrates it with the same function. Because the scan is the only thing that
crosses the boundary, the belief of ``fly`` equals the belief of ``bench`` bit for bit.

Geometry: the UAV sits at its cell centre; ``sectors`` rays (72 by default, 5 degrees each, the
message's maximum) leave at ``angle_offset_deg + k * increment`` clockwise from north (the
``MAV_FRAME_LOCAL_NED`` convention of OBSTACLE_DISTANCE). The default offset of half a sector
keeps rays off exact diagonals, so line of sight past a wall corner is never ambiguous. A ray
observes every cell it enters within ``range_cells`` cell lengths and stops at the first blocked
cell, whose entry distance (integer cm) is the reported distance; a ray that meets nothing reports
``max_distance + 1`` ("no obstacle" in the message definition). Cells outside the map are walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from swarmctl.wire.grid import Cell

#: ``MAV_DISTANCE_SENSOR_LASER``
SENSOR_TYPE_LASER = 0
MAX_SECTORS = 72


@dataclass(frozen=True)
class SensorModel:
    """Parameters of the range sensor.

    Attributes:
        range_cells: sensing radius in cell lengths (the paper's "nearby": 1).
        cell_size_m: edge of one grid cell in metres (turns cells into centimetres).
        sectors: number of rays, at most 72 (the OBSTACLE_DISTANCE array size).
        angle_offset_deg: direction of ray 0, degrees clockwise from north.
        min_distance_cm: the sensor's minimum distance, reported in the message.
    """

    range_cells: float = 1.0
    cell_size_m: float = 2.0
    sectors: int = MAX_SECTORS
    angle_offset_deg: float = 2.5
    min_distance_cm: int = 10

    def __post_init__(self) -> None:
        if not 1 <= self.sectors <= MAX_SECTORS:
            raise ValueError(f"sensor sectors must be 1..{MAX_SECTORS}, got {self.sectors}")
        if self.range_cells <= 0 or self.cell_size_m <= 0:
            raise ValueError("sensor range_cells and cell_size_m must be positive")

    @property
    def increment_deg(self) -> float:
        return 360.0 / self.sectors

    def max_distance_cm(self, range_scale: float = 1.0) -> int:
        """Largest distance the sensor reports at this range scale (smoke shortens it)."""
        return max(1, round(self.range_cells * range_scale * self.cell_size_m * 100.0))


@dataclass(frozen=True)
class Scan:
    """One range scan: the payload of an OBSTACLE_DISTANCE message (the sensor model supplies
    the increment, offset and minimum distance)."""

    distances_cm: tuple[int, ...]
    max_distance_cm: int


@dataclass(frozen=True)
class _RayTable:
    """For every ray, the cells it enters in order: offsets and entry distances (cm)."""

    d_row: np.ndarray  # (sectors, K) int
    d_col: np.ndarray  # (sectors, K) int
    entry_cm: np.ndarray  # (sectors, K) int64; padding = huge
    valid: np.ndarray  # (sectors, K) bool


_PAD = np.iinfo(np.int64).max // 4


@lru_cache(maxsize=64)
def _ray_table(model: SensorModel) -> _RayTable:
    """Walk each ray through the grid (Amanatides-Woo) out to the full sensor range."""
    max_units = model.range_cells
    cm_per_unit = model.cell_size_m * 100.0
    rays: list[list[tuple[int, int, int]]] = []
    for k in range(model.sectors):
        theta = math.radians(model.angle_offset_deg + k * model.increment_deg)
        dr, dc = math.cos(theta), math.sin(theta)
        cells: list[tuple[int, int, int]] = []
        row, col = 0, 0
        step_r = 1 if dr > 0 else -1
        step_c = 1 if dc > 0 else -1
        t_r = (0.5 / abs(dr)) if abs(dr) > 1e-12 else math.inf
        t_c = (0.5 / abs(dc)) if abs(dc) > 1e-12 else math.inf
        dt_r = (1.0 / abs(dr)) if abs(dr) > 1e-12 else math.inf
        dt_c = (1.0 / abs(dc)) if abs(dc) > 1e-12 else math.inf
        last_cm = 0
        while True:
            if t_r < t_c:
                t, row = t_r, row + step_r
                t_r += dt_r
            else:
                t, col = t_c, col + step_c
                t_c += dt_c
            if t > max_units + 1e-9:
                break
            entry = max(last_cm + 1, round(t * cm_per_unit))
            cells.append((row, col, entry))
            last_cm = entry
        rays.append(cells)
    width = max(1, max(len(r) for r in rays))
    shape = (model.sectors, width)
    d_row = np.zeros(shape, dtype=np.int64)
    d_col = np.zeros(shape, dtype=np.int64)
    entry_cm = np.full(shape, _PAD, dtype=np.int64)
    valid = np.zeros(shape, dtype=bool)
    for k, cells in enumerate(rays):
        for j, (r, c, e) in enumerate(cells):
            d_row[k, j], d_col[k, j], entry_cm[k, j], valid[k, j] = r, c, e, True
    for arr in (d_row, d_col, entry_cm, valid):
        arr.setflags(write=False)
    return _RayTable(d_row, d_col, entry_cm, valid)


def _blocked_lookup(blocked: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``blocked`` at the given cells, with everything outside the map treated as wall."""
    inside = (rows >= 0) & (rows < blocked.shape[0]) & (cols >= 0) & (cols < blocked.shape[1])
    out = np.ones(rows.shape, dtype=bool)
    out[inside] = blocked[rows[inside], cols[inside]]
    return out


def scan(blocked: np.ndarray, cell: Cell, model: SensorModel, range_scale: float = 1.0) -> Scan:
    """Distances (cm) the sensor reports at ``cell`` on the map ``blocked``.

    ``range_scale`` in (0, 1] shortens the range (smoke); the reported ``max_distance`` is
    ``model.max_distance_cm(range_scale)``.
    """
    table = _ray_table(model)
    max_cm = model.max_distance_cm(range_scale)
    in_range = table.valid & (table.entry_cm <= max_cm)
    hit = _blocked_lookup(blocked, cell[0] + table.d_row, cell[1] + table.d_col) & in_range
    any_hit = hit.any(axis=1)
    first = hit.argmax(axis=1)
    dist = np.where(any_hit, table.entry_cm[np.arange(model.sectors), first], max_cm + 1)
    return Scan(tuple(int(d) for d in dist), max_cm)


def observed_cells(
    cell: Cell, scan: Scan, model: SensorModel, shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Cells a scan taken at ``cell`` shows as free and as blocked.

    Returns ``(free, blocked)``, each an ``(n, 2)`` int array of in-map cells in ascending
    (row, col) order; ``cell`` itself is always free. For each ray the cells entered before the
    reported distance are free and the last cell entered at or before it is blocked, which
    inverts :func:`scan` exactly and also reads a real lidar's distances sensibly. Distances of
    0 or above ``max_distance_cm`` mean no obstacle; 65535 (unknown) observes nothing on that
    ray.
    """
    free, blocked = observed_cell_lists(cell, scan, model, shape)
    return (
        np.array(free, dtype=np.int64).reshape(-1, 2),
        np.array(blocked, dtype=np.int64).reshape(-1, 2),
    )


def observed_cell_lists(
    cell: Cell, scan: Scan, model: SensorModel, shape: tuple[int, int]
) -> tuple[list[Cell], list[Cell]]:
    """:func:`observed_cells` as lists of ``(row, col)`` tuples, for callers that index
    cells one by one (the belief): converting arrays back to Python ints costs more than the
    inversion itself."""
    rows, cols = shape
    r0, c0 = cell
    free_offsets, blocked_offsets = _relative_cells(scan, model)
    free = [
        (r0 + dr, c0 + dc)
        for dr, dc in free_offsets
        if (0 <= r0 + dr < rows and 0 <= c0 + dc < cols) or (dr == 0 and dc == 0)
    ]
    blocked = [
        (r0 + dr, c0 + dc)
        for dr, dc in blocked_offsets
        if 0 <= r0 + dr < rows and 0 <= c0 + dc < cols
    ]
    return free, blocked


@lru_cache(maxsize=1 << 12)
def _relative_cells(scan: Scan, model: SensorModel) -> tuple[tuple[Cell, ...], tuple[Cell, ...]]:
    """Offsets ``(d_row, d_col)`` from the UAV's cell of the cells ``scan`` shows free (``(0,
    0)`` included) and blocked, each ascending and without repeats, before the map's edges
    clip them. They depend on the scan alone, and scans repeat: a short-range sensor sees a
    few dozen wall patterns on a whole map, so each is inverted once (the inversion is about
    thirty numpy calls, the cache lookup one hash of the distances)."""
    table = _ray_table(model)
    max_distance_cm = scan.max_distance_cm
    d = np.asarray(scan.distances_cm, dtype=np.int64).reshape(-1, 1)
    if d.shape[0] != model.sectors:
        raise ValueError(f"scan has {d.shape[0]} sectors, sensor model has {model.sectors}")
    in_range = table.valid & (table.entry_cm <= max_distance_cm)
    unknown = d == 65535
    no_obstacle = (d > max_distance_cm) | (d == 0)
    before = table.entry_cm <= d
    # the blocked cell is the last one entered at or before the reported distance
    last = np.where(before & in_range, np.arange(table.valid.shape[1]), -1).max(axis=1)
    has_hit = (~no_obstacle[:, 0]) & (~unknown[:, 0]) & (last >= 0)
    blocked_mask = np.zeros_like(table.valid)
    blocked_mask[np.nonzero(has_hit)[0], last[has_hit]] = True
    free_mask = in_range & ~unknown & (no_obstacle | before) & ~blocked_mask
    # a ray that hit: only cells strictly before the hit cell are free
    free_mask &= ~(has_hit[:, None] & (np.arange(table.valid.shape[1]) >= last[:, None]))
    free = {
        (0, 0),
        *zip(table.d_row[free_mask].tolist(), table.d_col[free_mask].tolist(), strict=True),
    }
    blocked = set(
        zip(table.d_row[blocked_mask].tolist(), table.d_col[blocked_mask].tolist(), strict=True)
    )
    return tuple(sorted(free)), tuple(sorted(blocked))


def visible_free_cells(
    blocked: np.ndarray, cell: Cell, model: SensorModel, range_scale: float = 1.0
) -> np.ndarray:
    """Free cells in line of sight of ``cell``: where a victim would be detected."""
    free, _ = observed_cells(cell, scan(blocked, cell, model, range_scale), model, blocked.shape)
    return free


@dataclass(frozen=True)
class Observation:
    """What one UAV perceived at one cell: the range scan and the victims it detected there.

    ``bench`` builds it from the true world; ``fly`` from OBSTACLE_DISTANCE and LANDING_TARGET.
    """

    cell: Cell
    scan: Scan
    victims: tuple[Cell, ...] = ()

    def __post_init__(self) -> None:
        # plain int tuples whatever a driver built them from (numpy scalars, lists): the engine
        # takes them as positions and victim keys as they are, at every joint step
        object.__setattr__(self, "cell", (int(self.cell[0]), int(self.cell[1])))
        object.__setattr__(self, "victims", tuple((int(r), int(c)) for r, c in self.victims))
