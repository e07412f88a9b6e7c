"""Deterministic map generators: mazes, road-map street grids and twin-bore road tunnels, and
the tunnel suite's layouts (:mod:`swarmctl.world.tunnels`: bent twin bores, room-and-pillar
mines, metro stations and junctions).

``generate(kind, seed, **params)`` returns a ``bool`` array (True = blocked) whose border is all
wall and whose free space is one connected component (8-connected without corner cutting, as
the UAVs move). The same kind, seed and parameters always give the same map.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.world.maps import check_map_size
from swarmctl.world.tunnels import (
    MetroParams,
    MineParams,
    TwinBoreParams,
    metro,
    room_and_pillar,
    twin_bores,
)


@dataclass(frozen=True)
class MazeParams:
    """A maze on a lattice of rooms joined by passages (growing-tree algorithm).

    Attributes:
        rows, cols: map size in cells (border included).
        corridor_cells: corridor width in cells.
        wall_cells: wall thickness between corridors in cells.
        loop_fraction: fraction of the remaining inner walls opened after the spanning tree
            (0 = a perfect maze, one path between any two cells; more = loops, fewer dead ends).
        dead_end_bias: 0 grows from the newest cell (long winding corridors, few dead ends),
            1 from a random cell (many short dead ends); in between mixes the two.
        narrow_fraction: fraction of passages narrowed to one cell (only if corridor_cells > 1).
    """

    rows: int = 33
    cols: int = 33
    corridor_cells: int = 1
    wall_cells: int = 1
    loop_fraction: float = 0.0
    dead_end_bias: float = 0.5
    narrow_fraction: float = 0.0

    def __post_init__(self) -> None:
        _check_ints(self)
        _require_size(self.rows, self.cols)
        _require(
            self.corridor_cells >= 1 and self.wall_cells >= 1,
            "corridor_cells and wall_cells must be >= 1",
        )
        pitch = self.corridor_cells + self.wall_cells
        _require(
            min(self.rows, self.cols) >= self.wall_cells + 2 * pitch,
            f"rows and cols must be >= {self.wall_cells + 2 * pitch} for these widths",
        )
        _require_fraction(
            loop_fraction=self.loop_fraction,
            dead_end_bias=self.dead_end_bias,
            narrow_fraction=self.narrow_fraction,
        )


@dataclass(frozen=True)
class RoadmapParams:
    """A street grid between building blocks of random size, some streets closed by debris.

    Attributes:
        rows, cols: map size in cells (border included).
        street_cells: street width in cells.
        block_min_cells, block_max_cells: range of a block's side in cells.
        closed_fraction: fraction of street segments (between two crossings) closed by a debris
            pile in their middle; a closure is skipped if it would cut the street network.
        courtyard_fraction: fraction of blocks (at least 5x5) hollowed into a courtyard with one
            gateway to a street: dead-end pockets to search.
    """

    rows: int = 64
    cols: int = 64
    street_cells: int = 2
    block_min_cells: int = 4
    block_max_cells: int = 10
    closed_fraction: float = 0.15
    courtyard_fraction: float = 0.2

    def __post_init__(self) -> None:
        _check_ints(self)
        _require_size(self.rows, self.cols)
        _require(self.street_cells >= 1, "street_cells must be >= 1")
        _require(
            1 <= self.block_min_cells <= self.block_max_cells,
            "need 1 <= block_min_cells <= block_max_cells",
        )
        least = 2 + 2 * self.street_cells + self.block_min_cells
        _require(min(self.rows, self.cols) >= least, f"rows and cols must be >= {least}")
        _require_fraction(
            closed_fraction=self.closed_fraction, courtyard_fraction=self.courtyard_fraction
        )


@dataclass(frozen=True)
class TunnelParams:
    """A twin-bore road tunnel: two parallel bores (west-east) joined by cross-passages, with a
    portal area at each end and stalled vehicles in the bores.

    The map has ``2 + 2 * bore_cells + pillar_cells`` rows and ``length_cells`` columns.

    Attributes:
        length_cells: tunnel length in cells (map columns, border included).
        bore_cells: width of each bore in cells.
        pillar_cells: rock between the bores in cells (the cross-passage length).
        cross_every_cells: spacing of the cross-passages in cells.
        cross_cells: width of a cross-passage in cells.
        portal_cells: length of the open portal area at each end in cells.
        vehicles: number of stalled vehicles (blocked rectangles against a bore wall, leaving a
            one-cell lane; never in front of a cross-passage).
        vehicle_length_cells: longest vehicle in cells (each is 2..this long).
    """

    length_cells: int = 80
    bore_cells: int = 3
    pillar_cells: int = 4
    cross_every_cells: int = 20
    cross_cells: int = 2
    portal_cells: int = 3
    vehicles: int = 4
    vehicle_length_cells: int = 4

    def __post_init__(self) -> None:
        _check_ints(self)
        _require(self.bore_cells >= 1 and self.pillar_cells >= 1, "bore and pillar must be >= 1")
        _require_size(self.rows, self.length_cells)
        _require(
            self.cross_cells >= 1 and self.cross_every_cells > self.cross_cells,
            "need 1 <= cross_cells < cross_every_cells",
        )
        _require(self.portal_cells >= 1, "portal_cells must be >= 1")
        _require(
            self.length_cells >= 2 * self.portal_cells + self.cross_every_cells + 2,
            "length_cells too short for the portals and one cross-passage spacing",
        )
        _require(
            self.vehicles >= 0 and self.vehicle_length_cells >= 2,
            "vehicles must be >= 0 and vehicle_length_cells >= 2",
        )
        _require(  # placement tries 50 times per vehicle: the count must stay bounded
            self.vehicles <= self.length_cells and self.vehicle_length_cells <= self.length_cells,
            "vehicles and vehicle_length_cells must be <= length_cells",
        )

    @property
    def rows(self) -> int:
        return 2 + 2 * self.bore_cells + self.pillar_cells


def _check_ints(params: object) -> None:
    """Integer fields must be ints (YAML gives floats and strings too)."""
    for f in dataclasses.fields(params):  # type: ignore[arg-type]
        value = getattr(params, f.name)
        if f.type == "int" and (isinstance(value, bool) or not isinstance(value, int)):
            raise ValueError(f"{f.name} must be an integer, got {value!r}")
        if f.type == "float" and (isinstance(value, bool) or not isinstance(value, int | float)):
            raise ValueError(f"{f.name} must be a number, got {value!r}")


def _require(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(message)


def _require_size(rows: int, cols: int) -> None:
    """Refuse an oversized map before any array is allocated (limits in ``world.maps``)."""
    too_large = check_map_size(rows, cols)
    _require(too_large is None, f"map of {too_large}")


def _require_fraction(**values: float) -> None:
    for name, v in values.items():
        _require(0.0 <= v <= 1.0, f"{name} must be in [0, 1], got {v}")


# --- maze ---------------------------------------------------------------------------------


def _maze(p: MazeParams, rng: np.random.Generator) -> np.ndarray:
    pitch = p.corridor_cells + p.wall_cells
    n_r = (p.rows - p.wall_cells) // pitch
    n_c = (p.cols - p.wall_cells) // pitch
    blocked = np.ones((p.rows, p.cols), dtype=bool)

    def origin(i: int, j: int) -> tuple[int, int]:
        return p.wall_cells + i * pitch, p.wall_cells + j * pitch

    for i in range(n_r):
        for j in range(n_c):
            r, c = origin(i, j)
            blocked[r : r + p.corridor_cells, c : c + p.corridor_cells] = False

    def carve(a: tuple[int, int], b: tuple[int, int]) -> None:
        (i, j), (k, m) = sorted((a, b))
        r, c = origin(i, j)
        width, offset = p.corridor_cells, 0
        if p.corridor_cells > 1 and rng.random() < p.narrow_fraction:
            width, offset = 1, int(rng.integers(p.corridor_cells))
        if k == i:  # east-west neighbours: open the wall columns to the east
            blocked[r + offset : r + offset + width, c + p.corridor_cells : c + pitch] = False
        else:  # north-south neighbours: open the wall rows to the north
            blocked[r + p.corridor_cells : r + pitch, c + offset : c + offset + width] = False

    visited = np.zeros((n_r, n_c), dtype=bool)
    start = (int(rng.integers(n_r)), int(rng.integers(n_c)))
    visited[start] = True
    active = [start]
    opened: set[tuple[tuple[int, int], tuple[int, int]]] = set()
    while active:
        idx = int(rng.integers(len(active))) if rng.random() < p.dead_end_bias else len(active) - 1
        i, j = active[idx]
        options = [
            (i + di, j + dj)
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
            if 0 <= i + di < n_r and 0 <= j + dj < n_c and not visited[i + di, j + dj]
        ]
        if not options:
            active.pop(idx)
            continue
        nxt = options[int(rng.integers(len(options)))]
        carve((i, j), nxt)
        opened.add(tuple(sorted(((i, j), nxt))))  # type: ignore[arg-type]
        visited[nxt] = True
        active.append(nxt)

    closed = [
        ((i, j), (i + di, j + dj))
        for i in range(n_r)
        for j in range(n_c)
        for di, dj in ((1, 0), (0, 1))
        if i + di < n_r and j + dj < n_c and ((i, j), (i + di, j + dj)) not in opened
    ]
    n_loops = round(p.loop_fraction * len(closed))
    for k in rng.permutation(len(closed))[:n_loops]:
        carve(*closed[int(k)])
    return blocked


# --- road map -----------------------------------------------------------------------------


def _street_bands(
    length: int, street: int, lo: int, hi: int, rng: np.random.Generator
) -> list[tuple[int, int]]:
    """Street intervals ``[start, end)`` along one axis: a street at each edge (inside the
    border) and blocks of ``lo..hi`` cells between (the last one up to ``hi + lo + street``)."""
    bands = [(1, 1 + street)]
    pos = 1 + street
    while True:
        block = int(rng.integers(lo, hi + 1))
        if pos + block + street > length - 1:
            break
        bands.append((pos + block, pos + block + street))
        pos += block + street
    leftover = length - 1 - pos
    if leftover >= lo + street:  # room for one more block and a street at the far edge
        bands.append((length - 1 - street, length - 1))
    elif leftover > 0:  # too small for a block: widen the last block instead
        bands[-1] = (length - 1 - street, length - 1)
    return bands


def _roadmap(p: RoadmapParams, rng: np.random.Generator) -> np.ndarray:
    row_bands = _street_bands(p.rows, p.street_cells, p.block_min_cells, p.block_max_cells, rng)
    col_bands = _street_bands(p.cols, p.street_cells, p.block_min_cells, p.block_max_cells, rng)
    blocked = np.ones((p.rows, p.cols), dtype=bool)
    for r0, r1 in row_bands:
        blocked[r0:r1, 1:-1] = False
    for c0, c1 in col_bands:
        blocked[1:-1, c0:c1] = False

    # courtyards: hollow blocks with one gateway; they hang off one street, so never disconnect
    for (_, ra), (rb, _) in zip(row_bands, row_bands[1:], strict=False):
        for (_, ca), (cb, _) in zip(col_bands, col_bands[1:], strict=False):
            if rb - ra < 5 or cb - ca < 5 or rng.random() >= p.courtyard_fraction:
                continue
            blocked[ra + 1 : rb - 1, ca + 1 : cb - 1] = False
            side = int(rng.integers(4))
            if side in (0, 1):  # gateway in the south (0) or north (1) building row
                col = int(rng.integers(ca + 1, cb - 1))
                blocked[ra if side == 0 else rb - 1, col] = False
            else:  # west (2) or east (3) building column
                row = int(rng.integers(ra + 1, rb - 1))
                blocked[row, ca if side == 2 else cb - 1] = False

    # debris: close street segments between crossings, keeping the crossing graph connected
    nodes = [(i, j) for i in range(len(row_bands)) for j in range(len(col_bands))]
    segments = [((i, j), (i, j + 1)) for i, j in nodes if j + 1 < len(col_bands)]
    segments += [((i, j), (i + 1, j)) for i, j in nodes if i + 1 < len(row_bands)]
    open_segments = set(segments)
    n_close = round(p.closed_fraction * len(segments))
    closed = 0
    for k in rng.permutation(len(segments)):
        if closed >= n_close:
            break
        seg = segments[int(k)]
        if not _connected(nodes, open_segments - {seg}):
            continue
        open_segments.discard(seg)
        closed += 1
        (i, j), (k2, m) = seg
        if k2 == i:  # along row band i, between column bands j and m
            mid = (col_bands[j][1] + col_bands[m][0]) // 2
            blocked[row_bands[i][0] : row_bands[i][1], mid] = True
        else:  # along column band j, between row bands i and k2
            mid = (row_bands[i][1] + row_bands[k2][0]) // 2
            blocked[mid, col_bands[j][0] : col_bands[j][1]] = True
    return blocked


def _connected(nodes: list[tuple[int, int]], edges: set) -> bool:
    adjacency: dict[tuple[int, int], list[tuple[int, int]]] = {n: [] for n in nodes}
    for a, b in edges:
        adjacency[a].append(b)
        adjacency[b].append(a)
    seen = {nodes[0]}
    stack = [nodes[0]]
    while stack:
        for nb in adjacency[stack.pop()]:
            if nb not in seen:
                seen.add(nb)
                stack.append(nb)
    return len(seen) == len(nodes)


# --- tunnel -------------------------------------------------------------------------------


def _tunnel(p: TunnelParams, rng: np.random.Generator) -> np.ndarray:
    rows, cols = p.rows, p.length_cells
    blocked = np.ones((rows, cols), dtype=bool)
    south = (1, 1 + p.bore_cells)
    north = (rows - 1 - p.bore_cells, rows - 1)
    for r0, r1 in (south, north):
        blocked[r0:r1, 1 : cols - 1] = False
    blocked[1 : rows - 1, 1 : 1 + p.portal_cells] = False
    blocked[1 : rows - 1, cols - 1 - p.portal_cells : cols - 1] = False

    first = 1 + p.portal_cells + p.cross_every_cells // 2
    last = cols - 1 - p.portal_cells - p.cross_cells
    cross_starts = list(range(first, last, p.cross_every_cells))
    for c in cross_starts:
        blocked[south[1] : north[0], c : c + p.cross_cells] = False

    # stalled vehicles: against a bore wall, clear of portals, cross-passages and each other
    keep_clear = np.zeros(cols, dtype=bool)
    keep_clear[: 2 + p.portal_cells] = True
    keep_clear[cols - 2 - p.portal_cells :] = True
    for c in cross_starts:
        keep_clear[c - 1 : c + p.cross_cells + 1] = True
    height = max(1, p.bore_cells - 1)
    used = {south: keep_clear.copy(), north: keep_clear.copy()}
    wanted = p.vehicles if p.bore_cells > 1 else 0  # a one-cell bore must stay open
    placed = 0
    for _ in range(50 * max(1, wanted)):
        if placed >= wanted:
            break
        bore = south if rng.random() < 0.5 else north
        length = int(rng.integers(2, p.vehicle_length_cells + 1))
        c0 = int(rng.integers(1, cols - 1 - length))
        if used[bore][c0 - 1 : c0 + length + 1].any():
            continue
        used[bore][c0 - 1 : c0 + length + 1] = True
        r0 = bore[0] if rng.random() < 0.5 else bore[1] - height
        blocked[r0 : r0 + height, c0 : c0 + length] = True
        placed += 1
    return blocked


# --- common -------------------------------------------------------------------------------

_KINDS: dict[str, tuple[type, Callable[..., np.ndarray]]] = {
    "maze": (MazeParams, _maze),
    "roadmap": (RoadmapParams, _roadmap),
    "tunnel": (TunnelParams, _tunnel),
    "twin-bore": (TwinBoreParams, twin_bores),
    "mine": (MineParams, room_and_pillar),
    "metro": (MetroParams, metro),
}

KINDS: tuple[str, ...] = tuple(_KINDS)


def _largest_component_only(blocked: np.ndarray) -> np.ndarray:
    """Wall off every free cell outside the largest connected component."""
    free = ~blocked
    remaining = free.copy()
    best = np.zeros_like(free)
    while remaining.any():
        seed = tuple(int(x) for x in np.argwhere(remaining)[0])
        component = distance_field(free, [seed]) != UNREACHABLE
        if component.sum() > best.sum():
            best = component
        remaining &= ~component
    return ~best


def param_names(kind: str) -> tuple[str, ...]:
    """The parameter names ``generate`` accepts for ``kind``."""
    return tuple(f.name for f in dataclasses.fields(_KINDS[kind][0]))


def generate(kind: str, seed: int, **params: object) -> np.ndarray:
    """A generated map (True = blocked): border all wall, free space one component.

    Raises:
        ValueError: unknown kind, unknown parameter name or a parameter out of range.
    """
    if kind not in _KINDS:
        raise ValueError(f"unknown map kind {kind!r} (valid: {', '.join(KINDS)})")
    params_cls, build = _KINDS[kind]
    unknown = sorted(set(params) - set(param_names(kind)))
    if unknown:
        raise ValueError(
            f"unknown {kind} parameter {unknown[0]!r} (valid: {', '.join(param_names(kind))})"
        )
    p = params_cls(**params)
    if hasattr(p, "cols"):  # the tunnel suite's kinds; the others check their size themselves
        _require_size(p.rows, p.cols)
    blocked = build(p, np.random.default_rng(seed))
    blocked[0, :] = blocked[-1, :] = True
    blocked[:, 0] = blocked[:, -1] = True
    return _largest_component_only(blocked)
