from __future__ import annotations

import numpy as np
import pytest

from swarmctl.errors import UserError
from swarmctl.planning.gwo import a_coefficient, gwo_step, optimize
from swarmctl.planning.qtable import QTable, load_tables, save_tables


def test_a_falls_linearly_from_two_to_zero():
    assert a_coefficient(0, 10) == 2.0
    assert a_coefficient(5, 10) == pytest.approx(1.0)
    assert a_coefficient(10, 10) == 0.0


def test_gwo_step_with_a_zero_and_leaders_together_lands_on_them():
    rng = np.random.default_rng(0)
    leaders = np.array([[3.0, 4.0]] * 3)
    moved = gwo_step(np.zeros((5, 2)), leaders, 0.0, rng)
    assert np.allclose(moved, leaders[0])


def test_gwo_converges_on_a_convex_fitness():
    rng = np.random.default_rng(1)
    target = np.array([7.0, -3.0])

    def evaluate(x):
        return x, -((x - target) ** 2).sum(axis=1)

    start = rng.uniform(-20, 20, size=(12, 2))
    first = evaluate(start)[1].max()
    result = optimize(evaluate, start, 60, rng)
    assert np.linalg.norm(result.best - target) < 0.5
    assert result.best_fitness >= first


def test_q_update_is_eq21_by_hand():
    t = QTable(n_cells=4, n_victims=1, init=0.0)
    s, s2 = t.state(1, 0), t.state(2, 0)
    t.q[s2] = [0, 1, 2, 5, 0, 0, 0, 0, 0]
    t.q[s, 3] = 1.0
    new = t.update(s, 3, -1.0, s2, alpha=0.5, gamma=0.9)
    assert new == pytest.approx(1.0 + 0.5 * (-1.0 + 0.9 * 5 - 1.0))
    assert t.update(s, 4, -20.0, None, 0.5, 0.9) == pytest.approx(-10.0)  # terminal
    assert t.state(1, 5) == t.state(1, 1)  # victim count capped


def test_q_tables_round_trip_and_bad_files_are_user_errors(tmp_path):
    t = QTable(3, 0, -10.0)
    t.q[1, 2] = 4.5
    save_tables(tmp_path / "q.npz", {"uav1": t}, {"uav1": 17})
    qs, steps = load_tables(tmp_path / "q.npz")
    assert np.array_equal(qs["uav1"], t.q) and steps == {"uav1": 17}
    (tmp_path / "bad.npz").write_text("nope")
    with pytest.raises(UserError, match="bad.npz"):
        load_tables(tmp_path / "bad.npz")
