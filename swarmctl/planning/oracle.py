"""Oracle lower bounds from the true (static, t = 0) map: no planner can do better.

A cell ``x`` is *seen from* ``c`` when it is among the free cells of the scan taken at ``c``
(``sensor.visible_free_cells``), which is also how victims are detected. With ``d_a(c)`` the BFS
steps of agent ``a`` from its start to ``c`` and ``S(x)`` the reachable cells ``x`` is seen from:

* ``steps_to_all_victims >= max_v min_a min_{c in S(v)} d_a(c)``: somebody must stand where each
  victim is seen. For one agent it is the tighter ``max`` over victim pairs ``(v, w)`` of
  ``min(d(S(v)) + D(S(v), S(w)), d(S(w)) + D(S(w), S(v)))`` (it must see one, then the other;
  ``D`` = BFS distance between the two sets). None when a victim can never be seen.
* ``steps_to_full_map >=`` the larger of ``max_x min_a min_{c in S(x)} d_a(c)`` over reachable
  ``x`` and the covering bound ``ceil((R - N0) / (n * K))``: ``R`` reachable cells, ``N0`` seen
  from the starts, ``K`` the most cells any single scan shows, ``n`` agents (each joint step shows
  at most ``n K`` new cells).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from swarmctl.grid import Cell
from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.sensor import SensorModel, visible_free_cells

if TYPE_CHECKING:
    from swarmctl.world import World


@dataclass(frozen=True)
class LowerBounds:
    steps_to_all_victims: int | None
    steps_to_full_map: int


def lower_bounds(
    world: World, starts: Mapping[str, Cell] | list[Cell], sensor: SensorModel
) -> LowerBounds:
    """Lower bounds of a mission's steps on its static map (see module docstring)."""
    blocked = np.asarray(world.blocked, dtype=bool)
    victims = [(int(v[0]), int(v[1])) for v in world.victims]
    cells = list(starts.values()) if isinstance(starts, Mapping) else list(starts)
    passable = ~blocked
    fields = [distance_field(passable, [c]) for c in cells]
    big = np.iinfo(np.int64).max // 4
    dist = np.stack([np.where(f == UNREACHABLE, big, f.astype(np.int64)) for f in fields])
    dmin = dist.min(axis=0)
    reach = dmin < big
    cols = blocked.shape[1]

    seen_best = np.full(blocked.size, big, dtype=np.int64)  # min over agents and S(x)
    seen_from: dict[Cell, list[Cell]] = {v: [] for v in victims}
    victim_index = {v[0] * cols + v[1]: v for v in victims}
    most = 0
    for r, c in np.argwhere(reach):
        vis = visible_free_cells(blocked, (int(r), int(c)), sensor)
        flat = vis[:, 0] * cols + vis[:, 1]
        most = max(most, len(flat))
        np.minimum.at(seen_best, flat, dmin[r, c])
        for i in flat:
            v = victim_index.get(int(i))
            if v is not None:
                seen_from[v].append((int(r), int(c)))

    reach_flat = reach.reshape(-1)
    full = int(seen_best[reach_flat].max()) if reach_flat.any() else 0
    seen_at_start = int((seen_best[reach_flat] == 0).sum())
    total = int(reach_flat.sum())
    cover = math.ceil((total - seen_at_start) / (len(cells) * most)) if most else 0
    full = max(full, cover)

    if any(not s for s in seen_from.values()):
        return LowerBounds(None, full)
    first = {v: min(int(dmin[c]) for c in s) for v, s in seen_from.items()}
    bound = max(first.values(), default=0)
    if len(cells) == 1 and len(victims) > 1:
        between: dict[tuple[Cell, Cell], int] = {}
        for v in victims:
            field = distance_field(passable, seen_from[v])
            for w in victims:
                if w != v:
                    between[v, w] = min(int(field[c]) for c in seen_from[w])
        for v in victims:
            for w in victims:
                if v < w:
                    pair = min(first[v] + between[v, w], first[w] + between[w, v])
                    bound = max(bound, pair)
    return LowerBounds(bound, full)
