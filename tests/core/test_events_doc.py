"""docs/records.md's events table and ``swarmctl.events`` say the same: every type fly writes
is documented with its fields in order, and every documented type is one fly writes."""

from __future__ import annotations

import ast
import re
from pathlib import Path

from swarmctl import events
from swarmctl.flight.uav import UavState

ROOT = Path(__file__).resolve().parents[2]


def _without_parentheses(text: str) -> str:
    out, depth = [], 0
    for ch in text:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth = max(0, depth - 1)
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def _table() -> dict[str, tuple[str, str]]:
    """{type: (names of its fields, the raw fields cell)} from the events.jsonl table."""
    text = (ROOT / "docs" / "records.md").read_text()
    section = text.split("## events.jsonl", 1)[1].split("\n## ", 1)[0]
    rows: dict[str, tuple[str, str]] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 or not cells[0].startswith("`"):
            continue
        names = ",".join(re.findall(r"`([a-z_]+)`", _without_parentheses(cells[1])))
        for type_ in re.findall(r"`([a-z_]+)`", cells[0]):
            rows[type_] = (names, cells[1])
    return rows


def _emitted_by_flight() -> set[str]:
    """The event types constructed anywhere in swarmctl/flight/ (``ev.<Class>(...)``)."""
    found = set()
    for path in (ROOT / "swarmctl" / "flight").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                owner = node.func.value
                if isinstance(owner, ast.Name) and owner.id == "ev":
                    found.add(getattr(events, node.func.attr).TYPE)
    return found


def test_every_event_fly_writes_is_documented_and_every_documented_one_is_written():
    table = _table()
    assert len(table) >= 19
    assert _emitted_by_flight() == set(events.EVENT_TYPES) == set(table)


def test_the_documented_fields_are_the_dataclass_fields_in_order():
    table = _table()
    for type_, cls in events.EVENT_TYPES.items():
        assert table[type_][0] == ",".join(cls.field_names()), type_


def test_the_state_event_lists_the_uav_states():
    listed = _table()["state"][1].split("UavState`:", 1)[1].split(")", 1)[0]
    assert [s.strip() for s in listed.split(",")] == [s.value for s in UavState]


def test_an_event_is_written_with_its_json_names():
    decision = events.Decision(3, "uav1", [0, 1], [0, 2], 3)
    assert decision.fields() == {
        "step": 3,
        "uav": "uav1",
        "from": [0, 1],
        "to": [0, 2],
        "action": 3,
    }
