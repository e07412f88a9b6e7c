"""Throughput of ``TunnelRescueParallelEnv``: joint steps per second, 4 UAVs on a 64x64 map, one
core (this process; nothing here uses threads).

    python benchmarks/bench_env.py [--kind maze|roadmap] [--steps 20000] [--repeats 5]

A random agent (uniform over the 9 actions, drawn up front as Python ints from a numpy
generator seeded with the repeat's index) steps the environment, resetting it whenever the
mission ends; each repeat times ``--steps`` joint steps. Side by side in the same run, the same
actions drive ``RescueSim.step`` alone (the bench's engine and truth, no observations), so the
cost of the observations and the PettingZoo dictionaries is the ratio of the two (an upper
bound: the second loop retraces the first one's path, so it finds every scan of the world
already cached). Prints medians over the repeats, per wall-clock second and per second of this
process's CPU time (on a machine shared with other jobs the wall figure also counts the time
the process waited for a core; the CPU figure is what one core does). Target: >= 20,000
joint steps/s (wall clock).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np

from swarmctl.envs import TunnelRescueParallelEnv
from swarmctl.envs.worlds import world_mission

TARGET = 20_000
UAVS = 4
SIZE = 64


def _time_env(
    env: TunnelRescueParallelEnv, steps: int, seed: int, observe: bool
) -> tuple[float, float]:
    """Joint steps per wall-clock second and per CPU second over ``steps`` steps (resets,
    which are rare, included)."""
    rng = np.random.default_rng(seed)
    # drawn up front as Python ints: the loop times the environment, not numpy's scalar
    # indexing in the agent
    actions = rng.integers(9, size=(steps, UAVS)).tolist()
    env.reset(seed=seed)
    agents = env.possible_agents
    sim = env.sim
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(steps):
        if not env.agents:
            env.reset()
        row = actions[k]
        chosen = {a: row[i] for i, a in enumerate(agents) if a in env.agents}
        if observe:
            env.step(chosen)
        else:
            sim.step(chosen)
            env.agents = list(sim.live)
    return steps / (time.perf_counter() - t0), steps / (time.process_time() - c0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kind", choices=("maze", "roadmap"), default="maze")
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    if args.steps < 1 or args.repeats < 1:
        ap.error("--steps and --repeats must be >= 1")
    mission = world_mission(
        {"kind": args.kind, "seed": 0, "rows": SIZE, "cols": SIZE}, agents=UAVS, victims=3
    )
    env = TunnelRescueParallelEnv(mission)
    _time_env(env, 2000, 99, True)  # warm the world's and the belief's caches
    full, bare = [], []
    for r in range(args.repeats):
        full.append(_time_env(env, args.steps, r, True))
        bare.append(_time_env(env, args.steps, r, False))
    env_rate, env_cpu = (statistics.median(x) for x in zip(*full, strict=True))
    sim_rate, sim_cpu = (statistics.median(x) for x in zip(*bare, strict=True))
    free = int((~mission.world.blocked).sum())
    print(
        f"{args.kind} {SIZE}x{SIZE} ({free} free cells), {UAVS} UAVs, random actions, "
        f"{args.repeats} x {args.steps} joint steps, load average {os.getloadavg()[0]:.1f}"
    )
    print("joint steps/s, median:                  wall clock   CPU time")
    print(f"env.step (observations, masks, rewards): {env_rate:10,.0f} {env_cpu:10,.0f}")
    print(f"RescueSim.step (engine + truth only):    {sim_rate:10,.0f} {sim_cpu:10,.0f}")
    print(f"observation share of a step: {1 - env_rate / sim_rate:.0%}")
    verdict = (
        "met"
        if env_rate >= TARGET
        else f"NOT met: {env_rate / TARGET:.0%} of it, {TARGET / env_rate:.2f}x short"
    )
    print(f"target >= {TARGET:,} joint steps/s (wall clock): {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
