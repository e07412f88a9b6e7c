"""Oracle lower bounds from the true (static, t = 0) map: no planner can do better.

A cell ``x`` is *seen from* ``c`` when it is among the free cells of the scan taken at ``c``
(``sensor.visible_free_cells``), which is also how victims are detected; ``S(x)`` is the set of
reachable cells ``x`` is seen from. Distances are BFS steps on the true map (8-connected, no
corner cutting), as the UAVs move.

* **All victims** (:mod:`swarmctl.planning.victim_bound`): the optimum of the relaxation in
  which the UAVs know the map, start from their start cells, ignore each other, and find a
  victim by standing on a cell of its ``S(v)``: ``min`` over splits of the victims among the
  UAVs and over visiting orders of the longest UAV path. Exact (dynamic programming over victim
  subsets) for up to ``EXACT_VICTIMS`` victims; beyond, the proven bound
  ``max_v min_a d(start_a, S(v))``. None when a victim can never be seen.
* **Whole map**: the largest of five bounds, each proven below or in its module.

  1. *farthest*: ``max_x min_a d(start_a, S(x))`` over reachable cells ``x``.
  2. *reveal*: ``ceil((R - N0) / (n K))``: ``R`` reachable cells, ``N0`` seen from the starts,
     ``n`` UAVs, ``K`` the most cells one move can newly show (``max |vis(c') \\ vis(c)|`` over
     admissible moves ``c -> c'``: what a UAV saw at ``c`` is already known, a hold shows
     nothing new on a static map).
  3. *tree*: ``ceil(MST / n)``, the minimum spanning tree over a root (all start cells, at
     distance 0 from each other) and the sets ``S(x)`` of chosen cells ``x``, edge weights the
     BFS distances between the sets. Every ``S(x)`` must be visited, so the fleet's paths, cut at
     the visits and joined at the root, contain a spanning tree of these nodes whose edges are
     at least the set distances: the paths' total length is at least the MST, the longest path
     at least ``MST / n``. Any choice of cells gives a valid bound; the cells are picked greedily
     (the farthest first, so dead ends are in) at least ``spacing`` steps apart for a few
     spacings, and the largest bound is kept.
  4. *bridges* (:mod:`swarmctl.planning.bridge_bound`): the corridors crossed there and back.
  5. *flow* (:mod:`swarmctl.planning.flow_bound`): the least moves of ``n`` walks from the
     starts whose moves newly show every cell (a linear relaxation), divided by ``n``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse.csgraph import minimum_spanning_tree

from swarmctl.planning.bridge_bound import bridge_bound
from swarmctl.planning.flow_bound import flow_bound
from swarmctl.planning.paths import UNREACHABLE, distance_field
from swarmctl.planning.victim_bound import EXACT_VICTIMS, victim_relaxation
from swarmctl.wire.grid import ACTIONS, Cell, move_allowed
from swarmctl.wire.sensor import SensorModel, visible_free_cells

if TYPE_CHECKING:
    from swarmctl.world import World

#: spacings (steps between chosen cells' sets) tried for the tree bound
SPACINGS = (1, 3, 6, 10)
#: at most this many cells per spacing (the MST needs one BFS per cell)
MAX_TREE_NODES = 400


@dataclass(frozen=True)
class LowerBounds:
    steps_to_all_victims: int | None
    steps_to_full_map: int


class SeenFrom:
    """For every reachable cell ``c``: the flat cells its scan shows (``vis``); and for every
    cell ``x``: ``first[x] = min_a min_{c in S(x)} d(start_a, c)``."""

    def __init__(self, blocked: np.ndarray, starts: Sequence[Cell], sensor: SensorModel) -> None:
        self.blocked = blocked
        self.starts = list(starts)
        self.passable = ~blocked
        cols = blocked.shape[1]
        self.cols = cols
        big = np.iinfo(np.int64).max // 4
        self.big = big
        fields = [distance_field(self.passable, [c]) for c in starts]
        dist = np.stack([np.where(f == UNREACHABLE, big, f.astype(np.int64)) for f in fields])
        self.per_agent = dist
        self.dmin = dist.min(axis=0)
        self.reach = self.dmin < big
        self.vis: dict[int, np.ndarray] = {}
        self.first = np.full(blocked.size, big, dtype=np.int64)
        self.seen_from: dict[int, list[int]] = {}
        for r, c in np.argwhere(self.reach):
            v = visible_free_cells(blocked, (int(r), int(c)), sensor)
            flat = v[:, 0] * cols + v[:, 1]
            here = int(r) * cols + int(c)
            self.vis[here] = flat
            np.minimum.at(self.first, flat, self.dmin[r, c])
            for x in flat.tolist():
                self.seen_from.setdefault(x, []).append(here)

    def cells_of(self, x: int) -> list[Cell]:
        return [divmod(c, self.cols) for c in self.seen_from.get(x, [])]


def lower_bounds(
    world: World, starts: Mapping[str, Cell] | list[Cell], sensor: SensorModel
) -> LowerBounds:
    """Lower bounds of a mission's steps on its static map (see module docstring)."""
    blocked = np.asarray(world.blocked, dtype=bool)
    cells = list(starts.values()) if isinstance(starts, Mapping) else list(starts)
    cells = [(int(r), int(c)) for r, c in cells]
    seen = SeenFrom(blocked, cells, sensor)
    victims = [(int(v[0]), int(v[1])) for v in world.victims]
    return LowerBounds(victims_bound(seen, cells, victims), full_map_bound(seen, len(cells)))


