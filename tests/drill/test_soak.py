"""The soak benchmark, short: the 16-UAV fleet flies a few missions in one event loop; no
asyncio task outlives its flight, and every event and packet written is read back. (The
30-minute run with its RSS figure is ``python benchmarks/soak.py``; RSS after one warm-up
flight says little, so it is printed, not judged, here.)"""

from __future__ import annotations

import asyncio

import pytest

from benchmarks.soak import soak


@pytest.mark.slow
def test_a_short_soak_leaks_no_task_and_loses_no_record(tmp_path):
    figures = asyncio.run(soak(16, sim_minutes=0.0, speedup=10.0, warmup=2, logs=tmp_path))
    assert figures.flights == 3 and set(figures.exit_codes) == {0}
    assert set(figures.end_reasons) == {"victims"}
    assert figures.tasks_stable, figures.tasks
    assert figures.events_lost == 0 and figures.events_written > 0
    assert figures.packets_lost == 0 and figures.packets_written > 0
    print("\n".join(figures.lines()))
