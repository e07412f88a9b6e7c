"""The whole paper suite, as `swarmctl bench --suite paper` runs it: wall time, decisions per
second and peak memory.

    python benchmarks/bench_suite.py [--runs 20] [--jobs 2]

Target (issue 9): all algorithms (the paper's 8 and ``coordinated``) x 6 scenarios x 20 runs in
under 30 s with 2 jobs.
"""

from __future__ import annotations

import argparse
import resource
import sys

from swarmctl.bench.runs import BenchConfig, computed_once, run_bench, suite_missions
from swarmctl.planning.registry import ALGORITHMS

TARGET_WALL_S = 30.0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    missions = tuple(suite_missions("paper"))
    config = BenchConfig(
        missions, tuple(ALGORITHMS), runs=args.runs, seed=args.seed, jobs=args.jobs
    )
    result = run_bench(config)
    runs = len(missions) * len(ALGORITHMS) * args.runs
    # a planner that draws nothing from its seed is computed once per scenario (its runs are
    # one run, repeated): count what was computed
    computed = {
        alg: [
            r
            for s in result.scenarios
            for r in s.by_algorithm(alg)
            if not computed_once(alg, s.victims_drawn) or r.run == 0
        ]
        for alg in ALGORITHMS
    }
    per_algorithm = {alg: sum(r.compute_time_s for r in rs) for alg, rs in computed.items()}
    computed_runs = sum(len(rs) for rs in computed.values())
    decisions = sum(r.decisions for rs in computed.values() for r in rs)
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    self_kb, child_kb = own.ru_maxrss, children.ru_maxrss  # KiB on Linux; largest child
    cpu_s = own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime
    print(
        f"paper suite: {len(missions)} scenarios x {len(ALGORITHMS)} algorithms x "
        f"{args.runs} runs = {runs} runs, --jobs {args.jobs}"
    )
    print(
        f"wall time          {result.wall_time_s:8.1f} s   (target < {TARGET_WALL_S:.0f} s: "
        f"{'met' if result.wall_time_s < TARGET_WALL_S else 'NOT met'})"
    )
    print(
        f"CPU time           {cpu_s:8.1f} s   ({cpu_s / (args.jobs * result.wall_time_s):.0%} of "
        f"{args.jobs} CPUs over the wall time; less means other load on the machine)"
    )
    once = [alg for alg in ALGORITHMS if computed_once(alg, victims_drawn=False)]
    print(
        f"runs computed      {computed_runs:8d}   (the others repeat the one run of a planner "
        f"that draws nothing from its seed: {', '.join(once)})"
    )
    print(f"UAV decisions      {decisions:8d}   (computed; one per live UAV per joint step)")
    print(f"decisions / s      {decisions / result.wall_time_s:8.0f}   (wall, all workers)")
    print(
        f"peak RSS           {self_kb / 1024:8.1f} MiB main, {child_kb / 1024:.1f} MiB "
        "largest worker"
    )
    print("planner compute time per algorithm (s, summed over its runs):")
    for alg, seconds in sorted(per_algorithm.items(), key=lambda kv: -kv[1]):
        print(f"  {alg:18s} {seconds:8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
