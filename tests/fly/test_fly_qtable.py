"""planner.qtable_out and qtable_in in fly: a flight saves what it learnt, the next starts there."""

from __future__ import annotations

import numpy as np
import pytest

from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.planning.qtable import load_tables
from swarmctl.records import iter_events, read_events

PLANNER = "planner: {algorithm: gwo-iql, seed: 0}"


def _decisions(flight_dir):
    events = read_events(flight_dir / "events.jsonl")
    return [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(events, "decision")
    ]


def _variant(tmp_path, name, planner):
    text = (tmp_path / "q.yaml").read_text().replace(PLANNER, planner)
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_fly_saves_the_q_table_and_a_second_flight_starts_from_it(tmp_path, quickstart_copy):
    quickstart_copy(name="q")
    first = _variant(tmp_path, "first", "planner: {algorithm: gwo-iql, seed: 0, qtable_out: a.npz}")
    assert main(["fly", str(first), "--logs", str(tmp_path / "l1"), "--no-live"]) == 0
    qs, steps = load_tables(tmp_path / "a.npz")
    assert set(qs) == {"uav1", "uav2"} and all(n > 0 for n in steps.values())
    # the table fly learnt is the one bench learns on the same mission and seed
    bench_out = _variant(
        tmp_path, "bench", "planner: {algorithm: gwo-iql, seed: 0, qtable_out: b.npz}"
    )
    run_mission(load_mission(bench_out), stop_when="victims")
    bench_qs, bench_steps = load_tables(tmp_path / "b.npz")
    assert bench_steps == steps
    assert all(np.array_equal(qs[a], bench_qs[a]) for a in qs)

    second = _variant(
        tmp_path,
        "second",
        "planner: {algorithm: gwo-iql, seed: 0, qtable_in: a.npz, qtable_out: c.npz}",
    )
    assert main(["fly", str(second), "--logs", str(tmp_path / "l2"), "--no-live"]) == 0
    (flight2,) = list((tmp_path / "l2").iterdir())
    decisions = _decisions(flight2)
    # it went on from the loaded table: the step counts continue from the first flight's
    _, steps2 = load_tables(tmp_path / "c.npz")
    for agent, n in steps.items():
        assert steps2[agent] == n + sum(1 for d in decisions if d[1] == agent)
    # and it flew what bench decides when it loads the same table
    bench2 = _variant(
        tmp_path, "bench2", "planner: {algorithm: gwo-iql, seed: 0, qtable_in: a.npz}"
    )
    loaded = run_mission(load_mission(bench2), stop_when="victims", keep_trace=True).trace
    assert decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in loaded]


def test_an_unwritable_qtable_out_is_a_one_line_error(tmp_path, quickstart_copy, capsys):
    quickstart_copy(name="q")
    bad = _variant(
        tmp_path,
        "bad",
        "planner: {algorithm: gwo-iql, seed: 0, qtable_out: missing-dir/a.npz}",
    )
    code = main(["fly", str(bad), "--logs", str(tmp_path / "l"), "--no-live", "--max-wall-s", "1"])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "planner.qtable_out" in err[0] and "missing-dir" in err[0]


@pytest.mark.slow
def test_fly_qtables_flag_starts_from_tables_trained_by_bench(tmp_path, quickstart_copy):
    """``fly --qtables`` is ``bench --qtables``: the flight decides what bench decides from the
    same tables (here written by a bench run, as ``swarmctl train`` writes them)."""
    quickstart_copy(name="q")
    trained = _variant(tmp_path, "t", "planner: {algorithm: gwo-iql, seed: 0, qtable_out: t.npz}")
    run_mission(load_mission(trained), stop_when="victims")
    plain = _variant(tmp_path, "plain", "planner: {algorithm: gwo-iql, seed: 0, qtable_out: c.npz}")
    logs = tmp_path / "logs"
    args = ["fly", str(plain), "--qtables", str(tmp_path / "t.npz")]
    assert main([*args, "--logs", str(logs), "--no-live"]) == 0
    (flight,) = list(logs.iterdir())
    loaded = _variant(
        tmp_path, "loaded", "planner: {algorithm: gwo-iql, seed: 0, qtable_in: t.npz}"
    )
    expected = run_mission(load_mission(loaded), stop_when="victims", keep_trace=True).trace
    assert _decisions(flight) == [(s, a, tuple(f), tuple(t)) for s, a, f, t in expected]
    # it went on from the given tables: the saved step counts continue from them
    _, before = load_tables(tmp_path / "t.npz")
    _, after = load_tables(tmp_path / "c.npz")
    for agent, n in before.items():
        assert after[agent] == n + sum(1 for d in _decisions(flight) if d[1] == agent)


def test_fly_qtables_that_do_not_exist_are_a_one_line_error(tmp_path, capsys):
    from tests.fly.conftest import MISSIONS

    code = main(["fly", str(MISSIONS / "quickstart.yaml"), "--qtables", str(tmp_path / "x.npz")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"swarmctl fly: error: --qtables: {tmp_path / 'x.npz'}: no such file or directory"
    ]
