"""Whole-grid distance field (8-neighbourhood, no corner cutting) three ways, on generated mazes
and roadmaps of 30x30 and 128x128: the plain-Python BFS (``paths.search``), a numpy wavefront
(one vectorised step per distance layer) and the compiled BFS behind ``paths.distance_field``
(``scipy.sparse.csgraph``). All three must agree; prints the median time of each.

    python benchmarks/bench_paths.py [--repeat 20]

``scipy.ndimage`` is not a fourth candidate: a dilation's structuring element cannot express
"a diagonal needs both side cells free", so it reduces to the same per-layer loop as the numpy
wavefront.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from swarmctl.planning.paths import UNREACHABLE, distance_field, grid_graph, search
from swarmctl.wire.grid import ACTIONS
from swarmctl.world.generate import generate


def python_bfs(passable: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    graph = grid_graph(passable.shape)
    ok = bytearray(passable.astype(np.uint8).tobytes())
    tree = search(graph, ok, 1, [graph.index(source)])
    dist = np.full(passable.size, UNREACHABLE, dtype=np.int32)
    layer, d = [graph.index(source)], 0
    children: dict[int, list[int]] = {}
    for v, u in tree.parent.items():
        children.setdefault(u, []).append(v)
    while layer:  # distances from the BFS tree, layer by layer
        dist[layer] = d
        layer = [v for u in layer for v in children.get(u, ())]
        d += 1
    return dist.reshape(passable.shape)


def numpy_wavefront(passable: np.ndarray, source: tuple[int, int]) -> np.ndarray:
    rows, cols = passable.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = passable
    dist = np.full((rows + 2, cols + 2), UNREACHABLE, dtype=np.int32)
    front = np.zeros_like(pad)
    front[source[0] + 1, source[1] + 1] = True
    dist[front] = 0
    d = 0
    while front.any():
        d += 1
        new = np.zeros_like(pad)
        for dr, dc in ACTIONS[1:]:
            moved = np.roll(front, (dr, dc), axis=(0, 1))
            if dr and dc:  # both side cells of the diagonal, seen from the target
                moved &= np.roll(pad, (dr, 0), axis=(0, 1)) & np.roll(pad, (0, dc), axis=(0, 1))
            new |= moved
        new &= pad & (dist == UNREACHABLE)
        dist[new] = d
        front = new
    return dist[1:-1, 1:-1]


def _median_s(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args(argv)
    print(f"{'map':16s} {'free':>6s} {'python ms':>10s} {'numpy ms':>9s} {'compiled ms':>12s}")
    for size in (30, 128):
        for kind in ("maze", "roadmap"):
            passable = ~generate(kind, 1, rows=size, cols=size)
            source = tuple(int(x) for x in np.argwhere(passable)[0])
            ref = distance_field(passable, [source])
            for fn in (python_bfs, numpy_wavefront):
                if not np.array_equal(fn(passable, source), ref):
                    raise SystemExit(f"{fn.__name__} disagrees on the {size} {kind}")
            runs = (
                lambda: python_bfs(passable, source),  # noqa: B023 (called in this iteration)
                lambda: numpy_wavefront(passable, source),  # noqa: B023
                lambda: distance_field(passable, [source]),  # noqa: B023
            )
            t = [_median_s(run, args.repeat) for run in runs]
            print(
                f"{kind + ' ' + str(size):16s} {int(passable.sum()):6d} {t[0] * 1e3:10.3f} "
                f"{t[1] * 1e3:9.3f} {t[2] * 1e3:12.3f}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
