"""The flight's side tasks: owned by one TaskGroup, cancelled when the flight ends, and a crash
among them aborts the flight, which still lands the fleet."""

from __future__ import annotations

import asyncio

import pytest

from swarmctl.flight.preflight import Preflight
from swarmctl.flight.tasks import FlightTasks
from swarmctl.flight.uav import MissionAborted
from tests.fly.conftest import assert_aborted_and_landed, fly_quickstart


async def _crash() -> None:
    raise RuntimeError("boom")


async def test_a_crashed_task_aborts_once_and_a_running_one_is_cancelled_at_the_end():
    cancelled = asyncio.Event()

    async def forever() -> None:
        try:
            await asyncio.sleep(3600)
        finally:
            cancelled.set()

    async with FlightTasks() as tasks:
        long = tasks.spawn("forever", forever())
        tasks.spawn("crash", _crash())
        tasks.spawn("crash again", _crash())
        await asyncio.sleep(0.01)
        with pytest.raises(MissionAborted, match="a flight task failed: crash: RuntimeError"):
            tasks.check()
        tasks.check()  # the flight fails once: its emergency landing goes on
    assert long.cancelled() and cancelled.is_set()
    with pytest.raises(RuntimeError, match="outside the flight"):
        tasks.spawn("late", _crash())


async def test_a_crashing_side_task_aborts_the_flight_and_lands_the_fleet(tmp_path, monkeypatch):
    original = Preflight.run

    async def preflight_then_crash(self):
        await original(self)
        self.state.tasks.spawn("test crash", _crash())

    monkeypatch.setattr(Preflight, "run", preflight_then_crash)
    assert_aborted_and_landed(*await fly_quickstart(tmp_path))
