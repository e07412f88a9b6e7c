"""Latency of one planner decision (`MissionEngine.decide()`) for 8 UAVs on a 128x128 map,
mid-exploration, for every algorithm.

    python benchmarks/bench_decision.py [--kind maze|roadmap] [--warmup 150] [--decisions 400]
        [--algorithms random,gwo,...]

Each algorithm explores the same generated map with the same starts: ``--warmup`` joint steps
untimed, then ``--decisions`` timed ``decide()`` calls (each followed by an untimed
``advance``). All algorithms are measured side by side in one run, so their ratios are
comparable even on a noisy machine; beside the wall clock each decision's CPU time (of this
thread) is printed, which leaves out the time other processes had the core. Target (issue 9):
p99 < 1 ms for every algorithm, also at the end of an exploration (``--warmup 1000``).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from swarmctl.planning.engine import EngineConfig, MissionEngine
from swarmctl.planning.registry import ALGORITHMS, make_planner
from swarmctl.wire.sensor import SensorModel
from swarmctl.world.generate import generate
from swarmctl.world.truth import World

TARGET_P99_MS = 1.0
UAVS = 8
SIZE = 128


def _world(kind: str, seed: int) -> tuple[World, dict[str, tuple[int, int]]]:
    """A generated map, 8 starts on the free cells nearest one corner, 6 victims elsewhere."""
    blocked = generate(kind, seed, rows=SIZE, cols=SIZE)
    free = np.argwhere(~blocked)
    order = np.argsort(free.sum(axis=1), kind="stable")
    starts = {f"uav{i}": (int(free[j][0]), int(free[j][1])) for i, j in enumerate(order[:UAVS])}
    rng = np.random.default_rng(seed)
    far = free[order[len(order) // 2 :]]
    victims = [tuple(int(x) for x in far[k]) for k in rng.choice(len(far), 6, replace=False)]
    return World(blocked, victims, cell_size_m=2.0), starts


def _measure(
    algorithm: str, world: World, starts: dict, warmup: int, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """Wall and CPU milliseconds of each timed decision: on a shared machine the wall clock
    also counts the time the scheduler gave other processes, the thread's CPU time does not."""
    sensor = SensorModel(range_cells=1.0, cell_size_m=world.cell_size_m)
    config = EngineConfig(
        shape=world.shape,
        agents=tuple(starts),
        starts=starts,
        sensor=sensor,
        n_victims=len(world.victims),
        max_steps=warmup + n + 1,
        stop_when="explored",
    )
    engine = MissionEngine(config, planner=make_planner(algorithm, {}, 0))
    engine.start({a: world.observe(c, 0.0, sensor) for a, c in starts.items()})
    latencies = []
    cpu = []
    for step in range(warmup + n):
        if engine.done:
            break
        c0 = time.thread_time()
        t0 = time.perf_counter()
        moves = engine.decide()
        dt = time.perf_counter() - t0
        dc = time.thread_time() - c0
        if step >= warmup:
            latencies.append(dt)
            cpu.append(dc)
        engine.advance({a: world.observe(c, 0.0, sensor) for a, c in moves.items()})
    return np.array(latencies) * 1e3, np.array(cpu) * 1e3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", default="maze", choices=("maze", "roadmap"))
    parser.add_argument("--warmup", type=int, default=150, help="untimed joint steps first")
    parser.add_argument("--decisions", type=int, default=400, help="timed decide() calls")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--algorithms", default=",".join(ALGORITHMS), help="comma-separated (default: all)"
    )
    args = parser.parse_args(argv)

    world, starts = _world(args.kind, args.seed)
    print(
        f"decide() for {UAVS} UAVs on a {SIZE}x{SIZE} {args.kind}, after {args.warmup} "
        f"joint steps, {args.decisions} timed decisions (target p99 < {TARGET_P99_MS} ms)"
    )
    print(
        f"{'algorithm':18s} {'n':>5s} {'median ms':>10s} {'p99 ms':>8s} {'max ms':>8s} "
        f"{'CPU median':>10s} {'CPU p99':>8s}  target (wall p99)"
    )
    status = 0
    for algorithm in args.algorithms.split(","):
        try:
            ms, cpu = _measure(algorithm, world, starts, args.warmup, args.decisions)
        except Exception as exc:  # report a planner failure and go on with the others
            print(f"{algorithm:18s} FAILED: {exc.__class__.__name__}: {exc}")
            status = 1
            continue
        if ms.size == 0:
            print(f"{algorithm:18s} mission ended during warm-up")
            continue
        p99 = float(np.percentile(ms, 99))
        print(
            f"{algorithm:18s} {ms.size:5d} {np.median(ms):10.3f} {p99:8.3f} {ms.max():8.3f} "
            f"{np.median(cpu):10.3f} {np.percentile(cpu, 99):8.3f}  "
            f"{'met' if p99 < TARGET_P99_MS else 'NOT met'}"
        )
    return status


if __name__ == "__main__":
    sys.exit(main())
