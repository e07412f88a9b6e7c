from __future__ import annotations

import numpy as np
import pytest

from swarmctl.errors import UserError
from swarmctl.planning.grey_wolf import a_coefficient, coefficients, gwo_step, optimize
from swarmctl.planning.qtable import QTable, load_tables, save_tables
from swarmctl.planning.registry import make_planner

from .conftest import drive


def test_a_falls_linearly_from_two_to_zero():
    assert a_coefficient(0, 10) == 2.0
    assert a_coefficient(5, 10) == pytest.approx(1.0)
    assert a_coefficient(10, 10) == 0.0


def test_gwo_step_with_a_zero_and_leaders_together_lands_on_them():
    rng = np.random.default_rng(0)
    leaders = np.array([[3.0, 4.0]] * 3)
    big_c = 2.0 * rng.random((3, 5, 2))
    moved = gwo_step(np.zeros((5, 2)), leaders, np.zeros((3, 5, 2)), big_c)
    assert np.allclose(moved, leaders[0])


def test_coefficients_are_eq10_11_drawn_iteration_by_iteration():
    big_a, big_c = coefficients(4, 5, 2, np.random.default_rng(3))
    rng = np.random.default_rng(3)
    for it in range(4):
        a = a_coefficient(it, 4)
        r1, r2 = rng.random((3, 5, 2)), rng.random((3, 5, 2))
        assert np.array_equal(big_a[it], 2.0 * a * r1 - a)
        assert np.array_equal(big_c[it], 2.0 * r2)


def _snap_to(points: np.ndarray, fitness: np.ndarray):
    def evaluate(x):
        idx = ((x[:, None, :] - points[None, :, :]) ** 2).sum(axis=2).argmin(axis=1)
        return points[idx], fitness[idx]

    return evaluate


def test_gwo_ceiling_stops_early_with_the_same_best_and_the_same_draws():
    rng = np.random.default_rng(5)
    for trial in range(50):
        points = rng.integers(0, 20, size=(12, 2)).astype(float)
        fitness = rng.integers(0, 4, size=12).astype(float)  # many ties
        evaluate = _snap_to(points, fitness)
        start = points[rng.choice(12, size=int(rng.integers(1, 7)), replace=False)]
        full_rng, cut_rng = np.random.default_rng(trial), np.random.default_rng(trial)
        full = optimize(evaluate, start, 6, full_rng)
        cut = optimize(evaluate, start, 6, cut_rng, ceiling=float(fitness.max()))
        assert np.array_equal(full.best, cut.best)
        assert full_rng.random() == cut_rng.random()


def test_gwo_with_fewer_than_three_wolves_reports_the_fitness_of_its_best_point():
    rng = np.random.default_rng(2)
    for _ in range(50):
        points = rng.uniform(0, 10, size=(5, 2))
        fitness = rng.random(5)
        evaluate = _snap_to(points, fitness)
        result = optimize(evaluate, points[rng.choice(5, 2, replace=False)], 6, rng)
        assert result.best_fitness == evaluate(result.best[None, :])[1][0]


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


@pytest.mark.parametrize("seed", [0, 3])
def test_one_uav_fresh_gwo_iql_takes_gwos_decisions(maze, seed):
    """Separate streams: with one UAV nothing is refused, so a fresh table never prefers an
    action and gwo-iql (GWO consulted per target) must decide exactly as gwo."""
    starts = {"a": (1, 1)}
    assert drive(maze, starts, "gwo-iql", seed).trace == drive(maze, starts, "gwo", seed).trace


def test_per_action_consult_searches_again_at_exploratory_actions(maze):
    starts = {"a": (1, 1)}
    always = {"consult": "per-action", "epsilon_start": 1.0, "epsilon_end": 1.0}
    per_action = drive(maze, starts, "gwo-iql", 0, params=always)
    per_target = drive(maze, starts, "gwo-iql", 0, params={**always, "consult": "per-target"})
    assert per_action.trace != per_target.trace
    assert per_action.done_reason == per_target.done_reason == "explored"
    with pytest.raises(UserError, match=r"planner\.params\.consult"):
        make_planner("gwo-iql", {"consult": "sometimes"})
