from __future__ import annotations

import csv
import json

import pytest

from swarmctl.bench.figures import write_figures
from swarmctl.bench.output import markdown_tables, summary_doc, write_csv

SUMMARY_KEYS = {"mean", "ci95", "runs"}


def test_summary_document_has_the_documented_schema(known_result):
    doc = json.loads(json.dumps(summary_doc(known_result, command="swarmctl bench x.yaml")))
    assert {"command", "seed", "runs", "scenarios"} <= doc.keys()
    assert doc["runs"] == 2 and doc["command"] == "swarmctl bench x.yaml"
    for sc in doc["scenarios"]:
        assert {"name", "agents", "victims", "lower_bound", "results"} <= sc.keys()
        assert sc["victims_placement"] == "fixed"
        assert sc["lower_bound"].keys() == {"steps_to_all_victims", "steps_to_full_map"}
        assert sc["results"].keys() == {"random", "gwo"}
        for res in sc["results"].values():
            for key in (
                "steps_to_all_victims",
                "steps_to_full_map",
                "moves_to_first_victim",
                "moves_to_all_victims",
                "moves_to_full_map",
                "compute_time_s",
                "collisions",
                "revisits",
            ):
                assert res[key].keys() == SUMMARY_KEYS
            assert res["mission_time_s"].keys() == {"to_all_victims", "to_full_map"}
            assert res["ratio_to_bound"].keys() == {"steps_to_all_victims", "steps_to_full_map"}
            assert isinstance(res["success_rate"], float)
    assert doc["scenarios"][0]["results"]["gwo"]["explored_at"].keys() == {"50", "100"}
    assert doc["scenarios"][1]["results"]["gwo"]["explored_at"].keys() == {"100", "200"}


def test_unreached_metrics_are_excluded_and_early_runs_keep_final_coverage(known_result):
    solo = summary_doc(known_result, command="c")["scenarios"][0]["results"]
    rnd = solo["random"]
    # run 0 reached the goal at 20, run 1 never did: mean of the one that did
    assert rnd["steps_to_all_victims"] == {"mean": 20.0, "ci95": None, "runs": 1}
    assert rnd["steps_to_full_map"]["runs"] == 1
    # run 0 ended at step 61 with 90 cells; run 1 has 100 at step 100
    assert rnd["explored_at"]["100"]["mean"] == pytest.approx((90 + 100) / 2)
    assert rnd["explored_at"]["50"]["mean"] == pytest.approx(50.0)
    # the records move 2 cells per joint step: 100 moves are reached at step 50
    assert rnd["explored_at_moves"]["100"]["mean"] == pytest.approx(50.0)
    assert rnd["explored_at_moves"]["50"]["mean"] == pytest.approx(25.0)
    assert rnd["success_rate"] == pytest.approx(0.5)
    assert rnd["mission_time_s"]["to_all_victims"]["mean"] == pytest.approx(40.0)  # 20 x 2 s
    assert rnd["ratio_to_bound"]["steps_to_all_victims"]["mean"] == pytest.approx(2.0)  # 20 / 10
    assert solo["gwo"]["steps_to_all_victims"]["mean"] == pytest.approx(40.0)
    assert solo["gwo"]["moves_to_all_victims"]["mean"] == pytest.approx(80.0)  # the records' 2x
    assert solo["gwo"]["steps_to_full_map"] == {"mean": None, "ci95": None, "runs": 0}


def test_markdown_has_paper_tables_for_single_and_multi_agent(known_result):
    text = markdown_tables(summary_doc(known_result, command="c"))
    t1, t2 = text.split("Table 2")
    header1 = next(line for line in t1.splitlines() if line.startswith("| Map"))
    header2 = next(line for line in t2.splitlines() if line.startswith("| Map"))
    cols1 = [c.strip() for c in header1.strip("|").split("|")]
    cols2 = [c.strip() for c in header2.strip("|").split("|")]
    assert cols1[:9] == [
        "Map",
        "Algorithm",
        "Explored @50",
        "Explored @100",
        "Steps for goal",
        "Steps to whole map",
        "Moves for goal",
        "Moves to whole map",
        "Time to goal (s)",
    ]
    assert cols2[:12] == [
        "Map",
        "Agents",
        "Algorithm",
        "Explored @100",
        "Explored @200",
        "Explored @100 moves",
        "Explored @200 moves",
        "Steps for all goals",
        "Steps to whole map",
        "Moves for all goals",
        "Moves to whole map",
        "Time to all goals (s)",
    ]
    assert {"Collisions", "Map ÷ bound", "Success"} <= set(cols1)
    rows1 = [line for line in t1.splitlines() if line.startswith("| solo")]
    assert [r.split("|")[2].strip() for r in rows1] == ["*lower bound*", "random", "gwo"]
    assert all(len(r.strip("|").split("|")) == len(cols1) for r in rows1)
    # random's goal: one of two runs reached it, shown as such
    assert "| 20 (1/2) |" in rows1[1]
    assert "— (0/2)" in [line for line in t2.splitlines() if "| gwo |" in line][0]


def test_csv_has_one_row_per_run_with_empty_unreached_cells(known_result, tmp_path):
    path = tmp_path / "runs.csv"
    write_csv(known_result, path)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 8
    assert rows[1]["scenario"] == "solo" and rows[1]["steps_to_all_victims"] == ""
    assert rows[0]["explored_at_100"] == "90"


def test_figures_are_non_empty_pngs(known_result, tmp_path):
    paths = write_figures(known_result, tmp_path / "fig")
    assert [p.name for p in paths] == ["coverage-solo.png", "coverage-pair.png"]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000
