"""Run planners headless on missions, many times, in a process pool.

Run ``r`` of a scenario uses seed ``seed + r`` and results are put back in (scenario,
algorithm, run) order, so the numbers do not depend on the number of worker processes or on
which finished first. Work goes to the pool in chunks of runs of one mission and algorithm: a
worker loads each mission file once and sends back a compact :class:`RunRecord` per run
(the coverage curve as an int32 array, no trace).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from swarmctl.bench.executors import LocalExecutor, RayExecutor
from swarmctl.bench.simulate import run_mission
from swarmctl.errors import UserError
from swarmctl.mission import Mission, load_mission
from swarmctl.planning.oracle import SeenFrom, lower_bounds, victims_bound
from swarmctl.planning.qtable import load_tables
from swarmctl.planning.registry import learns, make_planner, seed_free
from swarmctl.wire.grid import Cell

#: Explored-cell checkpoints (joint steps) of the paper's Table 1 and Table 2.
SINGLE_AGENT_MARKS: tuple[int, int] = (50, 100)
MULTI_AGENT_MARKS: tuple[int, int] = (100, 200)
#: Where the victims are: as the mission file says, or drawn per run (``--victims random``).
VICTIM_PLACEMENTS = ("file", "random")
#: Chunks per worker: enough to balance uneven runs, few enough to keep pickling small.
_CHUNKS_PER_JOB = 4

ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class BenchConfig:
    """What to run.

    Attributes:
        missions: mission files, in table order.
        algorithms: planner names (``swarmctl.planning.registry.ALGORITHMS``).
        runs: repetitions per mission and algorithm; run ``r`` uses seed ``seed + r``.
        seed: seed of run 0.
        jobs: worker processes (1 runs everything in this process).
        max_steps: overrides each mission's ``limits.max_steps`` when set.
        qtables: Q-tables (a ``.npz`` file or a directory of them, one per mission name) the
            learning planners start from instead of fresh tables.
        victims: ``file`` (the mission's placement, which may itself be drawn per run) or
            ``random`` (every mission's victim count drawn per run from the run's seed).
    """

    missions: tuple[Path, ...]
    algorithms: tuple[str, ...]
    runs: int = 20
    seed: int = 0
    jobs: int = 1
    max_steps: int | None = None
    qtables: Path | None = None
    victims: str = "file"

    def __post_init__(self) -> None:
        if self.victims not in VICTIM_PLACEMENTS:
            raise ValueError(f"victims must be one of {VICTIM_PLACEMENTS}, got {self.victims!r}")

    def qtables_for(self, mission: Mission) -> Path | None:
        """Tables the learners start from on ``mission``: the file ``qtables``, or
        ``<mission name>.npz`` in the directory ``qtables`` (what ``swarmctl train`` writes)."""
        if self.qtables is None or not self.qtables.is_dir():
            return self.qtables
        return self.qtables / f"{mission.name}.npz"


@dataclass(frozen=True)
class RunRecord:
    """The outcome of one run, as small as the statistics and figures need.

    ``steps_*`` are joint steps, ``moves_*`` the moves of all UAVs summed up to the same
    point; ``None`` means the run did not reach that point. ``bound_all_victims`` is the
    oracle's bound for this run's victims.
    """

    algorithm: str
    run: int
    seed: int
    steps: int
    steps_to_first_victim: int | None
    steps_to_all_victims: int | None
    steps_to_full_map: int | None
    moves_to_first_victim: int | None
    moves_to_all_victims: int | None
    moves_to_full_map: int | None
    explored_curve: np.ndarray  # int32, known-free cells after each joint step, [0] = start
    moves_curve: np.ndarray  # int32, moves summed over the UAVs after each joint step
    reachable_cells: int
    collisions: int
    revisits: int
    decisions: int
    compute_time_s: float
    mission_time_s: float
    success: bool
    done_reason: str
    bound_all_victims: int | None

    def explored_at(self, step: int) -> int:
        """Known-free cells after ``step`` joint steps (the final value if the run ended first)."""
        return int(self.explored_curve[min(step, len(self.explored_curve) - 1)])

    def explored_after_moves(self, moves: int) -> int:
        """Known-free cells after the joint step in which the UAVs' summed moves reached
        ``moves`` (the final value if they never did)."""
        step = int(np.searchsorted(self.moves_curve, moves))
        return self.explored_at(step)


@dataclass(frozen=True)
class LowerBound:
    """The oracle's lower bounds in joint steps (None where the oracle gives none; for victims
    drawn per run, the bound is per run: :attr:`RunRecord.bound_all_victims`)."""

    steps_to_all_victims: int | None
    steps_to_full_map: int | None


@dataclass(frozen=True)
class ScenarioRuns:
    """All runs of one mission, ordered by algorithm (config order) then run index."""

    name: str
    path: Path
    agents: int
    victims: int
    max_steps: int
    step_duration_s: float
    lower_bound: LowerBound
    records: tuple[RunRecord, ...]
    victims_drawn: bool = False

    @property
    def explored_marks(self) -> tuple[int, int]:
        return SINGLE_AGENT_MARKS if self.agents == 1 else MULTI_AGENT_MARKS

    def by_algorithm(self, algorithm: str) -> list[RunRecord]:
        return [r for r in self.records if r.algorithm == algorithm]


@dataclass(frozen=True)
class BenchResult:
    config: BenchConfig
    scenarios: tuple[ScenarioRuns, ...]
    wall_time_s: float

    @property
    def decisions(self) -> int:
        return sum(r.decisions for s in self.scenarios for r in s.records)


@lru_cache(maxsize=32)
def _mission(path: str, max_steps: int | None, victims: str = "file") -> Mission:
    """A mission loaded once per process, with the step limit overridden and the victims drawn
    per run when asked."""
    mission = load_mission(path)
    if victims == "random":
        mission = mission.with_random_victims()
    if max_steps is not None:
        mission = dataclasses.replace(
            mission, limits=dataclasses.replace(mission.limits, max_steps=max_steps)
        )
    return mission


@lru_cache(maxsize=8)
def _seen_from(path: str, max_steps: int | None, victims: str) -> SeenFrom:
    """The oracle's view of one mission's map, for the victim bound of each drawn placement."""
    mission = _mission(path, max_steps, victims)
    return SeenFrom(mission.world.blocked, list(mission.starts.values()), mission.sensor)


@lru_cache(maxsize=4096)
def _run_bound(
    path: str, max_steps: int | None, victims: str, cells: tuple[Cell, ...]
) -> int | None:
    """The oracle's victim bound for one run's drawn victims (every algorithm's run ``r`` has
    the same ones, so a worker computes it once)."""
    mission = _mission(path, max_steps, victims)
    seen = _seen_from(path, max_steps, victims)
    return victims_bound(seen, list(mission.starts.values()), list(cells))


def _run_chunk(
    path: str,
    max_steps: int | None,
    algorithm: str,
    runs: tuple[int, ...],
    seed0: int,
    qtables: str | None = None,
    victims: str = "file",
) -> list[RunRecord]:
    """Worker entry point: runs ``runs`` of one mission with one algorithm (a learner starting
    from the tables in ``qtables`` when given)."""
    mission = _mission(path, max_steps, victims)
    params = _params(mission, algorithm)
    if qtables is not None and learns(algorithm):
        spec = dataclasses.replace(mission.planner, qtable_in=Path(qtables), qtable_out=None)
        mission = dataclasses.replace(mission, planner=spec)
    out = []
    for run in runs:
        res = run_mission(mission, algorithm=algorithm, seed=seed0 + run, params=params)
        out.append(
            RunRecord(
                algorithm=algorithm,
                run=run,
                seed=seed0 + run,
                steps=res.steps,
                steps_to_first_victim=res.steps_to_first_victim,
                steps_to_all_victims=res.steps_to_all_victims,
                steps_to_full_map=res.steps_to_full_map,
                moves_to_first_victim=res.moves_to_first_victim,
                moves_to_all_victims=res.moves_to_all_victims,
                moves_to_full_map=res.moves_to_full_map,
                explored_curve=np.asarray(res.explored_curve, dtype=np.int32),
                moves_curve=np.asarray(res.moves_curve, dtype=np.int32),
                reachable_cells=res.reachable_cells,
                collisions=res.collisions,
                revisits=res.revisits,
                decisions=res.decisions,
                compute_time_s=res.compute_time_s,
                mission_time_s=res.mission_time_s,
                success=bool(res.success),
                done_reason=str(res.done_reason),
                bound_all_victims=_run_bound(path, max_steps, victims, res.victim_cells)
                if mission.victims_random
                else None,
            )
        )
    return out


def _params(mission: Mission, algorithm: str) -> dict[str, Any]:
    """The mission's ``planner.params`` for its own algorithm; defaults for every other one."""
    return dict(mission.planner.params) if algorithm == mission.planner.algorithm else {}


