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
    paper = json.loads((RESULTS / "paper.json").read_text())
    tunnels_path = RESULTS / "tunnels.json"
    tunnels = json.loads(tunnels_path.read_text()) if tunnels_path.is_file() else None
    rendered = _script().render(paper, header.group(2), header.group(1), tunnels)
    assert rendered == published
