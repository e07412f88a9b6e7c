"""Hand-built bench results: real RunRecords with known curves, for the output layer tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from swarmctl.bench.runs import BenchConfig, BenchResult, LowerBound, RunRecord, ScenarioRuns


def record(
    algorithm: str, run: int, curve: list[int], goal: int | None, full: int | None
) -> RunRecord:
    steps = len(curve) - 1
    return RunRecord(
        algorithm=algorithm,
        run=run,
        seed=run,
        steps=steps,
        steps_to_first_victim=goal,
        steps_to_all_victims=goal,
        steps_to_full_map=full,
        moves_to_first_victim=None if goal is None else 2 * goal,
        moves_to_all_victims=None if goal is None else 2 * goal,
        moves_to_full_map=None if full is None else 2 * full,
        explored_curve=np.asarray(curve, dtype=np.int32),
        moves_curve=np.arange(0, 2 * len(curve), 2, dtype=np.int32),
        reachable_cells=max(curve),
        collisions=run,
        revisits=2 * run,
        decisions=steps,
        compute_time_s=0.01,
        mission_time_s=steps * 2.0,
        success=full is not None,
        done_reason="explored" if full is not None else "max_steps",
        bound_all_victims=None,
    )


@pytest.fixture
def known_result() -> BenchResult:
    """One single-agent scenario (2 runs per algorithm) and one 2-agent scenario (2 runs)."""
    single = ScenarioRuns(
        name="solo",
        path=Path("solo.yaml"),
        agents=1,
        victims=1,
        max_steps=120,
        step_duration_s=2.0,
        lower_bound=LowerBound(steps_to_all_victims=10, steps_to_full_map=40),
        records=(
            # ends at step 60 having explored 90 cells: @100 must read 90
            record("random", 0, list(range(0, 61)) + [90], goal=20, full=61),
            record("random", 1, list(range(0, 121)), goal=None, full=None),
            record("gwo", 0, list(range(0, 121)), goal=30, full=None),
            record("gwo", 1, list(range(0, 121)), goal=50, full=None),
        ),
    )
    multi = ScenarioRuns(
        name="pair",
        path=Path("pair.yaml"),
        agents=2,
        victims=2,
        max_steps=250,
        step_duration_s=1.0,
        lower_bound=LowerBound(steps_to_all_victims=50, steps_to_full_map=100),
        records=(
            record("random", 0, list(range(0, 251)), goal=200, full=250),
            record("random", 1, list(range(0, 251)), goal=100, full=150),
            record("gwo", 0, list(range(0, 251)), goal=None, full=None),
            record("gwo", 1, list(range(0, 251)), goal=None, full=None),
        ),
    )
    config = BenchConfig(missions=(single.path, multi.path), algorithms=("random", "gwo"), runs=2)
    return BenchResult(config, (single, multi), wall_time_s=1.0)
