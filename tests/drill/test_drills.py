"""The drills flown: two quick ones in the default run, every drill in the slow set, and the
command's exit code and table."""

from __future__ import annotations

import pytest

from swarmctl.cli import main
from swarmctl.drill.catalog import DRILLS
from swarmctl.drill.run import run_drill
from swarmctl.drill.table import parse_markdown

QUICK = [name for name, d in DRILLS.items() if d.quick]


def test_the_quick_drills_are_two():
    assert len(QUICK) == 2


def _assert_passes(name, tmp_path):
    result = run_drill(DRILLS[name], tmp_path)
    assert result.passed, result.failed_checks
    assert result.figures.victims_found == result.figures.victims_reachable > 0
    assert result.records.is_relative_to(tmp_path)


def test_a_quick_drill_passes(tmp_path):
    _assert_passes(QUICK[1], tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in DRILLS if n not in QUICK])
def test_every_drill_passes(name, tmp_path):
    _assert_passes(name, tmp_path)


def test_the_command_prints_the_table_and_exits_0_when_all_pass(tmp_path, capsys):
    """The other quick drill, through the command."""
    name = QUICK[0]
    code = main(["drill", name, "--logs", str(tmp_path), "--markdown"])
    out = capsys.readouterr().out
    (row,) = parse_markdown(out)
    assert row["drill"] == name and row["verdict"] == "pass" and code == 0
