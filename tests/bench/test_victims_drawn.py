"""``bench --victims random`` and ``world.victims: {random: N}``: victims drawn per run from the
run's seed, the same draw fly makes from the mission's seed, both step units, per-run bounds."""

from __future__ import annotations

import csv
import dataclasses
import json

from swarmctl.bench.runs import BenchConfig, run_bench
from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.planning.oracle import lower_bounds

from .test_cli import exit_code, tiny_mission


def test_bench_draws_each_runs_victims_from_its_seed(tmp_path):
    path = tiny_mission(tmp_path, "pair", 2, 2)
    config = BenchConfig(missions=(path,), algorithms=("gwo", "cme"), runs=3, seed=4)
    drawn = run_bench(dataclasses.replace(config, victims="random"))
    fixed = run_bench(config)
    sc = drawn.scenarios[0]
    assert sc.victims_drawn and not fixed.scenarios[0].victims_drawn
    assert sc.victims == 2 and sc.lower_bound.steps_to_all_victims is None
    mission = load_mission(path).with_random_victims()
    for record in sc.records:
        world = mission.with_planner(seed=record.seed).world
        own = lower_bounds(world, mission.starts, mission.sensor).steps_to_all_victims
        assert record.bound_all_victims == own
        assert record.steps_to_all_victims >= own
    assert len({r.bound_all_victims for r in sc.by_algorithm("cme")}) > 1
    # the deterministic planner meets other victims, not another map: same whole map
    cme_drawn = [r.steps_to_all_victims for r in sc.by_algorithm("cme")]
    cme_fixed = [r.steps_to_all_victims for r in fixed.scenarios[0].by_algorithm("cme")]
    assert cme_drawn != cme_fixed


def test_fly_and_bench_see_the_same_victims_for_the_same_seed(tmp_path):
    """fly loads the mission (its world and the mock's come from ``load_mission``, drawn from
    ``planner.seed``); bench's run with that seed draws through ``with_planner``."""
    path = tiny_mission(tmp_path, "pair", 2, 2)
    text = path.read_text().replace("victims: [", "victims: {random: 2}\n  fixed: [")
    text = text.replace("  fixed: [", "#", 1) + "planner: {seed: 9}\n"
    random_file = tmp_path / "random.yaml"
    random_file.write_text(text)
    flown = load_mission(random_file)
    other = load_mission(path).with_planner(seed=0)
    benched = run_mission(other.with_random_victims(), "gwo", seed=9)
    assert benched.victim_cells == flown.world.victims
    assert run_mission(flown, "gwo", seed=9).victim_cells == flown.world.victims
    assert run_mission(flown, "gwo", seed=10).victim_cells != flown.world.victims


def test_command_reports_both_step_units_and_the_placement(tmp_path, capsys):
    path = tiny_mission(tmp_path, "pair", 2, 2)
    out, rows = tmp_path / "out.json", tmp_path / "runs.csv"
    argv = ["bench", str(path), "--runs", "2", "--jobs", "1", "--algorithms", "gwo"]
    argv += ["--victims", "random", "--json", str(out), "--csv", str(rows)]
    assert main(argv) == 0
    assert "victims drawn per run" in capsys.readouterr().out
    doc = json.loads(out.read_text())
    assert doc["victims"] == "random" and doc["command"].endswith("--victims random")
    sc = doc["scenarios"][0]
    assert sc["victims_placement"] == "drawn"
    res = sc["results"]["gwo"]
    # two UAVs: each joint step moves at most two, and they do not both hold for long
    assert res["steps_to_full_map"]["mean"] < res["moves_to_full_map"]["mean"]
    assert res["moves_to_full_map"]["mean"] <= 2 * res["steps_to_full_map"]["mean"]
    assert res["ratio_to_bound"]["steps_to_all_victims"]["mean"] >= 1.0
    for row in csv.DictReader(rows.open()):
        assert int(row["moves_to_full_map"]) <= 2 * int(row["steps_to_full_map"])
        assert int(row["steps_to_all_victims"]) >= int(row["bound_all_victims"])
    assert exit_code(["bench", str(path), "--victims", "everywhere"]) == 2
