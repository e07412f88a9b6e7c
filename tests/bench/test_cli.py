"""The command end to end on tiny generated missions: determinism across --jobs, outputs, and
one-line errors with exit code 2."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from swarmctl.bench.runs import BenchConfig, run_bench
from swarmctl.cli import main
from swarmctl.world.generate import generate

ALGOS = ("random", "gwo-iql")


def exit_code(argv: list[str]) -> int:
    """The CLI's exit code, whether it returns it or argparse exits with it."""
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def tiny_mission(directory: Path, name: str, agents: int, victims: int) -> Path:
    """A small generated maze; starts at the free cells nearest one corner, victims at the
    farthest ones."""
    blocked = generate("maze", 3, rows=13, cols=13)
    free = [tuple(int(x) for x in c) for c in np.argwhere(~blocked)]
    free.sort(key=lambda c: (c[0] + c[1], c))
    fleet = "\n".join(
        f"  - {{id: u{i}, start: [{r}, {c}]}}" for i, (r, c) in enumerate(free[:agents])
    )
    vict = ", ".join(f"[{r}, {c}]" for r, c in free[-victims:])
    path = directory / f"{name}.yaml"
    path.write_text(
        f"name: {name}\n"
        "world:\n"
        "  generate: {kind: maze, seed: 3, rows: 13, cols: 13}\n"
        f"  victims: [{vict}]\n"
        f"fleet:\n{fleet}\n"
        "limits: {max_steps: 400}\n"
    )
    return path


@pytest.fixture
def missions(tmp_path: Path) -> tuple[Path, Path]:
    return tiny_mission(tmp_path, "solo", 1, 1), tiny_mission(tmp_path, "pair", 2, 2)


def _without_clock(result):
    return [
        [
            dataclasses.replace(
                r,
                compute_time_s=0.0,
                explored_curve=r.explored_curve.tolist(),
                moves_curve=r.moves_curve.tolist(),
            )
            for r in sc.records
        ]
        for sc in result.scenarios
    ]


def test_same_seed_gives_same_runs_with_one_or_two_jobs(missions):
    base = BenchConfig(missions=missions, algorithms=ALGOS, runs=3, seed=5, jobs=1)
    one = run_bench(base)
    two = run_bench(dataclasses.replace(base, jobs=2))
    assert _without_clock(one) == _without_clock(two)
    assert [r.seed for r in one.scenarios[0].records] == [5, 6, 7, 5, 6, 7]
    other = run_bench(dataclasses.replace(base, seed=6))
    assert _without_clock(other) != _without_clock(one)


def test_command_writes_tables_json_csv_and_figures(missions, tmp_path, capsys):
    out = tmp_path / "out.json"
    rows = tmp_path / "runs.csv"
    figs = tmp_path / "fig"
    argv = [
        "bench",
        *map(str, missions),
        "--runs",
        "2",
        "--jobs",
        "1",
        "--algorithms",
        ",".join(ALGOS),
        "--json",
        str(out),
        "--csv",
        str(rows),
        "--figures",
        str(figs),
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "Table 1" in text and "Table 2" in text and "| solo | gwo-iql |" in text
    doc = json.loads(out.read_text())
    assert [s["name"] for s in doc["scenarios"]] == ["solo", "pair"]
    assert doc["runs"] == 2 and set(doc["scenarios"][1]["results"]) == set(ALGOS)
    assert doc["scenarios"][1]["agents"] == 2
    lb = doc["scenarios"][0]["lower_bound"]
    res = doc["scenarios"][0]["results"]["gwo-iql"]
    assert res["steps_to_full_map"]["runs"] == 2
    assert res["steps_to_full_map"]["mean"] >= lb["steps_to_full_map"]
    assert res["ratio_to_bound"]["steps_to_full_map"]["mean"] >= 1.0
    assert len(list(csv.DictReader(rows.open()))) == 2 * 2 * len(ALGOS)
    assert sorted(p.name for p in figs.iterdir()) == ["coverage-pair.png", "coverage-solo.png"]


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        (["--algorithms", "random,bogus"], "bogus"),
        (["--runs", "0"], "--runs"),
        (["--jobs", "0"], "--jobs"),
        (["--bogus-flag"], "--bogus-flag"),
        (["--runs", "many"], "--runs"),
        (["--json", "/nonexistent-dir-h3/x.json"], "--json"),
        (["--suite", "paper"], "--suite"),
        (["--figures", __file__], "--figures"),
    ],
)
def test_user_mistakes_are_one_line_and_exit_2(missions, capsys, extra, needle):
    assert exit_code(["bench", str(missions[0]), *extra]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and needle in err


def test_unknown_suite_is_one_line_and_exit_2(capsys):
    assert exit_code(["bench", "--suite", "nosuch"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nosuch" in err


def test_missing_and_invalid_mission_files_are_one_line_and_exit_2(tmp_path, capsys):
    assert exit_code(["bench", str(tmp_path / "nope.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nope.yaml" in err
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nworld: {victims: []}\nfleet: []\n")
    assert exit_code(["bench", str(bad), "--jobs", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.yaml" in err


def test_max_steps_override_cuts_runs_and_leaves_unreached_metrics_out(missions, tmp_path):
    out = tmp_path / "short.json"
    argv = [
        "bench",
        str(missions[1]),
        "--runs",
        "2",
        "--jobs",
        "1",
        "--algorithms",
        "random",
        "--max-steps",
        "5",
        "--json",
        str(out),
    ]
    assert main(argv) == 0
    doc = json.loads(out.read_text())
    res = doc["scenarios"][0]["results"]["random"]
    assert doc["scenarios"][0]["max_steps"] == 5 and "--max-steps 5" in doc["command"]
    assert res["steps_to_full_map"] == {"mean": None, "ci95": None, "runs": 0}
    assert res["success_rate"] == 0.0
    assert res["explored_at"]["200"]["runs"] == 2  # the final value of each short run
