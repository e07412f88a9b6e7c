from __future__ import annotations

import pytest

from swarmctl.bench.targets import metric_targets, suite_means, targets_table


def _doc(means: dict[str, list[float | None]], bounds: list[int]) -> dict:
    algorithms = list(means)
    scenarios = []
    for i, bound in enumerate(bounds):
        results = {
            a: {
                m: {"mean": means[a][i], "ci95": 0.0, "runs": 20 if means[a][i] else 0}
                for m in ("steps_to_all_victims", "steps_to_full_map")
            }
            for a in algorithms
        }
        scenarios.append(
            {
                "name": f"s{i}",
                "results": results,
                "lower_bound": {"steps_to_all_victims": bound, "steps_to_full_map": bound},
            }
        )
    return {"algorithms": algorithms, "scenarios": scenarios}


def test_gain_worst_and_bound_ratio_by_hand():
    doc = _doc(
        {"ours": [80.0, 120.0], "a": [100.0, 100.0], "b": [90.0, 150.0]},
        bounds=[40, 100],
    )
    t = metric_targets(doc, "ours", "steps_to_all_victims")
    assert t.best_other == "a"  # suite means: a 100, b 120
    assert t.gain == pytest.approx(1 - 100 / 100)  # ours 100 as well
    assert t.per_scenario == {"s0": pytest.approx(80 / 90), "s1": pytest.approx(1.2)}
    assert (t.worst, t.worst_scenario) == (pytest.approx(1.2), "s1")
    assert t.bound_ratio == pytest.approx((80 / 40 + 120 / 100) / 2)


def test_unreached_scenarios_are_left_out_and_counted():
    doc = _doc({"ours": [50.0, 20.0], "a": [100.0, None]}, bounds=[25, 5])
    t = metric_targets(doc, "ours", "steps_to_full_map")
    assert t.skipped == 1 and t.gain == pytest.approx(0.5) and t.worst == pytest.approx(0.5)


def test_table_says_met_or_by_how_much_it_is_missed():
    doc = _doc({"ours": [80.0, 80.0], "a": [100.0, 100.0]}, bounds=[50, 50])
    lines = targets_table(doc, "ours", {"steps_to_all_victims": 1.5, "steps_to_full_map": 2.0})
    assert "20.0 % (met)" in lines[2]
    assert "0.80 on s0 (met)" in lines[2]
    assert "1.60 (<= 1.5: missed by 0.10)" in lines[2]
    assert "1.60 (<= 2.0: met)" in lines[3]


def test_suite_means_are_means_of_the_scenario_means():
    doc = _doc({"ours": [80.0, 120.0], "a": [100.0, 100.0]}, bounds=[40, 100])
    assert suite_means(doc, "steps_to_full_map") == {"ours": 100.0, "a": 100.0}
