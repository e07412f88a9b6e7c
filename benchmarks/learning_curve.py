"""Learning curve: does carrying the Q-tables over repeated missions on one map help?

For each learner ``r`` (seed base ``seed0 + 1000 r``) and episode ``k``, one mission is flown
with seed ``base + k`` twice: once starting from the tables the learner saved after episode
``k - 1`` (``planner.qtable_in`` / ``qtable_out``, the path ``simulate.run_mission`` already
has; the saved step counts also carry the epsilon schedule), once from fresh tables, and once
from fresh tables with epsilon fixed at its end value (``epsilon_start = epsilon_end``: a
control that separates the learnt values from the decayed exploration the carried tables also
bring). Prints, per episode, the mean over learners of the steps to all victims and to the
whole map side by side, and the mean of the last 5 episodes against the first 5.

    python benchmarks/learning_curve.py [--mission missions/paper/maze-1.yaml]
        [--episodes 30] [--learners 5] [--seed 0] [--algorithms gwo-iql,iql] [--jobs 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from statistics import mean

import numpy as np

from swarmctl.bench.simulate import run_mission
from swarmctl.mission import Mission, load_mission
from swarmctl.planning.qtable import load_tables
from swarmctl.planning.registry import make_planner

Episode = tuple[int | None, int | None]  # (steps to all victims, steps to the whole map)
SEED_STRIDE = 1000
#: carried tables; fresh tables; fresh tables with epsilon at its end value from the start
MODES = ("carry", "fresh", "fresh-eps")


@dataclasses.dataclass(frozen=True)
class Chain:
    """One learner's K episodes in one of ``MODES``."""

    mission_path: str
    algorithm: str
    seed_base: int
    episodes: int
    mode: str


def run_chain(chain: Chain) -> tuple[list[Episode], int, int, int]:
    """The chain's episodes; at the end, how many Q-values rose above / fell below their
    initial value and how many there are (carry only; zeros otherwise)."""
    mission = load_mission(chain.mission_path).with_planner(chain.algorithm)
    carry = chain.mode == "carry"
    if chain.mode == "fresh-eps":
        end = make_planner(chain.algorithm, mission.planner.params).params.epsilon_end
        mission = mission.with_planner(params={**mission.planner.params, "epsilon_start": end})
    out: list[Episode] = []
    up = down = size = 0
    with tempfile.TemporaryDirectory() as tmp:
        table = Path(tmp) / "q.npz"
        for k in range(chain.episodes):
            spec = dataclasses.replace(
                mission.planner,
                seed=chain.seed_base + k,
                qtable_in=table if carry and k > 0 else None,
                qtable_out=table if carry else None,
            )
            r = run_mission(dataclasses.replace(mission, planner=spec))
            out.append((r.steps_to_all_victims, r.steps_to_full_map))
        if carry:
            q_init = make_planner(chain.algorithm, mission.planner.params).q_init
            qs, _ = load_tables(table)
            up = sum(int(np.count_nonzero(q > q_init)) for q in qs.values())
            down = sum(int(np.count_nonzero(q < q_init)) for q in qs.values())
            size = sum(q.size for q in qs.values())
    return out, up, down, size


def _mean(values: list[int | None]) -> str:
    got = [v for v in values if v is not None]
    if not got:
        return "-"
    text = f"{mean(got):.0f}"
    return text if len(got) == len(values) else f"{text} ({len(got)}/{len(values)})"


def _window(chains: list[list[Episode]], episodes: range, which: int) -> float | None:
    got = [c[k][which] for c in chains for k in episodes if c[k][which] is not None]
    return mean(got) if got else None


def report(algorithm: str, by_mode: dict[str, list[list[Episode]]]) -> None:
    k_total = len(by_mode["carry"][0])
    learners = len(by_mode["carry"])
    print(f"\n{algorithm}: mean over {learners} learners (n/m = reached in n of m runs)")
    heads = [f"{w} {m}" for w in ("victims", "map") for m in MODES]
    print(f"{'ep':>3} | " + " ".join(f"{h:>17}" for h in heads))
    for k in range(k_total):
        cells = [_mean([c[k][w] for c in by_mode[m]]) for w in (0, 1) for m in MODES]
        print(f"{k:>3} | " + " ".join(f"{c:>17}" for c in cells))
    n = min(5, k_total)
    first, last = range(n), range(k_total - n, k_total)
    parts = []
    for label, runs in by_mode.items():
        for w, metric in ((0, "victims"), (1, "map")):
            a, b = _window(runs, first, w), _window(runs, last, w)
            fmt = "-" if a is None or b is None else f"{a:.0f} -> {b:.0f} ({b - a:+.0f})"
            parts.append(f"{label} {metric} {fmt}")
    print(f"{algorithm} first {n} -> last {n} episodes: " + "; ".join(parts))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_mission = Path(__file__).resolve().parent.parent / "missions/paper/maze-1.yaml"
    ap.add_argument("--mission", default=str(default_mission))
    ap.add_argument("--episodes", type=int, default=30)
    ap.add_argument("--learners", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--algorithms", default="gwo-iql,iql")
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args(argv)
    if args.episodes < 1 or args.learners < 1 or args.jobs < 1:
        ap.error("--episodes, --learners and --jobs must be >= 1")
    if args.episodes > SEED_STRIDE:
        ap.error(f"--episodes must be <= {SEED_STRIDE} (learners' seeds would overlap)")
    mission: Mission = load_mission(args.mission)
    algorithms = [a for a in args.algorithms.split(",") if a]
    chains = [
        Chain(args.mission, alg, args.seed + SEED_STRIDE * r, args.episodes, mode)
        for alg in algorithms
        for mode in MODES
        for r in range(args.learners)
    ]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = dict(zip(chains, pool.map(run_chain, chains), strict=True))
    print(
        f"{mission.name}: {len(mission.starts)} UAV(s), {len(mission.world.victims)} victim(s), "
        f"{args.episodes} episodes x {args.learners} learners, seeds {args.seed} + "
        f"{SEED_STRIDE} r + k"
    )
    for alg in algorithms:
        mine = [c for c in chains if c.algorithm == alg]
        report(alg, {m: [results[c][0] for c in mine if c.mode == m] for m in MODES})
        tables = [results[c] for c in mine if c.mode == "carry"]
        print(
            f"{alg} Q-values after {args.episodes} carried episodes, mean per learner: "
            f"{mean(t[1] for t in tables):.0f} above and {mean(t[2] for t in tables):.0f} below "
            f"their initial value, of {tables[0][3]}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
