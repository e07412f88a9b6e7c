"""Bench on Ray gives the local executor's results, run for run (a local Ray on 127.0.0.1)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from swarmctl.bench.executors import LocalExecutor, RayExecutor
from swarmctl.bench.runs import BenchConfig, run_bench, suite_dir
from swarmctl.bench.sweep import run_sweep
from swarmctl.bench.sweepspec import load_sweep
from swarmctl.cli import main

CONFIG = BenchConfig(
    missions=(suite_dir() / "quickstart.yaml", suite_dir() / "paper" / "maze-1.yaml"),
    algorithms=("gwo-iql", "random"),
    runs=3,
    seed=11,
    jobs=2,
)


def _comparable(result):
    out = []
    for s in result.scenarios:
        for r in s.records:
            d = dataclasses.asdict(r)
            d.pop("compute_time_s")  # process time: differs run to run
            d["explored_curve"] = np.asarray(d["explored_curve"]).tolist()
            d["moves_curve"] = np.asarray(d["moves_curve"]).tolist()
            out.append((s.name, s.lower_bound, d))
    return out


@pytest.fixture(scope="module")
def ray_executor():
    executor = RayExecutor("local", num_cpus=2)
    yield executor
    executor.close()


def test_ray_executor_gives_the_local_results_for_the_same_seeds(ray_executor):
    local = run_bench(CONFIG, executor=LocalExecutor(2))
    on_ray = run_bench(CONFIG, executor=ray_executor)
    assert _comparable(on_ray) == _comparable(local)
    assert len(_comparable(local)) == 12


def test_local_executor_in_process_and_in_a_pool_agree():
    one = run_bench(dataclasses.replace(CONFIG, jobs=1, missions=CONFIG.missions[:1]))
    two = run_bench(dataclasses.replace(CONFIG, jobs=2, missions=CONFIG.missions[:1]))
    assert _comparable(one) == _comparable(two)


def test_bad_executor_flags_are_one_line_errors(capsys):
    quick = str(suite_dir() / "quickstart.yaml")
    assert main(["bench", quick, "--runs", "1", "--address", "auto"]) == 2
    assert "--address: only with --executor ray" in capsys.readouterr().err
    assert main(["bench", quick, "--runs", "1", "--seed", "-1"]) == 2
    assert "--seed: must be >= 0, got -1" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["bench", quick, "--runs", "1", "--executor", "dask"])
    assert exit_info.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_a_sweep_on_ray_writes_the_local_sweep_runs(ray_executor, tmp_path):
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        "worlds: [{kind: roadmap, seed: 2, rows: 32, cols: 32}]\nvictims: 2\n"
        "algorithms: [gwo-iql, uce]\nfleet_sizes: [2, 3]\nruns: 2\n"
    )
    spec = load_sweep(grid)
    local = run_sweep(spec, tmp_path / "local", LocalExecutor(2))
    on_ray = run_sweep(spec, tmp_path / "ray", ray_executor)
    assert on_ray == local and len(local) == 8
