"""Planners declared seed-free decide the same for every seed, so ``bench`` computes one run of
each per scenario and repeats it: the repeated runs equal the runs computed one by one."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.bench.runs import BenchConfig, computed_once, run_bench, suite_missions
from swarmctl.bench.simulate import run_mission
from swarmctl.mission import load_mission
from swarmctl.planning.registry import ALGORITHMS, seed_free

PAPER = {p.stem: p for p in suite_missions("paper")}
#: one UAV in a maze, four on a road map: tie-breaks between UAVs and between branches
MISSIONS = (PAPER["maze-1"], PAPER["road-1"])
SEED_FREE = [a for a in ALGORITHMS if seed_free(a)]


def _outcome(result) -> tuple:
    """What a run decided (its compute time is a measurement, its seed the input)."""
    return (
        result.steps,
        result.steps_to_all_victims,
        result.steps_to_full_map,
        tuple(result.explored_curve),
        tuple(result.moves_curve),
        result.collisions,
        result.revisits,
        result.decisions,
    )


def test_the_deterministic_planners_are_the_ones_declared_seed_free():
    assert SEED_FREE == ["uce", "cme", "nearest-frontier", "minpos", "coordinated"]


@pytest.mark.parametrize("algorithm", SEED_FREE)
def test_a_seed_free_planner_decides_the_same_for_two_seeds(algorithm):
    for path in MISSIONS:
        mission = load_mission(path)
        first, other = (run_mission(mission, algorithm=algorithm, seed=s) for s in (0, 7))
        assert _outcome(first) == _outcome(other), f"{algorithm} on {path.stem}"


def test_the_comparison_tells_a_seeded_planner_apart():
    """The same check on a planner that draws: two seeds give two searches."""
    mission = load_mission(PAPER["road-1"])
    first, other = (run_mission(mission, algorithm="random", seed=s) for s in (0, 7))
    assert _outcome(first) != _outcome(other)


def _bench_equals_runs_one_by_one(path, victims: str = "file") -> list[int | None]:
    """nearest-frontier benched 3 times from seed 4: each record equals the run computed alone
    with its seed; the records' steps to all victims."""
    config = BenchConfig((path,), ("nearest-frontier",), runs=3, seed=4, jobs=1, victims=victims)
    (scenario,) = run_bench(config).scenarios
    records = scenario.by_algorithm("nearest-frontier")
    assert [(r.run, r.seed) for r in records] == [(0, 4), (1, 5), (2, 6)]
    mission = load_mission(path)
    if victims == "random":
        mission = mission.with_random_victims()
    for record in records:
        computed = run_mission(mission, algorithm="nearest-frontier", seed=record.seed)
        assert _outcome(computed)[:3] == (
            record.steps,
            record.steps_to_all_victims,
            record.steps_to_full_map,
        )
        assert np.array_equal(record.explored_curve, computed.explored_curve)
    return [r.steps_to_all_victims for r in records]


def test_bench_repeats_the_one_run_exactly_as_computing_every_run_would():
    assert computed_once("nearest-frontier", victims_drawn=False)
    assert not computed_once("random", victims_drawn=False)
    _bench_equals_runs_one_by_one(PAPER["road-1"])


@pytest.mark.parametrize("how", ["--victims random", "victims: {random: N} in the file"])
def test_victims_drawn_per_run_are_computed_for_every_run(how, tmp_path):
    assert not computed_once("nearest-frontier", victims_drawn=True)
    path = PAPER["road-1"]
    if how == "--victims random":
        steps = _bench_equals_runs_one_by_one(path, victims="random")
    else:
        text = path.read_text().replace("map: ../maps/", f"map: {path.parent.parent}/maps/")
        text = text.replace(
            "victims: [[53, 56], [61, 33], [36, 58], [21, 40]]", "victims: {random: 4}"
        )
        drawn = tmp_path / "road-1-drawn.yaml"
        drawn.write_text(text)
        steps = _bench_equals_runs_one_by_one(drawn)
    assert len(set(steps)) > 1  # other victims, other searches: the runs really differ
