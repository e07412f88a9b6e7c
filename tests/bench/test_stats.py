from __future__ import annotations

import math

import numpy as np
import pytest

from swarmctl.bench.stats import mean_ci95, summarize

T_975_DF4 = 2.7764451051977934  # Student t quantile, 97.5 %, 4 degrees of freedom (tables)


def test_mean_and_t_interval_of_known_sample():
    s = summarize([1, 2, 3, 4, 5])
    assert s.mean == pytest.approx(3.0)
    assert s.ci95 == pytest.approx(T_975_DF4 * math.sqrt(2.5) / math.sqrt(5))
    assert s.runs == 5


def test_unreached_runs_are_excluded_and_not_counted():
    s = summarize([10, None, 20, None])
    assert s.mean == pytest.approx(15.0)
    assert s.runs == 2


def test_no_run_reached_gives_no_mean():
    s = summarize([None, None])
    assert (s.mean, s.ci95, s.runs) == (None, None, 0)


def test_single_value_has_no_interval_and_equal_values_have_zero():
    assert summarize([7]).ci95 is None
    assert summarize([4, 4, 4]).ci95 == pytest.approx(0.0)


def test_booleans_average_to_a_rate():
    assert summarize([True, False, True, True]).mean == pytest.approx(0.75)


def test_columnwise_mean_ci_matches_scalar_summary():
    samples = np.array([[1.0, 10.0], [2.0, 30.0], [6.0, 20.0]])
    mean, half = mean_ci95(samples)
    for col in range(2):
        s = summarize(samples[:, col].tolist())
        assert mean[col] == pytest.approx(s.mean)
        assert half[col] == pytest.approx(s.ci95)
