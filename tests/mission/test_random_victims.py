"""``world.victims: {random: N}``: drawn per run from the planner seed, one-line errors."""

from __future__ import annotations

import pytest

from swarmctl.wire.sensor import visible_free_cells
from swarmctl.world.victims import victim_candidates

from .test_validation import BASE, base_dir, error, line_of, load

__all__ = ["base_dir"]  # the fixture, shared with test_validation

RANDOM = BASE.replace("victims: [[1, 8], [3, 3]]", "victims: {random: 2}")


def test_random_victims_are_drawn_from_the_planner_seed(base_dir):
    m = load(RANDOM, base_dir)
    assert m.victims_random == 2 and len(m.world.victims) == 2
    again = load(RANDOM, base_dir)
    assert again.world.victims == m.world.victims
    seeds = {m.with_planner(seed=s).world.victims for s in range(12)}
    assert len(seeds) > 1
    assert m.with_planner(seed=5).world.victims == m.with_planner(seed=5).world.victims
    assert m.with_planner(seed=3).with_planner(seed=0).world.victims == m.world.victims
    blocked = m.world.blocked
    seen = {tuple(c) for s in m.starts.values() for c in visible_free_cells(blocked, s, m.sensor)}
    allowed = {tuple(c) for c in victim_candidates(m.world, list(m.starts.values()), m.sensor)}
    for victims in seeds:
        assert len(set(victims)) == 2
        assert set(victims) <= allowed and not set(victims) & seen


def test_a_fixed_mission_drawn_keeps_its_victim_count(base_dir):
    fixed = load(BASE, base_dir)
    drawn = fixed.with_random_victims()
    assert drawn.victims_random == 2 and len(drawn.world.victims) == 2
    assert fixed.with_planner(seed=4).world.victims == fixed.world.victims  # fixed stays fixed


@pytest.mark.parametrize(
    ("spec", "problem"),
    [
        # 27 reachable free cells (6x10 room, 4 wall cells, the pocket), 6 seen from the starts
        ("{random: 0}", "world.victims.random: must be >= 1, got 0"),
        ("{random: two}", "world.victims.random: expected an integer, got str 'two'"),
        ("{randum: 2}", "world.victims.randum: unknown key 'randum' (did you mean 'random'?)"),
        ("{}", "world.victims: missing required key 'random'"),
        ("3", "world.victims: expected a list of cells or {random: N}, got int"),
        (
            "{random: 500}",
            "world.victims.random: only 21 reachable free cells lie outside the starts' "
            "sensing reach, cannot draw 500 victims",
        ),
    ],
)
def test_bad_random_victims_are_one_line_errors(base_dir, spec, problem):
    text = BASE.replace("[[1, 8], [3, 3]]", spec)
    err = error(text, base_dir)
    assert str(err) == f"m.yaml:{line_of(text, 'victims:')}: {problem}"
