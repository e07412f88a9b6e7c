"""Paper-suite throughput on the two executors, side by side: this machine's process pool
against a Ray instance started on this machine (127.0.0.1, same cores).

    python benchmarks/bench_executors.py [--runs 20] [--jobs 2]

Runs ``swarmctl bench --suite paper`` (8 algorithms x 6 missions x ``--runs`` runs, seed 0)
through ``run_bench`` once per executor, checks that both give the same records, and prints
the wall time of each (Ray's start-up included and also shown alone) and their ratio.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

from swarmctl.bench.executors import LocalExecutor, RayExecutor
from swarmctl.bench.runs import BenchConfig, run_bench, suite_missions
from swarmctl.planning.registry import ALGORITHMS


def _records(result):
    out = []
    for s in result.scenarios:
        for r in s.records:
            d = dataclasses.asdict(r)
            d.pop("compute_time_s")
            d["explored_curve"] = d["explored_curve"].tolist()
            d["moves_curve"] = d["moves_curve"].tolist()
            out.append(d)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    config = BenchConfig(
        missions=tuple(suite_missions("paper")),
        algorithms=ALGORITHMS,
        runs=args.runs,
        seed=0,
        jobs=args.jobs,
    )
    total = len(config.missions) * len(config.algorithms) * config.runs
    t0 = time.perf_counter()
    local = run_bench(config, executor=LocalExecutor(args.jobs))
    local_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    ray_executor = RayExecutor("local", num_cpus=args.jobs)
    start_s = time.perf_counter() - t0
    try:
        on_ray = run_bench(config, executor=ray_executor)
    finally:
        ray_executor.close()
    ray_s = time.perf_counter() - t0
    same = _records(local) == _records(on_ray)
    print(f"paper suite, {total} runs, {args.jobs} CPUs")
    print(f"local pool ({args.jobs} processes): {local_s:.1f} s wall, {total / local_s:.1f} runs/s")
    print(
        f"Ray on 127.0.0.1 ({args.jobs} CPUs): {ray_s:.1f} s wall incl. {start_s:.1f} s start-up, "
        f"{total / ray_s:.1f} runs/s"
    )
    print(f"Ray / local wall time: {ray_s / local_s:.2f}; records identical: {same}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