def _lower_bound(mission: Mission) -> LowerBound:
    lb = lower_bounds(mission.world, mission.starts, mission.sensor)
    return LowerBound(lb.steps_to_all_victims, lb.steps_to_full_map)


def _checked_tables(config: BenchConfig, mission: Mission) -> str | None:
    """The tables of ``mission`` as a path for the workers, checked readable here (one line
    for a missing or foreign file, not a worker's traceback)."""
    path = config.qtables_for(mission)
    if path is None or not any(learns(a) for a in config.algorithms):
        return None
    if not path.is_file():
        raise UserError(f"--qtables: {path}: no such file (for mission {mission.name})")
    load_tables(path)
    return str(path)


def _mission_bound(path: str, max_steps: int | None, victims: str = "file") -> LowerBound:
    """Worker entry point: the oracle's lower bounds of one mission (no victim bound when the
    victims are drawn per run: each run has its own)."""
    mission = _mission(path, max_steps, victims)
    bound = _lower_bound(mission)
    if mission.victims_random:
        return dataclasses.replace(bound, steps_to_all_victims=None)
    return bound


def computed_once(algorithm: str, victims_drawn: bool) -> bool:
    """Every run of ``algorithm`` on a mission is the same run: it draws nothing from its seed
    and the victims are not drawn per run from it (``--victims random``, or a mission file's
    ``victims: {random: N}``). Computed once per scenario and repeated with each run's number
    and seed: the 20 runs of the paper suite's five deterministic planners were half of its
    CPU time."""
    return seed_free(algorithm) and not victims_drawn


