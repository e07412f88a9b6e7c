"""``fleet_min``: the fewest UAVs that must make it through preflight (docs/mission-format.md)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from swarmctl.errors import MissionError
from swarmctl.mission import mission_from_text
from swarmctl.world import save_movingai

BASE = """\
world:
  map: room.map
  victims: [[1, 4]]
fleet:
  - {id: a, start: [1, 1]}
  - {id: b, start: [1, 2]}
"""


@pytest.fixture
def room(tmp_path: Path) -> Path:
    blocked = np.zeros((4, 6), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    save_movingai(tmp_path / "room.map", blocked)
    return tmp_path


def test_fleet_min_defaults_to_none_and_takes_1_to_the_fleet_size(room):
    assert mission_from_text(BASE, "m.yaml", room).fleet_min is None
    assert mission_from_text(BASE + "fleet_min: 2\n", "m.yaml", room).fleet_min == 2


@pytest.mark.parametrize(
    ("value", "problem"),
    [
        ("3", "fleet_min: must be in 1..2, got 3"),
        ("0", "fleet_min: must be in 1..2, got 0"),
        ("1.5", "fleet_min: expected an integer, got float 1.5"),
        ("all", "fleet_min: expected an integer, got str 'all'"),
    ],
)
def test_a_bad_fleet_min_is_one_line_naming_its_line(room, value, problem):
    with pytest.raises(MissionError) as info:
        mission_from_text(BASE + f"fleet_min: {value}\n", "m.yaml", room)
    assert str(info.value) == f"m.yaml:7: {problem}"
