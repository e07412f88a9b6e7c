"""The drill catalog, its promises and its table: every drill has its mission (and fault script)
in missions/drills/, each check can fail, and docs/reliability.md shows a table in the format
``swarmctl drill --markdown`` writes, one row per drill, verdicts that follow from its figures."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest

from sitl_mock.faults import load_faults
from swarmctl.cli import main
from swarmctl.drill.audit import Figures
from swarmctl.drill.catalog import DRILLS, DRILLS_DIR, common_checks
from swarmctl.drill.table import COLUMNS, TABLE_END, TABLE_START, parse_markdown
from swarmctl.mission import load_mission

ROOT = Path(__file__).resolve().parents[2]

GOOD = Figures(
    victims_found=2,
    victims_reachable=2,
    collisions=0,
    bad_setpoints=0,
    events_written=10,
    events_read=10,
    packets_written=100,
    packets_read=100,
    left_armed=0,
    end_reason="victims",
    events=(),
)


@pytest.mark.parametrize("name", list(DRILLS))
def test_every_drill_has_its_mission_and_fault_script(name):
    drill = DRILLS[name]
    mission = load_mission(drill.mission)
    assert mission.name == f"drill-{name}"
    if drill.faults is not None:
        assert load_faults(drill.faults).faults
    # a drill is a fault: a mock script or a harness plays it (the hazards are in the mission)
    assert drill.faults is not None or drill.harness or mission.world.hazards.change_times_s


def test_the_drill_files_are_the_catalog():
    missions = {p.stem for p in DRILLS_DIR.glob("*.yaml") if not p.stem.endswith(".faults")}
    assert missions == set(DRILLS)


def test_a_clean_flight_keeps_every_common_promise():
    assert all(ok for _, ok in common_checks(GOOD))


@pytest.mark.parametrize(
    "change",
    [
        {"victims_found": 1},
        {"end_reason": "fleet_lost"},
        {"collisions": 1},
        {"bad_setpoints": 1},
        {"events_read": 9},
        {"events_written": None},
        {"packets_read": 99},
        {"left_armed": 1},
    ],
)
def test_each_common_promise_can_be_broken(change):
    checks = common_checks(dataclasses.replace(GOOD, **change))
    assert sum(not ok for _, ok in checks) == 1


def test_an_unknown_drill_is_one_line_exit_2(capsys):
    assert main(["drill", "no-such-drill"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no drill 'no-such-drill'" in err[0]


def _doc_rows() -> list[dict[str, str]]:
    text = (ROOT / "docs" / "reliability.md").read_text()
    assert TABLE_START in text and TABLE_END in text
    return parse_markdown(text.split(TABLE_START, 1)[1].split(TABLE_END, 1)[0])


def test_the_doc_table_is_the_commands_one_drill_per_row():
    rows = _doc_rows()
    assert [r["drill"] for r in rows] == list(DRILLS)
    assert set(rows[0]) == set(COLUMNS)


def test_the_doc_verdicts_follow_from_their_figures():
    """A row says pass only with the figures of a kept promise, and says which checks failed."""
    for row in _doc_rows():
        found, reachable = row["victims found/reachable"].split("/")
        events_read, events_written = row["events recorded/written"].split("/")
        packets_read, packets_written = row["packets recorded/written"].split("/")
        clean = (
            found == reachable
            and row["collisions"] == "0"
            and row["setpoints into walls/hazards"] == "0"
            and events_read == events_written
            and packets_read == packets_written
            and row["UAVs left armed"] == "0"
        )
        assert row["verdict"] in ("pass", "FAIL")
        if row["verdict"] == "pass":
            assert clean and row["failed checks"] == "-", row
        else:
            assert row["failed checks"] != "-", row
        assert re.fullmatch(r"\d+", row["wall s"])
