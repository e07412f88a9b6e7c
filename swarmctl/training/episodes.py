"""Training: the paper's learners flown over repeated missions, carrying their Q-tables.

Each learner ``r`` flies episodes ``k = 0 .. N-1`` of one mission with seed
``seed + 1000 r + k``, starting every episode from the tables it saved after the previous one
(``planner.qtable_in`` / ``qtable_out``: the same files and code ``bench --qtables`` and ``fly``
use, so the epsilon schedule's step counts carry over too). The baseline flies the same seeds
from fresh tables, which is what tells whether the carried tables help. Learners run in
parallel, episodes in order.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from swarmctl.bench.executors import LocalExecutor
from swarmctl.bench.simulate import run_mission
from swarmctl.errors import UserError
from swarmctl.mission import Mission, load_mission
from swarmctl.planning.registry import ALGORITHMS, learns

SEED_STRIDE = 1000
MODES = ("carried", "fresh")
LEARNING_ALGORITHMS = tuple(a for a in ALGORITHMS if learns(a))


@dataclass(frozen=True)
class TrainConfig:
    """What to train.

    Attributes:
        missions: mission files (one set of tables each).
        algorithm: a learning planner (``LEARNING_ALGORITHMS``).
        episodes: missions flown in a row per learner.
        learners: independent learners (seeds) for the curve's band; learner 0's tables are
            the ones saved.
        seed: seed of learner 0's episode 0.
        stop_when: ``victims`` (an episode ends at the last victim) or ``explored``.
        baseline: also fly every episode from fresh tables.
        jobs: worker processes.
    """

    missions: tuple[Path, ...]
    algorithm: str = "gwo-iql"
    episodes: int = 30
    learners: int = 3
    seed: int = 0
    stop_when: str = "victims"
    baseline: bool = True
    jobs: int = 1

    def __post_init__(self) -> None:
        if self.algorithm not in LEARNING_ALGORITHMS:
            raise UserError(
                f"--algorithm: {self.algorithm!r} learns no Q-table "
                f"(learners: {', '.join(LEARNING_ALGORITHMS)})"
            )
        if not 1 <= self.episodes <= SEED_STRIDE:
            raise UserError(f"--episodes: must be in 1..{SEED_STRIDE}, got {self.episodes}")
        if self.seed < 0:
            raise UserError(f"--seed: must be >= 0, got {self.seed}")
        if self.learners < 1:
            raise UserError(f"--learners: must be at least 1, got {self.learners}")
        if self.jobs < 1:
            raise UserError(f"--jobs: must be at least 1, got {self.jobs}")

    @property
    def modes(self) -> tuple[str, ...]:
        return MODES if self.baseline else MODES[:1]

    def seed_of(self, learner: int, episode: int) -> int:
        return self.seed + SEED_STRIDE * learner + episode


@dataclass(frozen=True)
class EpisodeResult:
    """One flown episode; step counts are joint steps, None where not reached."""

    mission: str
    mode: str
    learner: int
    episode: int
    seed: int
    steps: int
    steps_to_all_victims: int | None
    done_reason: str


@dataclass(frozen=True)
class TrainResult:
    config: TrainConfig
    names: tuple[str, ...]
    episodes: tuple[EpisodeResult, ...]
    wall_time_s: float

    def curve(self, mission: str, mode: str) -> list[list[int | None]]:
        """``[episode][learner]`` steps to all victims."""
        out: list[list[int | None]] = [
            [None] * self.config.learners for _ in range(self.config.episodes)
        ]
        for e in self.episodes:
            if e.mission == mission and e.mode == mode:
                out[e.episode][e.learner] = e.steps_to_all_victims
        return out


def fly_episode(
    path: str,
    algorithm: str,
    seed: int,
    stop_when: str,
    table_in: str | None,
    table_out: str | None,
) -> tuple[int, int | None, str]:
    """Worker entry point: one mission from ``table_in`` (None = fresh), saving ``table_out``."""
    mission = load_mission(path)
    spec = dataclasses.replace(
        mission.with_planner(algorithm, seed).planner,
        params=mission.planner.params if algorithm == mission.planner.algorithm else {},
        qtable_in=None if table_in is None else Path(table_in),
        qtable_out=None if table_out is None else Path(table_out),
    )
    r = run_mission(dataclasses.replace(mission, planner=spec), stop_when=stop_when)
    return r.steps, r.steps_to_all_victims, r.done_reason


def tables_path(out: Path, mission: Mission, several: bool) -> Path:
    """Where the tables of ``mission`` go: ``out`` itself, or ``out/<name>.npz`` for several
    missions (the layout ``bench --qtables DIR`` reads)."""
    return out / f"{mission.name}.npz" if several else out


def train(
    config: TrainConfig,
    out: Path,
    progress: Callable[[int, int], None] | None = None,
) -> TrainResult:
    """Fly every episode, save learner 0's final tables of each mission under ``out``."""
    t0 = time.perf_counter()
    missions = [load_mission(p) for p in config.missions]
    names = tuple(m.name for m in missions)
    if len(set(names)) != len(names):
        raise UserError("two missions share a name: their tables would overwrite each other")
    several = len(missions) > 1
    executor = LocalExecutor(config.jobs)
    results: list[EpisodeResult] = []
    total = len(missions) * config.learners * config.episodes * len(config.modes)
    with tempfile.TemporaryDirectory(prefix="swarmctl-train-") as tmp:

        def table(m: int, r: int) -> str:
            return str(Path(tmp) / f"{m}-{r}.npz")

        for k in range(config.episodes):
            keys = [
                (m, r, mode)
                for m in range(len(missions))
                for r in range(config.learners)
                for mode in config.modes
            ]
            tasks = []
            for m, r, mode in keys:
                carried = mode == "carried"
                tasks.append(
                    (
                        fly_episode,
                        (
                            str(config.missions[m]),
                            config.algorithm,
                            config.seed_of(r, k),
                            config.stop_when,
                            table(m, r) if carried and k > 0 else None,
                            table(m, r) if carried else None,
                        ),
                    )
                )
            for i, (steps, steps_all, reason) in executor.run(tasks):
                m, r, mode = keys[i]
                results.append(
                    EpisodeResult(
                        names[m], mode, r, k, config.seed_of(r, k), steps, steps_all, reason
                    )
                )
                if progress is not None:
                    progress(len(results), total)
        if several:
            out.mkdir(parents=True, exist_ok=True)
        for m, mission in enumerate(missions):
            shutil.copyfile(table(m, 0), tables_path(out, mission, several))
    results.sort(key=lambda e: (names.index(e.mission), e.mode, e.learner, e.episode))
    return TrainResult(config, names, tuple(results), time.perf_counter() - t0)