def victims_bound(seen: SeenFrom, starts: list[Cell], victims: list[Cell]) -> int | None:
    if not victims:
        return 0
    sets = [seen.cells_of(v[0] * seen.cols + v[1]) for v in victims]
    if any(not s for s in sets):
        return None
    if len(victims) <= EXACT_VICTIMS:
        return victim_relaxation(seen.passable, starts, sets)
    return max(int(seen.first[v[0] * seen.cols + v[1]]) for v in victims)


def full_map_bound(seen: SeenFrom, n_agents: int) -> int:
    reach_flat = np.flatnonzero(seen.reach.reshape(-1))
    if reach_flat.size == 0:
        return 0
    farthest = int(seen.first[reach_flat].max())
    bridges = bridge_bound(seen.blocked, seen.reach, seen.starts, seen.seen_from)
    others = (reveal_bound(seen, n_agents), tree_bound(seen, n_agents), bridges)
    return max(farthest, *others, flow_bound(seen, n_agents))


def reveal_bound(seen: SeenFrom, n_agents: int) -> int:
    """Bound 2 of the module docstring."""
    reach_flat = np.flatnonzero(seen.reach.reshape(-1))
    seen_at_start = int((seen.first[reach_flat] == 0).sum())
    most = 0
    for here, vis in seen.vis.items():
        a = divmod(here, seen.cols)
        known = set(vis.tolist())
        for dr, dc in ACTIONS[1:]:
            b = (a[0] + dr, a[1] + dc)
            if move_allowed(seen.blocked, a, b):
                nb = seen.vis.get(b[0] * seen.cols + b[1])
                if nb is not None:
                    most = max(most, sum(1 for x in nb.tolist() if x not in known))
    remaining = reach_flat.size - seen_at_start
    if remaining <= 0:
        return 0
    return math.ceil(remaining / (n_agents * most)) if most else 0


def tree_bound(seen: SeenFrom, n_agents: int) -> int:
    """Bound 3 of the module docstring: the largest over :data:`SPACINGS`."""
    reach_flat = np.flatnonzero(seen.reach.reshape(-1))
    order = reach_flat[np.argsort(-seen.first[reach_flat], kind="stable")]
    best = 0
    for spacing in SPACINGS:
        chosen = _spread(seen, order, spacing)
        best = max(best, math.ceil(_mst_weight(seen, chosen) / n_agents))
    return best


def _set_field(seen: SeenFrom, x: int) -> np.ndarray:
    """BFS steps from the nearest cell of ``S(x)`` to every cell (flat, int64, big = none)."""
    field = distance_field(seen.passable, seen.cells_of(x)).reshape(-1).astype(np.int64)
    return np.where(field == UNREACHABLE, seen.big, field)


def _spread(seen: SeenFrom, order: np.ndarray, spacing: int) -> list[tuple[int, np.ndarray]]:
    """Cells (farthest first) whose sets lie at least ``spacing`` steps from the sets of the
    cells already chosen, with their BFS fields; at most :data:`MAX_TREE_NODES`."""
    chosen: list[tuple[int, np.ndarray]] = []
    near = np.full(seen.blocked.size, seen.big, dtype=np.int64)  # steps to the nearest set
    for x in order.tolist():
        if len(chosen) >= MAX_TREE_NODES:
            break
        cells = np.asarray(seen.seen_from[x])
        if chosen and int(near[cells].min()) < spacing:
            continue
        field = _set_field(seen, x)
        chosen.append((x, field))
        np.minimum(near, field, out=near)
    return chosen


def _mst_weight(seen: SeenFrom, chosen: list[tuple[int, np.ndarray]]) -> int:
    """MST over the root (the starts) and the chosen sets, weights = set-to-set BFS steps."""
    m = len(chosen)
    sets = [np.asarray(seen.seen_from[x]) for x, _ in chosen]
    width = max((len(c) for c in sets), default=1)
    padded = np.array([np.pad(c, (0, width - len(c)), mode="edge") for c in sets])
    weights = np.zeros((m + 1, m + 1))
    dmin = seen.dmin.reshape(-1)
    for i, (_, field) in enumerate(chosen):
        weights[0, i + 1] = int(dmin[sets[i]].min())
        weights[i + 1, 1:] = field[padded].min(axis=1)
    # zero-weight edges vanish in a sparse graph: shift every weight by one, remove m after
    tree = minimum_spanning_tree(np.triu(weights + 1.0, k=1))
    return int(round(tree.sum())) - m