def _drawn(mission: Mission) -> bool:
    """The mission's victims are drawn per run from the run's seed."""
    return mission.victims_random is not None


def _repeated(config: BenchConfig, record: RunRecord) -> list[RunRecord]:
    """The one computed run of a :func:`computed_once` algorithm as every run of the config."""
    return [
        dataclasses.replace(record, run=run, seed=config.seed + run) for run in range(config.runs)
    ]


def _chunks(
    config: BenchConfig, missions: list[Mission], costs: list[float]
) -> list[tuple[int, str, tuple[int, ...]]]:
    """(mission index, algorithm, runs) pieces, about ``_CHUNKS_PER_JOB`` per worker, the
    costliest missions first so the pool does not wait on one big mission at the end; a
    :func:`computed_once` algorithm is one piece of run 0."""
    total = len(config.missions) * len(config.algorithms) * config.runs
    size = max(1, math.ceil(total / (config.jobs * _CHUNKS_PER_JOB)))
    out = []
    for m in sorted(range(len(config.missions)), key=lambda i: -costs[i]):
        for algorithm in config.algorithms:
            if computed_once(algorithm, _drawn(missions[m])):
                out.append((m, algorithm, (0,)))
                continue
            for start in range(0, config.runs, size):
                out.append((m, algorithm, tuple(range(start, min(start + size, config.runs)))))
    return out


def _cost(mission: Mission) -> float:
    """Rough relative cost of one run: free cells times UAVs."""
    return float((~mission.world.blocked_at(0.0)).sum()) * len(mission.fleet)


