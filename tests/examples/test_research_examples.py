"""The researcher's examples in docs/ run as written: a random agent, training with its curve,
a sweep on Ray (docs/envs.md, docs/learning.md, docs/sweep.md)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TIMEOUT_S = 120


def _run(args: list[str]) -> subprocess.CompletedProcess:
    result = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=TIMEOUT_S, cwd=ROOT
    )
    assert result.returncode == 0, result.stderr
    return result


def test_random_agent_example_runs_an_episode_to_its_end():
    out = _run(["docs/examples/random_agent.py"]).stdout
    assert "returns (Eq. 20): {'uav1': " in out
    status = [line for line in out.splitlines() if line.startswith("step ")]
    assert status and "live" in status[0]


def test_train_example_writes_tables_and_the_learning_curve(tmp_path):
    out = tmp_path / "q.npz"
    _run(
        [
            "-m",
            "swarmctl",
            "train",
            "missions/quickstart.yaml",
            "--episodes",
            "10",
            "--learners",
            "2",
            "--out",
            str(out),
        ]
    )
    assert out.is_file() and out.with_suffix(".png").is_file()
    assert len(out.with_suffix(".csv").read_text().splitlines()) == 1 + 2 * 2 * 10


@pytest.mark.slow  # Ray's start-up and its workers' imports: ~10 s
def test_sweep_example_runs_on_a_local_ray(tmp_path):
    out = tmp_path / "results"
    result = _run(
        [
            "-m",
            "swarmctl",
            "sweep",
            "docs/examples/sweep-ray.yaml",
            "--executor",
            "ray",
            "--address",
            "local",
            "--out",
            str(out),
        ]
    )
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["runs"]) == 2 * 2 * 2 * 2 * 2
    assert "| roadmap-3 cols=32,rows=32 | gwo-iql |" in result.stdout
