"""Generators of underground layouts for the tunnel suite: bent twin bores with cross-passages,
room-and-pillar mines, and metro networks of stations and junctions.

Each builder takes its parameter dataclass and a ``numpy`` generator and returns a ``bool``
array (True = blocked); :func:`swarmctl.world.generate.generate` then walls the border and keeps
the largest connected component, as for the other kinds. Layouts are drawn by carving free
space into solid rock: corridors are straight runs of a square brush between waypoints.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


def _check(params: object, ok: bool, message: str) -> None:
    for f in dataclasses.fields(params):  # type: ignore[arg-type]
        value = getattr(params, f.name)
        if f.type in ("int", int) and (not isinstance(value, int) or isinstance(value, bool)):
            raise ValueError(f"{f.name} must be an integer, got {value!r}")
    if not ok:
        raise ValueError(message)


def _carve(free: np.ndarray, a: tuple[int, int], b: tuple[int, int], width: int) -> None:
    """Free the cells swept by a ``width`` x ``width`` brush from ``a`` to ``b`` (clipped to the
    map's inside). The brush moves by edge steps only, so a sloped run stays passable for UAVs
    that may not cut corners."""
    rows, cols = free.shape
    n = max(abs(b[0] - a[0]), abs(b[1] - a[1]), 1)
    lo = width // 2
    path = [
        (round(a[0] + (b[0] - a[0]) * t / n) - lo, round(a[1] + (b[1] - a[1]) * t / n) - lo)
        for t in range(n + 1)
    ]
    steps = [path[0]]
    for (r0, c0), (r1, c1) in zip(path, path[1:], strict=False):
        if r0 != r1 and c0 != c1:
            steps.append((r0, c1))
        steps.append((r1, c1))
    for r, c in steps:
        free[max(1, r) : min(rows - 1, r + width), max(1, c) : min(cols - 1, c + width)] = True


# --- twin bores -----------------------------------------------------------------------------


@dataclass(frozen=True)
class TwinBoreParams:
    """Two parallel bores following one bent centre line, joined by cross-passages.

    Attributes:
        rows, cols: map size in cells.
        bore_cells: width of each bore.
        pillar_cells: rock between the bores (length of a cross-passage).
        segments: straight pieces of the centre line (each bend changes its row).
        bend_cells: largest row change of one piece (0 = straight bores).
        cross_every: a cross-passage at every this many pieces' ends.
        dead_ends: short blind adits off the outer walls (refuges, niches, collapsed drifts).
        adit_cells: length of a blind adit.
    """

    rows: int = 36
    cols: int = 72
    bore_cells: int = 2
    pillar_cells: int = 3
    segments: int = 6
    bend_cells: int = 6
    cross_every: int = 1
    dead_ends: int = 3
    adit_cells: int = 6

    def __post_init__(self) -> None:
        _check(
            self,
            self.bore_cells >= 1
            and self.pillar_cells >= 1
            and self.segments >= 1
            and self.bend_cells >= 0
            and self.cross_every >= 1
            and self.dead_ends >= 0
            and self.adit_cells >= 1
            and self.rows >= 2 * self.bore_cells + self.pillar_cells + 2 * self.bend_cells + 4
            and self.cols >= 4 * self.segments + 4,
            "twin-bore: sizes must be >= 1 and rows/cols large enough for the bends",
        )


def twin_bores(p: TwinBoreParams, rng: np.random.Generator) -> np.ndarray:
    free = np.zeros((p.rows, p.cols), dtype=bool)
    half = (p.pillar_cells + p.bore_cells) / 2.0
    margin = int(half + p.bore_cells + 1)
    cuts = np.linspace(2, p.cols - 3, p.segments + 1).round().astype(int)
    row = p.rows // 2
    points = [(row, int(cuts[0]))]
    for c in cuts[1:]:
        row = int(
            np.clip(
                row + rng.integers(-p.bend_cells, p.bend_cells + 1), margin, p.rows - 1 - margin
            )
        )
        points.append((row, int(c)))
    offsets = (-round(half), round(half))
    for off in offsets:
        for a, b in zip(points, points[1:], strict=False):
            _carve(free, (a[0] + off, a[1]), (b[0] + off, b[1]), p.bore_cells)
    for i, (r, c) in enumerate(points[1:-1], start=1):
        if i % p.cross_every == 0:
            _carve(free, (r + offsets[0], c), (r + offsets[1], c), p.bore_cells)
    for _ in range(p.dead_ends):
        a, b = points[int(rng.integers(len(points) - 1))], None
        i = points.index(a)
        b = points[i + 1]
        t = float(rng.uniform(0.25, 0.75))
        r = round(a[0] + (b[0] - a[0]) * t)
        c = round(a[1] + (b[1] - a[1]) * t)
        side = 1 if rng.random() < 0.5 else -1
        r0 = r + side * round(half)
        _carve(free, (r0, c), (r0 + side * (p.bore_cells + p.adit_cells), c), 1)
    return ~free


# --- room and pillar ------------------------------------------------------------------------


@dataclass(frozen=True)
class MineParams:
    """A room-and-pillar panel: square pillars on a regular pitch, reached by an access drift,
    with collapsed entries, merged pillars and unmined (solid) corners.

    Attributes:
        rows, cols: map size in cells.
        pillar_cells: side of a pillar.
        entry_cells: width of the entries and crosscuts between pillars.
        collapsed_fraction: fraction of the entry pieces between two pillars filled with rubble.
        unmined_fraction: fraction of the panel's pillar sites left solid along the outline.
        drift_cells: length of the access drift from the west wall.
    """

    rows: int = 40
    cols: int = 48
    pillar_cells: int = 3
    entry_cells: int = 2
    collapsed_fraction: float = 0.15
    unmined_fraction: float = 0.15
    drift_cells: int = 8

    def __post_init__(self) -> None:
        pitch = self.pillar_cells + self.entry_cells
        _check(
            self,
            self.pillar_cells >= 1
            and self.entry_cells >= 1
            and 0 <= self.collapsed_fraction < 1
            and 0 <= self.unmined_fraction < 1
            and self.drift_cells >= 1
            and self.rows >= 3 * pitch + 2
            and self.cols >= 3 * pitch + self.drift_cells + 2,
            "mine: pillar/entry >= 1, fractions in [0, 1), map of at least 3 pitches",
        )


def room_and_pillar(p: MineParams, rng: np.random.Generator) -> np.ndarray:
    rows, cols = p.rows, p.cols
    pitch = p.pillar_cells + p.entry_cells
    blocked = np.ones((rows, cols), dtype=bool)
    c0 = 1 + p.drift_cells
    blocked[1 : rows - 1, c0 : cols - 1] = False
    # pillars
    n_r = (rows - 2 - p.entry_cells) // pitch
    n_c = (cols - 1 - c0 - p.entry_cells) // pitch
    for i in range(n_r):
        for j in range(n_c):
            r = 1 + p.entry_cells + i * pitch
            c = c0 + p.entry_cells + j * pitch
            blocked[r : r + p.pillar_cells, c : c + p.pillar_cells] = True
    # collapsed entries: the gap between two neighbouring pillars filled
    for i in range(n_r):
        for j in range(n_c):
            r = 1 + p.entry_cells + i * pitch
            c = c0 + p.entry_cells + j * pitch
            if j + 1 < n_c and rng.random() < p.collapsed_fraction:
                blocked[r : r + p.pillar_cells, c + p.pillar_cells : c + pitch] = True
            if i + 1 < n_r and rng.random() < p.collapsed_fraction:
                blocked[r + p.pillar_cells : r + pitch, c : c + p.pillar_cells] = True
    # unmined ground: whole pitch squares left solid, grown from the outline
    sites = [(i, j) for i in range(n_r + 1) for j in range(1, n_c + 1)]
    edge = [s for s in sites if s[0] in (0, n_r) or s[1] == n_c]
    for k in rng.permutation(len(edge))[: int(p.unmined_fraction * len(edge))]:
        i, j = edge[int(k)]
        r = 1 + i * pitch
        c = c0 + j * pitch
        blocked[r : r + pitch, c : c + pitch] = True
    # access drift from the west wall to the panel, at a random entry row
    i = int(rng.integers(n_r + 1)) if n_r else 0
    r = 1 + i * pitch
    blocked[r : r + p.entry_cells, 1 : c0 + p.entry_cells] = False
    return blocked


# --- metro: stations and junctions ----------------------------------------------------------


@dataclass(frozen=True)
class MetroParams:
    """Running tunnels between stations on a random tree of lines, plus a few extra links (loops)
    and blind sidings; junctions are where three or more tunnels meet.

    Attributes:
        rows, cols: map size in cells.
        stations: station chambers (nodes of the network).
        station_cells: length of a station chamber (its width is ``tunnel_cells + 2``).
        tunnel_cells: width of a running tunnel.
        extra_links: links added to the spanning tree (loops through junctions).
        sidings: blind tunnels ending in rock (dead ends).
    """

    rows: int = 48
    cols: int = 48
    stations: int = 5
    station_cells: int = 8
    tunnel_cells: int = 1
    extra_links: int = 1
    sidings: int = 2

    def __post_init__(self) -> None:
        _check(
            self,
            self.stations >= 2
            and self.station_cells >= 2
            and self.tunnel_cells >= 1
            and self.extra_links >= 0
            and self.sidings >= 0
            and min(self.rows, self.cols) >= self.station_cells + 8,
            "metro: >= 2 stations, sizes >= 1, map larger than a station",
        )


def metro(p: MetroParams, rng: np.random.Generator) -> np.ndarray:
    rows, cols = p.rows, p.cols
    free = np.zeros((rows, cols), dtype=bool)
    pad = p.station_cells // 2 + 2
    nodes: list[tuple[int, int]] = []
    for _ in range(50 * p.stations):
        if len(nodes) == p.stations:
            break
        n = (int(rng.integers(pad, rows - pad)), int(rng.integers(pad, cols - pad)))
        if all(max(abs(n[0] - m[0]), abs(n[1] - m[1])) >= p.station_cells + 2 for m in nodes):
            nodes.append(n)
    h = p.tunnel_cells + 2
    for r, c in nodes:  # horizontal or vertical chamber
        if rng.random() < 0.5:
            free[
                r - h // 2 : r - h // 2 + h, c - p.station_cells // 2 : c + p.station_cells // 2
            ] = True
        else:
            free[
                r - p.station_cells // 2 : r + p.station_cells // 2, c - h // 2 : c - h // 2 + h
            ] = True

    def link(a: tuple[int, int], b: tuple[int, int]) -> None:
        """An L-shaped (one bend) or straight-diagonal tunnel from ``a`` to ``b``."""
        if rng.random() < 0.75:
            corner = (a[0], b[1]) if rng.random() < 0.5 else (b[0], a[1])
            _carve(free, a, corner, p.tunnel_cells)
            _carve(free, corner, b, p.tunnel_cells)
        else:
            _carve(free, a, b, p.tunnel_cells)

    # spanning tree: each new station joins its nearest already-linked station
    order = [0]
    for k in range(1, len(nodes)):
        near = min(
            order, key=lambda m: abs(nodes[k][0] - nodes[m][0]) + abs(nodes[k][1] - nodes[m][1])
        )
        link(nodes[near], nodes[k])
        order.append(k)
    for _ in range(p.extra_links if len(nodes) > 2 else 0):
        a, b = rng.choice(len(nodes), size=2, replace=False)
        link(nodes[int(a)], nodes[int(b)])
    for _ in range(p.sidings):
        a = nodes[int(rng.integers(len(nodes)))]
        length = int(rng.integers(6, max(7, min(rows, cols) // 3)))
        dr, dc = [(0, 1), (0, -1), (1, 0), (-1, 0)][int(rng.integers(4))]
        _carve(free, a, (a[0] + dr * length, a[1] + dc * length), p.tunnel_cells)
    return ~free
