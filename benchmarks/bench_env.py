"""Throughput of ``TunnelRescueParallelEnv``: joint steps per second, 4 UAVs on a 64x64 map, one
core (this process; nothing here uses threads).

    python benchmarks/bench_env.py [--kind maze|roadmap] [--steps 20000] [--repeats 5]

A random agent (uniform over the 9 actions, numpy generator seeded 0) steps the environment,
resetting it whenever the mission ends; each repeat times ``--steps`` joint steps. Side by side
in the same run, the same actions drive ``RescueSim.step`` alone (the bench's engine and truth,
no observations), so the cost of the observations and the PettingZoo dictionaries is the ratio
of the two. Prints medians over the repeats. Target: >= 20,000 joint steps/s.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from swarmctl.envs import TunnelRescueParallelEnv
from swarmctl.envs.worlds import world_mission

TARGET = 20_000
UAVS = 4
SIZE = 64


def _time_env(env: TunnelRescueParallelEnv, steps: int, seed: int, observe: bool) -> float:
    """Joint steps per second over ``steps`` steps (resets, which are rare, included)."""
    rng = np.random.default_rng(seed)
    actions = rng.integers(9, size=(steps, UAVS))
    env.reset(seed=seed)
    agents = env.possible_agents
    sim = env.sim
    t0 = time.perf_counter()
    for k in range(steps):
        if not env.agents:
            env.reset()
        row = actions[k]
        chosen = {a: int(row[i]) for i, a in enumerate(agents) if a in env.agents}
        if observe:
            env.step(chosen)
        else:
            sim.step(chosen)
            env.agents = list(sim.live)
    return steps / (time.perf_counter() - t0)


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
    env_rate, sim_rate = statistics.median(full), statistics.median(bare)
    free = int((~mission.world.blocked).sum())
    print(
        f"{args.kind} {SIZE}x{SIZE} ({free} free cells), {UAVS} UAVs, random actions, "
        f"{args.repeats} x {args.steps} joint steps"
    )
    print(f"env.step (observations, masks, rewards): median {env_rate:,.0f} joint steps/s")
    print(f"RescueSim.step (engine + truth only):    median {sim_rate:,.0f} joint steps/s")
    print(f"observation share of a step: {1 - env_rate / sim_rate:.0%}")
    verdict = (
        "met"
        if env_rate >= TARGET
        else f"NOT met: {env_rate / TARGET:.0%} of it, {TARGET / env_rate:.1f}x short"
    )
    print(f"target >= {TARGET:,} joint steps/s: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
