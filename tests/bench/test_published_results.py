"""docs/results.md is the output of benchmarks/paper_results.py for the committed JSON files."""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "benchmarks" / "results"


def _script():
    spec = importlib.util.spec_from_file_location(
        "paper_results", ROOT / "benchmarks" / "paper_results.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["paper_results"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(not (RESULTS / "paper.json").is_file(), reason="no committed results")
def test_results_document_is_the_generator_output_for_the_committed_runs():
    published = (ROOT / "docs" / "results.md").read_text()
    header = re.search(r"paper_results\.py .*?(?: --commit (\w+))?   # (.+ UTC)", published)
    assert header, "docs/results.md has no generator command line"
    script = _script()
    rendered = script.render(script.load_inputs(RESULTS), header.group(2), header.group(1))
    assert rendered == published


@pytest.mark.skipif(not (RESULTS / "paper.json").is_file(), reason="no committed results")
def test_a_mission_without_an_algorithm_flies_the_planner_that_measures_best():
    from swarmctl.mission import PlannerSpec

    script = _script()
    inputs = script.load_inputs(RESULTS)
    docs = {"paper": inputs.paper, "tunnels": inputs.tunnels}
    docs |= {"paper, drawn": inputs.paper_drawn, "tunnels, drawn": inputs.tunnels_drawn}
    ranks = script.mean_ranks(docs)
    assert len(ranks) == 9 and PlannerSpec().algorithm == min(ranks, key=ranks.get)


@pytest.mark.skipif(not (RESULTS / "paper.json").is_file(), reason="no committed results")
def test_committed_sweeps_hold_no_paths_of_the_machine_they_ran_on():
    for path in RESULTS.glob("sweep-*.json"):
        doc = json.loads(path.read_text())
        assert doc["runs"] and all("point" not in row for row in doc["runs"])
        assert str(ROOT) not in path.read_text()
