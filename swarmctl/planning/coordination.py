"""Fleet-wide target assignment on the shared belief (the ``coordinated`` planner, and the
coordinated guide of ``gwo-iql``).

Whenever some UAV needs a target (it saw its target, was refused or collided), the reachable
frontier cells are grouped into clusters (square bins of ``cluster_cells`` cells, the size of
about two sensor footprints, as TARE groups its exploration sub-spaces). Each live UAV's path
distance to each cluster is read from one BFS tree per UAV. The cost of cluster ``k`` for UAV
``a`` is::

    C[a, k] = steps(a, k) + w_pocket * cells(k) - hysteresis * [k holds a's current target]

with ``cells(k)`` the frontier cells of the cluster ``a`` reaches (small pockets first: the
nearest-frontier rule leaves them behind and pays the way back later).

The UAVs are assigned to distinct clusters by the optimal (Hungarian) assignment,
``scipy.optimize.linear_sum_assignment`` (Burgard et al. 2005 assign targets jointly; the
Hungarian method replaces their greedy sequential choice). UAVs left over when there are fewer
clusters than UAVs are assigned again over the clusters, each cluster already taken costing
``share_penalty`` more per UAV holding it: a UAV that finished its region helps the others.
The other UAVs take part in that assignment too: a UAV keeps its current target while its
cluster stays assigned to it (hysteresis, so it does not dither between cells of one cluster);
otherwise it takes the nearest cell of its cluster that no other UAV targets.

With ``route_fleet`` set, fleets up to that size plan routes instead: each UAV's clusters in
visiting order (:func:`swarmctl.planning.route.plan_routes`, TARE's global tour split over
the fleet, min-max), a UAV committed to its current cluster as the first of its route, the
distances between clusters from one BFS (:func:`cluster_distances`). Off by default: it
measured no better than the assignment (``docs/algorithms.md``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path

from swarmctl.planning.belief import FREE, BeliefMap
from swarmctl.planning.compiled import Tree, allowed_moves, face_table, offered
from swarmctl.planning.navigation import Goal, Navigator, Route
from swarmctl.planning.params import require
from swarmctl.planning.route import UNREACHABLE, plan_routes
from swarmctl.planning.scoring import footprint_radius
from swarmctl.planning.view import PlannerView
from swarmctl.wire.grid import ACTIONS


@dataclass(frozen=True)
class CoordinationParams:
    """Parameters of the fleet-wide assignment."""

    cluster_cells: int = 0
    """Side of the square bins that group frontier cells (0 = 2 x sensor footprint + 2)."""
    hysteresis_steps: float = 4.0
    """A UAV's current cluster costs this many steps less (it switches only for a clearly
    better one)."""
    share_penalty: float = 20.0
    """Extra cost per UAV already assigned to a cluster, for the UAVs left over."""
    route_fleet: int = 0
    """Fleets of at most this many live UAVs follow routes: each UAV's clusters ordered as a
    min-max route (:mod:`swarmctl.planning.route`), the UAV going to the first of its route;
    larger fleets take one cluster per UAV by the one-to-one assignment of ``C``. 0 (the
    default) = never: routes measured no better on the suites (``docs/algorithms.md``)."""
    w_pocket: float = 1.0
    """Steps added per frontier cell of the cluster: small pockets (dead ends, corners) are
    cleared before the UAV moves on, instead of being left behind for a long way back."""

    def check(self) -> None:
        require(self.cluster_cells >= 0, "cluster_cells", "must be >= 0")
        require(self.hysteresis_steps >= 0, "hysteresis_steps", "must be >= 0")
        require(self.share_penalty >= 0, "share_penalty", "must be >= 0")
        require(self.w_pocket >= 0, "w_pocket", "must be >= 0")
        require(self.route_fleet >= 0, "route_fleet", "must be >= 0")


def cluster_side(params: CoordinationParams, belief: BeliefMap) -> int:
    return params.cluster_cells or 2 * footprint_radius(belief) + 2


def cluster_distances(
    belief: BeliefMap, front: np.ndarray, label: np.ndarray, n_clusters: int
) -> np.ndarray:
    """Steps between clusters on the known-free cells, ``(n, n)``, ``UNREACHABLE`` where no
    path joins them; ``label`` is the cluster of each cell of ``front`` (-1: none).

    One BFS from one approach cell per cluster (the one nearest the cluster's centre) splits
    the free cells into the clusters' regions (each cell to the source it is nearest to, a
    geodesic Voronoi partition); two regions that touch give an edge of the two cells'
    distances plus the step between them, and shortest paths over those edges (Dijkstra on
    the cluster graph) the distances: each one the length of a real path between the two
    sources, so never below the shortest one, and equal to it where that path crosses no
    third region. One whole-map BFS instead of one per cluster.
    """
    graph = belief.graph
    size = graph.size
    free = np.append(np.frombuffer(belief.cells, dtype=np.uint8) == FREE, False)
    faces = face_table(graph.shape)[front]
    ok = free[faces] & (label >= 0)[:, None]
    cells = faces[ok]
    owners = np.broadcast_to(label[:, None], faces.shape)[ok]
    # one source per cluster: with several, a path through a third region would not pay the
    # way between that region's sources, and a distance could be below any real path's
    cols = graph.shape[1]
    r, c = np.divmod(front, cols)
    mine = label >= 0
    count = np.bincount(label[mine], minlength=n_clusters)
    centre_r = np.bincount(label[mine], r[mine], n_clusters) / np.maximum(count, 1)
    centre_c = np.bincount(label[mine], c[mine], n_clusters) / np.maximum(count, 1)
    cr, cc = np.divmod(cells, cols)
    off = (cr - centre_r[owners]) ** 2 + (cc - centre_c[owners]) ** 2
    pick = np.lexsort((cells, off, owners))
    chosen = pick[np.flatnonzero(np.diff(owners[pick], prepend=-1))]  # one per cluster
    sources, first = np.unique(cells[chosen], return_index=True)
    owner = np.full(size + 1, -1, dtype=np.int64)
    owner[sources] = owners[chosen][first]
    tree = belief.paths.search(sources.tolist(), frozenset(), 0).parent
    assert isinstance(tree, Tree)  # a search with no cut-off is the compiled tree
    # the source every cell descends from, by pointer jumping up the BFS parents
    up = tree.pred.astype(np.int64)
    up[up < 0] = size
    up[sources] = sources
    up[size] = size
    while True:
        nxt = up[up]
        if np.array_equal(nxt, up):
            break
        up = nxt
    region = owner[up]
    dist = np.zeros(size + 1, dtype=np.int64)
    dist[tree.order] = tree.distances(np.arange(tree.order.size))
    moves = allowed_moves(free[:size].reshape(graph.shape)).reshape(size, 8)
    weight = np.zeros((n_clusters, n_clusters))
    for k, (dr, dc) in enumerate(ACTIONS[1:]):
        u = np.flatnonzero(moves[:, k] & (region[:size] >= 0))
        v = u + dr * cols + dc
        a, b = region[u], region[v]
        cross = (a != b) & (b >= 0)
        a, b, w = a[cross], b[cross], dist[u[cross]] + dist[v[cross]] + 1
        if w.size:
            pair = a * n_clusters + b
            order = np.lexsort((w, pair))
            pair, w = pair[order], w[order]
            head = np.flatnonzero(np.diff(pair, prepend=-1))
            flat = weight.reshape(-1)
            cur = flat[pair[head]]
            flat[pair[head]] = np.where(cur > 0, np.minimum(cur, w[head]), w[head])
    out = shortest_path(csr_matrix(weight), method="D", directed=False)
    # a cluster whose source another cluster got (the same approach cell) is where that is
    alias = owner[cells[chosen]]
    out = out[np.ix_(alias, alias)]
    out[~np.isfinite(out)] = UNREACHABLE
    return out


def assign_clusters(
    cost: np.ndarray, share_penalty: float, load: np.ndarray | None = None
) -> list[int]:
    """Cluster index per agent (row): optimal one-to-one assignment first, then the agents left
    over in rounds, each taken cluster costing ``share_penalty`` more per agent holding it
    (``load``: agents already holding each cluster before the first round)."""
    n_agents, n_clusters = cost.shape
    out = [-1] * n_agents
    load = np.zeros(n_clusters) if load is None else load.copy()
    left = list(range(n_agents))
    while left:
        sub = cost[left] + share_penalty * load[None, :]
        rows, cols = linear_sum_assignment(sub)
        for r, k in zip(rows.tolist(), cols.tolist(), strict=True):
            out[left[r]] = k
            load[k] += 1
        left = [a for i, a in enumerate(left) if i not in set(rows.tolist())]
    return out


class Coordinator:
    """Chooses every live UAV's target frontier cell jointly (see the module docstring)."""

    def __init__(self, params: CoordinationParams) -> None:
        self.params = params
        self.targets: dict[str, int] = {}

    def reset(self) -> None:
        self.targets = {}

    def assign(self, view: PlannerView, nav: Navigator) -> dict[str, int]:
        """Target frontier cell per live UAV with a reachable frontier; routes of UAVs whose
        target changed are dropped from ``nav`` so that it routes them anew."""
        belief = view.belief
        cols = belief.shape[1]
        side = cluster_side(self.params, belief)
        agents = list(view.order)
        for a in agents:  # the navigator's own reactions, done first so they count here
            if a in view.collided:
                route = nav.routes.pop(a, None)
                if route is not None:
                    belief.blacklist.add(route.target)
            if a in view.refused:
                nav.routes.pop(a, None)
        live_front = belief.frontier.cells - belief.blacklist
        if not live_front:
            self.targets = {}
            return self.targets
        if not self._needed(view, nav, live_front):
            return self.targets
        self.targets = {}
        # per agent: its reachable frontier cells in distance order, their distances and
        # cluster keys; per cluster its nearest cell (the first in that order) and cell count
        rows = belief.shape[0]
        bins = -(-cols // side)
        n_keys = -(-rows // side) * bins
        n = len(agents)
        found = []
        steps = np.full((n, n_keys), UNREACHABLE)
        pocket = np.zeros((n, n_keys))
        front = np.sort(np.fromiter(live_front, dtype=np.int64, count=len(live_front)))
        faces = face_table(belief.shape)[front]
        reached = self._reached(view, agents, front, faces)
        for i, a in enumerate(agents):
            cells, dist, _ = reached[i]
            r, c = np.divmod(cells, cols)
            keys = (r // side) * bins + c // side
            first = np.full(n_keys, -1, dtype=np.int64)
            first[keys[::-1]] = np.arange(keys.size)[::-1]  # the last write wins: the nearest
            hit = first >= 0
            steps[i, hit] = dist[first[hit]]
            pocket[i] = self.params.w_pocket * np.bincount(keys, minlength=n_keys)
            found.append((cells, keys, reached[i][2]))
        present = np.flatnonzero((steps < UNREACHABLE).any(axis=0))
        if present.size == 0:
            return self.targets
        steps = steps[:, present]
        cost = steps + pocket[:, present]
        current: dict[str, int] = {}
        for i, a in enumerate(agents):
            route = nav.routes.get(a)
            if route is not None and route.target in live_front:
                r, c = divmod(route.target, cols)
                key = (r // side) * bins + c // side
                k = int(np.searchsorted(present, key))
                if k < present.size and present[k] == key and steps[i, k] < UNREACHABLE:
                    current[a] = k
                    cost[i, k] -= self.params.hysteresis_steps
        if len(agents) <= self.params.route_fleet:
            picks = self._route_picks(belief, agents, front, steps, present, current, cost)
        else:
            picks = assign_clusters(cost, self.params.share_penalty)
        taken: set[int] = set()
        for i, a in enumerate(agents):
            k = picks[i]
            if k < 0 or steps[i, k] >= UNREACHABLE:
                nav.drop(a)  # no reachable frontier for this UAV
                continue
            route = nav.routes.get(a)
            if current.get(a) == k and route is not None and route.target not in taken:
                self.targets[a] = route.target
            else:
                nav.drop(a)
                cells, keys, path_to = found[i]
                mine = np.flatnonzero(keys == present[k])
                free = [j for j in mine.tolist() if int(cells[j]) not in taken]
                j = free[0] if free else int(mine[0])
                self.targets[a] = int(cells[j])
                if path_to is not None and a not in view.collided:
                    path = path_to(j)
                    if path:
                        nav.routes[a] = Route(self.targets[a], path)
            taken.add(self.targets[a])
        return self.targets

    def _route_picks(
        self,
        belief: BeliefMap,
        agents: list[str],
        front: np.ndarray,
        steps: np.ndarray,
        present: np.ndarray,
        current: dict[str, int],
        cost: np.ndarray,
    ) -> list[int]:
        """Each agent's first cluster of its route (:func:`route.plan_routes`); agents left
        without a route (fewer clusters than agents) help: assigned like the rest over
        the clusters, each costing ``share_penalty`` more per agent already going there."""
        side = cluster_side(self.params, belief)
        cols = belief.shape[1]
        r, c = np.divmod(front, cols)
        keys = (r // side) * (-(-cols // side)) + c // side
        k = np.searchsorted(present, keys)
        k[k >= present.size] = 0
        label = np.where(present[k] == keys, k, -1)
        between = cluster_distances(belief, front, label, present.size)
        service = self.params.w_pocket * np.bincount(label[label >= 0], minlength=present.size)
        first = [current.get(a, -1) for a in agents]  # hysteresis: a UAV keeps its cluster
        routes = plan_routes(steps, between, service, first)
        picks = [route[0] if route else -1 for route in routes]
        idle = [i for i, p in enumerate(picks) if p < 0]
        if idle:
            load = np.bincount([p for p in picks if p >= 0], minlength=present.size)
            helping = assign_clusters(cost[idle], self.params.share_penalty, load.astype(float))
            for i, p in zip(idle, helping, strict=True):
                picks[i] = p
        return picks

    @staticmethod
    def _reached(
        view: PlannerView, agents: list[str], front: np.ndarray, faces: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray, Callable[[int], list[int]] | None]]:
        """Per agent: its reachable frontier cells (of ``front``, whose edge neighbours are
        ``faces``) in the order its search meets them, their path distances, and the path to
        the ``j``-th of them: what ``nav.search(view, agent, 0)`` reports and the route it
        then takes, read from the same cached tree without building the list of every goal.
        A UAV whose move was refused searches around the other UAVs and is given no path:
        the navigator replans it itself, around them."""
        belief = view.belief
        graph = belief.graph
        out: list[tuple[np.ndarray, np.ndarray, Callable[[int], list[int]] | None]] = []
        for a in agents:
            refused = a in view.refused
            avoid: frozenset[int] = frozenset()
            if refused:
                avoid = frozenset(graph.index(c) for c in view.others(a))
            start = graph.index(view.positions[a])
            tree = belief.paths.search([start], frozenset(), 0, avoid).parent
            assert isinstance(tree, Tree)  # a search with no cut-off is the compiled tree
            rank, at = offered(tree, faces)
            out.append((front[rank], tree.distances(at), None if refused else _paths(tree, at)))
        return out

    def _needed(self, view: PlannerView, nav: Navigator, live_front: set[int]) -> bool:
        """A new assignment is due when some UAV has no valid route (it saw its target, was
        refused or collided, or joined): otherwise every UAV keeps its target (hysteresis)."""
        for a in view.order:
            route = nav.routes.get(a)
            if route is None or route.target not in live_front or self.targets.get(a) is None:
                return True
        return False

    def choose(self, agent: str, goals: Sequence[Goal]) -> int | None:
        """Index in ``goals`` of the agent's assigned target (None = hold: nothing assigned)."""
        target = self.targets.get(agent)
        if target is None:
            return None
        for n, goal in enumerate(goals):
            if goal[0] == target:
                return n
        return 0 if goals else None


def _paths(tree: Tree, at: np.ndarray) -> Callable[[int], list[int]]:
    """The path to the goal offered from position ``at[j]`` of ``tree``."""

    def path_to(j: int) -> list[int]:
        return tree.path_to(int(tree.order[at[j]]))

    return path_to
