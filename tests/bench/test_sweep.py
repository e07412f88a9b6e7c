"""``swarmctl sweep``: the grid's runs are bench's runs, results files, resume, bad input."""

from __future__ import annotations

import dataclasses
import json
import signal
import subprocess
import sys
import time

import pytest

from swarmctl.bench.runs import BenchConfig, run_bench, suite_dir
from swarmctl.cli import main

QUICK = suite_dir() / "quickstart.yaml"


def _write(tmp_path, text, name="grid.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _grid(tmp_path, extra=""):
    return _write(
        tmp_path,
        f"missions: [{QUICK}]\nalgorithms: [gwo-iql, cme]\nruns: 3\nseed: 4\n{extra}",
    )


def test_sweep_runs_are_the_bench_runs_of_the_same_seeds(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(_grid(tmp_path)), "--out", str(out), "--jobs", "2"]) == 0
    doc = json.loads((out / "results.json").read_text())
    bench = run_bench(BenchConfig(missions=(QUICK,), algorithms=("gwo-iql", "cme"), runs=3, seed=4))
    want = [
        (r.algorithm, r.seed, r.steps, r.steps_to_all_victims) for r in bench.scenarios[0].records
    ]
    got = [(r["algorithm"], r["seed"], r["steps"], r["steps_to_all_victims"]) for r in doc["runs"]]
    assert got == want
    assert [s["runs"] for s in doc["summary"]] == [3, 3]
    assert len((out / "results.csv").read_text().splitlines()) == 1 + 6
    assert "| quickstart | gwo-iql |" in capsys.readouterr().out


def test_an_interrupted_sweep_resumes_and_keeps_the_finished_runs(tmp_path, capsys):
    grid = _grid(tmp_path, "fleet_sizes: [1, 2]\n")
    out = tmp_path / "out"
    assert main(["sweep", str(grid), "--out", str(out)]) == 0
    full = json.loads((out / "results.json").read_text())["runs"]
    lines = (out / "runs.jsonl").read_text().splitlines()
    assert len(lines) == 12
    # as if stopped after 5 runs, the 6th line half written
    (out / "runs.jsonl").write_text("\n".join(lines[:5]) + "\n" + lines[5][:30])
    (out / "results.json").unlink()
    capsys.readouterr()
    assert main(["sweep", str(grid), "--out", str(out)]) == 0
    assert "resuming, 5 of 12 runs already done" in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["runs"] == full


def test_a_changed_sweep_file_does_not_resume_into_old_results(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(_grid(tmp_path)), "--out", str(out)]) == 0
    changed = _grid(tmp_path, "sensor_ranges: [2]\n")
    assert main(["sweep", str(changed), "--out", str(out)]) == 2
    assert "written by another sweep" in capsys.readouterr().err


def test_worlds_fleet_sizes_sensor_ranges_and_params_make_the_grid(tmp_path):
    grid = _write(
        tmp_path,
        "worlds: [{kind: maze, seed: 1, rows: 21, cols: 21}, "
        f"{suite_dir() / 'maps/maze-1.map'}]\n"
        "victims: 2\nalgorithms: [iql]\nparams: {alpha: [0.1, 0.5]}\nfleet_sizes: [1, 3]\n"
        "sensor_ranges: [1, 2]\nruns: 1\nmax_steps: 400\n",
    )
    out = tmp_path / "out"
    assert main(["sweep", str(grid), "--out", str(out), "--jobs", "2"]) == 0
    summary = json.loads((out / "results.json").read_text())["summary"]
    assert len(summary) == 2 * 2 * 2 * 2
    assert {s["agents"] for s in summary} == {1, 3}
    assert {s["params"] for s in summary} == {'{"alpha": 0.1}', '{"alpha": 0.5}'}


def test_drawn_victims_in_a_sweep_are_benchs_drawn_victims(tmp_path):
    out = tmp_path / "out"
    grid = _grid(tmp_path, "victim_placement: random\n")
    assert main(["sweep", str(grid), "--out", str(out), "--jobs", "1"]) == 0
    doc = json.loads((out / "results.json").read_text())
    config = BenchConfig(
        missions=(QUICK,), algorithms=("gwo-iql", "cme"), runs=3, seed=4, victims="random"
    )
    bench = run_bench(config)
    want = [(r.algorithm, r.seed, r.steps_to_all_victims, r.moves_to_all_victims)
            for r in bench.scenarios[0].records]  # fmt: skip
    got = [(r["algorithm"], r["seed"], r["steps_to_all_victims"], r["moves_to_all_victims"])
           for r in doc["runs"]]  # fmt: skip
    assert got == want
    fixed = run_bench(dataclasses.replace(config, victims="file"))
    assert [r.steps_to_all_victims for r in fixed.scenarios[0].records] != [w[2] for w in want]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("missions: [nope.yaml]\n", "missions[0]: no such mission file"),
        (f"missions: [{QUICK}]\nalgoritms: [cme]\n", "algoritms: unknown key"),
        (f"missions: [{QUICK}]\nalgorithms: [cmx]\n", "algorithms[0]: unknown algorithm"),
        (f"missions: [{QUICK}]\nalgorithms: [iql]\nparams: {{alpha: 7}}\n", "params: iql:"),
        (f"missions: [{QUICK}]\nfleet_sizes: [5]\n", "fleet_sizes: 5 UAVs, but quickstart has 2"),
        (f"missions: [{QUICK}]\nruns: 0\n", "runs: expected an integer >= 1"),
        ("worlds: [{kind: cave}]\n", "worlds[0].kind"),
        ("missions: [a, b\n", "YAML syntax error"),
        (f"missions: [{QUICK}]\nvictim_placement: moved\n", "victim_placement: expected one of"),
    ],
)
def test_bad_sweep_files_are_one_line_errors(tmp_path, capsys, text, message):
    assert main(["sweep", str(_write(tmp_path, text)), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.slow  # two sweeps of 40 maze runs and one cut short: ~10 s
def test_ctrl_c_stops_a_sweep_and_the_same_command_finishes_it(tmp_path):
    grid = _write(
        tmp_path,
        f"missions: [{suite_dir() / 'paper' / 'maze-1.yaml'}]\nalgorithms: [gwo-iql, cme]\n"
        "runs: 20\n",
    )
    out = tmp_path / "out"
    command = [sys.executable, "-m", "swarmctl", "sweep", str(grid), "--out", str(out)]
    proc = subprocess.Popen(command + ["--jobs", "2"], stderr=subprocess.PIPE, text=True)
    runs = out / "runs.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if runs.exists() and len(runs.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    assert "interrupted" in proc.stderr.read()
    kept = len(runs.read_text().splitlines())
    assert 2 <= kept < 40
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0
    assert f"resuming, {kept} of 40 runs already done" in resumed.stderr
    assert main(["sweep", str(grid), "--out", str(tmp_path / "whole"), "--jobs", "2"]) == 0
    whole = json.loads((tmp_path / "whole" / "results.json").read_text())["runs"]
    assert json.loads((out / "results.json").read_text())["runs"] == whole
