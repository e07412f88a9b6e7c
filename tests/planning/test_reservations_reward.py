from __future__ import annotations

from swarmctl.planning.reservations import resolve
from swarmctl.planning.reward import RewardParams, step_reward


def test_two_agents_never_end_in_one_cell_first_in_fleet_order_wins():
    end, refused = resolve(["a", "b"], {"a": (0, 0), "b": (0, 2)}, {"a": (0, 1), "b": (0, 1)})
    assert end == {"a": (0, 1), "b": (0, 2)} and refused == {"b"}


def test_swap_is_refused_and_chains_back_to_a_hold():
    end, refused = resolve(["a", "b"], {"a": (0, 0), "b": (0, 1)}, {"a": (0, 1), "b": (0, 0)})
    assert end == {"a": (0, 0), "b": (0, 1)} and refused == {"a", "b"}


def test_crossing_diagonals_are_refused():
    end, refused = resolve(["a", "b"], {"a": (0, 0), "b": (0, 1)}, {"a": (1, 1), "b": (1, 0)})
    assert refused == {"b"} and end["b"] == (0, 1) and end["a"] == (1, 1)


def test_following_a_leaving_agent_is_allowed_and_a_holder_blocks():
    end, refused = resolve(["b", "a"], {"a": (0, 1), "b": (0, 0)}, {"a": (0, 2), "b": (0, 1)})
    assert end == {"a": (0, 2), "b": (0, 1)} and not refused
    end, refused = resolve(["b", "a"], {"a": (0, 1), "b": (0, 0)}, {"b": (0, 1)})
    assert refused == {"b"} and end["b"] == (0, 0)


def test_reward_cases_and_precedence():
    p = RewardParams()
    assert step_reward(p, failed=False, new_victims=0, refused=False, revisit=False) == -1
    assert step_reward(p, failed=False, new_victims=2, refused=False, revisit=True) == 20
    assert step_reward(p, failed=False, new_victims=0, refused=True, revisit=True) == -3
    assert step_reward(p, failed=False, new_victims=0, refused=False, revisit=True) == -1
    assert step_reward(p, failed=True, new_victims=1, refused=False, revisit=False) == -20
    q = RewardParams(revisit=2.0, step=0.5)
    assert step_reward(q, failed=False, new_victims=0, refused=False, revisit=True) == -2.0
    assert step_reward(q, failed=False, new_victims=0, refused=False, revisit=False) == -0.5
