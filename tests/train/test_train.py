"""``swarmctl train``: carried tables as bench and fly carry them, outputs, and bad input."""

from __future__ import annotations

import csv
import dataclasses

import numpy as np
import pytest

from swarmctl.bench.runs import BenchConfig, run_bench, suite_dir
from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.planning.qtable import load_tables

QUICK = suite_dir() / "quickstart.yaml"


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    out = tmp_path_factory.mktemp("train") / "q.npz"
    code = main(
        [
            "train",
            str(QUICK),
            "--episodes",
            "4",
            "--learners",
            "2",
            "--seed",
            "5",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    return out


def _rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_train_writes_tables_figure_and_every_episode(trained, capsys):
    rows = _rows(trained.with_suffix(".csv"))
    assert len(rows) == 2 * 2 * 4  # modes x learners x episodes
    assert trained.with_suffix(".png").stat().st_size > 10_000
    qs, steps = load_tables(trained)
    assert set(qs) == {"uav1", "uav2"} and all(n > 0 for n in steps.values())
    # episode 0 of a carried learner starts from fresh tables: the same run as the baseline
    first = {(r["mode"], r["learner"]): r["steps"] for r in rows if r["episode"] == "0"}
    assert first[("carried", "0")] == first[("fresh", "0")]


def test_carried_episodes_are_run_mission_chained_through_qtable_files(trained, tmp_path):
    rows = [r for r in _rows(trained.with_suffix(".csv")) if r["mode"] == "carried"]
    mission = load_mission(QUICK)
    table = tmp_path / "chain.npz"
    for k in range(4):
        spec = dataclasses.replace(
            mission.planner,
            seed=5 + k,
            qtable_in=table if k else None,
            qtable_out=table,
        )
        r = run_mission(dataclasses.replace(mission, planner=spec), stop_when="victims")
        row = next(x for x in rows if x["learner"] == "0" and x["episode"] == str(k))
        assert (int(row["steps"]), int(row["steps_to_all_victims"])) == (
            r.steps,
            r.steps_to_all_victims,
        )
    saved, _ = load_tables(trained)
    chained, _ = load_tables(table)
    assert all(np.array_equal(saved[a], chained[a]) for a in saved)


def test_bench_starts_the_learners_from_the_trained_tables(trained, capsys):
    config = BenchConfig(missions=(QUICK,), algorithms=("gwo-iql",), runs=2, seed=3)
    bench = run_bench(dataclasses.replace(config, qtables=trained))
    mission = load_mission(QUICK)
    for record in bench.scenarios[0].records:
        spec = dataclasses.replace(mission.planner, seed=record.seed, qtable_in=trained)
        direct = run_mission(dataclasses.replace(mission, planner=spec))
        assert (record.steps, record.steps_to_all_victims) == (
            direct.steps,
            direct.steps_to_all_victims,
        )
    assert main(["bench", str(QUICK), "--runs", "1", "--qtables", str(trained)]) == 0


def test_suite_training_writes_one_table_per_mission_and_bench_reads_the_directory(tmp_path):
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    text = QUICK.read_text().replace(
        "maps/quickstart.map", str(suite_dir() / "maps/quickstart.map")
    )
    a.write_text(text.replace("name: quickstart", "name: alpha"))
    b.write_text(text.replace("name: quickstart", "name: beta"))
    out = tmp_path / "tables"
    args = ["train", str(a), str(b), "--episodes", "1", "--learners", "1", "--no-baseline"]
    assert main(args + ["--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "alpha.npz",
        "beta.npz",
        "learning-curve.csv",
        "learning-curve.png",
    ]
    assert (
        main(
            [
                "bench",
                str(a),
                str(b),
                "--runs",
                "1",
                "--algorithms",
                "iql,gwo-iql",
                "--qtables",
                str(out),
            ]
        )
        == 0
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--algorithm", "cme"], "--algorithm: 'cme' learns no Q-table"),
        (["--episodes", "0"], "--episodes: must be in 1..1000"),
        (["--seed", "-1"], "--seed: must be >= 0"),
        (["--learners", "0"], "--learners: must be at least 1"),
        (["--out", "/nonexistent-dir/q.npz"], "--out: directory of"),
        (["--out", "q.txt"], "expected a .npz file"),
        (["--suite", "nonesuch"], "give either --suite or mission files"),
    ],
)
def test_bad_train_input_is_one_line_and_exit_2(args, message, capsys):
    assert main(["train", str(QUICK), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_tables_of_another_map_are_a_one_line_error(trained, capsys):
    maze = suite_dir() / "paper" / "maze-1.yaml"
    code = main(
        [
            "bench",
            str(maze),
            "--runs",
            "1",
            "--algorithms",
            "gwo-iql",
            "--jobs",
            "1",
            "--qtables",
            str(trained),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "another map or victim count" in err
    assert main(["bench", str(maze), "--qtables", str(trained.with_suffix(".csv"))]) == 2
    assert "not a Q-table file" in capsys.readouterr().err


@pytest.mark.slow
def test_published_first_five_episodes_of_maze1_are_reproduced(tmp_path, capsys):
    """docs/learning.md: maze-1, 5 learners, first 5 episodes: 492 carried, 502 fresh."""
    maze = suite_dir() / "paper" / "maze-1.yaml"
    args = ["train", str(maze), "--episodes", "5", "--learners", "5", "--jobs", "2"]
    assert main(args + ["--out", str(tmp_path / "q.npz")]) == 0
    out = capsys.readouterr().out
    assert "| maze-1 | carried | 492 (25/25) | 492 (25/25) |" in out
    assert "| maze-1 | fresh | 502 (25/25) | 502 (25/25) |" in out
