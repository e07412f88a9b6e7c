"""Helpers for flying missions in tests: bundled missions, free ports, mission files."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MISSIONS = REPO / "missions"


@pytest.fixture
def quickstart_copy(tmp_path: Path):
    """Write a variant of the quickstart mission into tmp_path; returns a writer function."""
    shutil.copytree(MISSIONS / "maps", tmp_path / "maps")
    base = (MISSIONS / "quickstart.yaml").read_text()

    def write(extra_fleet: str | None = None, extra: str = "", name: str = "q") -> Path:
        text = base
        if extra_fleet is not None:
            head, _, tail = text.partition("fleet:\n")
            rest = tail.split("sensor:", 1)[1]
            text = f"{head}fleet:\n{extra_fleet}sensor:{rest}"
        path = tmp_path / f"{name}.yaml"
        path.write_text(text + extra)
        return path

    return write


async def fly_quickstart(logs: Path) -> tuple[int, Path]:
    """The quickstart on the embedded mock, quietly: (exit code, its record folder)."""
    from swarmctl.flight import FlyOptions, fly

    code = await fly(
        FlyOptions(
            mission_path=MISSIONS / "quickstart.yaml",
            logs_dir=logs,
            live=False,
            out=io.StringIO(),
        )
    )
    (flight,) = list(logs.iterdir())
    return code, flight


def told_to_land(tlog: Path) -> set[int]:
    """Systems the controller sent DO_SET_MODE to PX4 LAND (main mode 4, sub mode 6)."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from swarmctl.records import read_tlog

    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    told = set()
    for rec in read_tlog(tlog).records:
        for m in parser.parse_buffer(rec.packet) or []:
            if m.get_type() == "COMMAND_LONG" and m.command == 176 and m.get_srcSystem() == 255:
                if (m.param2, m.param3) == (4, 6):
                    told.add(m.target_system)
    return told


def assert_aborted_and_landed(code: int, flight: Path) -> None:
    """A quickstart flight that a crashed task aborted: exit 1, ``mission_end`` aborted in the
    events and the report, and both UAVs told to land (PX4 LAND on the wire)."""
    import json

    from swarmctl.records import read_events

    assert code == 1
    end = read_events(flight / "events.jsonl").events[-1]
    assert (end["type"], end["reason"]) == ("mission_end", "aborted")
    assert json.loads((flight / "report.json").read_text())["end_reason"] == "aborted"
    assert told_to_land(flight / "flight.tlog") == {1, 2}