def run_bench(
    config: BenchConfig,
    progress: ProgressFn | None = None,
    executor: LocalExecutor | RayExecutor | None = None,
) -> BenchResult:
    """Run every algorithm ``config.runs`` times on every mission; deterministic per seed, the
    same on every executor (default: ``config.jobs`` local processes)."""
    t0 = time.perf_counter()
    total = len(config.missions) * len(config.algorithms) * config.runs
    done = 0
    results: dict[tuple[int, str], list[RunRecord]] = {}

    def collect(m: int, algorithm: str, records: list[RunRecord]) -> None:
        nonlocal done
        if computed_once(algorithm, _drawn(missions[m])):
            (record,) = records
            records = _repeated(config, record)
        results.setdefault((m, algorithm), []).extend(records)
        done += len(records)
        if progress is not None:
            progress(done, total)

    paths = [str(p) for p in config.missions]
    missions = [_mission_of(config, p) for p in paths]
    costs = [_cost(m) for m in missions]
    for mission in missions:  # parameter mistakes surface here as one line, not from a worker
        for alg in config.algorithms:
            make_planner(alg, _params(mission, alg), config.seed)
    tables = [_checked_tables(config, m) for m in missions]
    work = [
        (m, alg, (paths[m], config.max_steps, alg, runs, config.seed, tables[m], config.victims))
        for m, alg, runs in _chunks(config, missions, costs)
    ]
    # the oracle's bounds go to the executor too, so they are computed while the runs are
    tasks = [(_run_chunk, args) for _, _, args in work]
    tasks += [(_mission_bound, (p, config.max_steps, config.victims)) for p in paths]
    bounds: list[LowerBound | None] = [None] * len(paths)
    owned = executor is None
    executor = LocalExecutor(config.jobs) if executor is None else executor
    try:
        for i, result in executor.run(tasks):
            if i < len(work):
                collect(work[i][0], work[i][1], result)
            else:
                bounds[i - len(work)] = result
    finally:
        if owned:
            executor.close()
    scenarios = []
    for m, path in enumerate(paths):
        mission = missions[m]
        records: list[RunRecord] = []
        for algorithm in config.algorithms:
            records.extend(sorted(results[(m, algorithm)], key=lambda r: r.run))
        scenarios.append(
            ScenarioRuns(
                name=mission.name,
                path=Path(path),
                agents=len(mission.fleet),
                victims=len(mission.world.victims),
                max_steps=mission.limits.max_steps,
                step_duration_s=mission.step_duration_s,
                lower_bound=bounds[m],  # type: ignore[arg-type]
                records=tuple(records),
                victims_drawn=_drawn(mission),
            )
        )
    return BenchResult(config, tuple(scenarios), time.perf_counter() - t0)


def _mission_of(config: BenchConfig, path: str) -> Mission:
    """One mission as ``config`` runs it (a one-line UserError if its victims cannot be drawn)."""
    try:
        return _mission(path, config.max_steps, config.victims)
    except ValueError as exc:
        raise UserError(f"--victims random: {path}: {exc}") from None


def suite_dir() -> Path:
    """Where the bundled mission suites live: ``swarmctl/data/missions`` (a link to the
    repository's ``missions/`` in a checkout, real files in an installed wheel)."""
    return Path(__file__).resolve().parent.parent / "data" / "missions"


def chosen_missions(suite: str | None, files: Sequence[Path]) -> tuple[Path, ...]:
    """The missions a command was given: a bundled suite or mission files, exactly one of the
    two (``bench``, ``train``); every mistake is a one-line :class:`UserError`."""
    if suite and files:
        raise UserError("give either --suite or mission files, not both")
    if suite:
        return tuple(suite_missions(suite))
    if not files:
        raise UserError("no missions: give MISSION.yaml files or --suite paper|tunnels")
    for path in files:
        if not path.is_file():
            raise UserError(f"{path}: no such mission file")
    return tuple(files)


def suite_missions(name: str) -> list[Path]:
    """The mission files of a bundled suite (``paper``, ``tunnels``), sorted by name."""
    root = suite_dir()
    files = sorted((root / name).glob("*.yaml")) if (root / name).is_dir() else []
    if not files:
        known = sorted(p.name for p in root.iterdir() if p.is_dir()) if root.is_dir() else []
        raise UserError(f"--suite: unknown suite {name!r} (known: {', '.join(known) or 'none'})")
    return files
