"""The flight's side tasks: owned by one TaskGroup, cancelled when the flight ends, and a crash
among them aborts the flight, which still lands the fleet."""

from __future__ import annotations

import asyncio
import io
import json

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl.flight import FlyOptions, fly
from swarmctl.flight.preflight import Preflight
from swarmctl.flight.tasks import FlightTasks
from swarmctl.flight.uav import MissionAborted
from swarmctl.records import read_events, read_tlog
from tests.fly.conftest import MISSIONS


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
    code = await fly(
        FlyOptions(
            mission_path=MISSIONS / "quickstart.yaml",
            logs_dir=tmp_path,
            live=False,
            out=io.StringIO(),
        )
    )
    assert code == 1
    (flight,) = list(tmp_path.iterdir())
    end = read_events(flight / "events.jsonl").events[-1]
    assert (end["type"], end["reason"]) == ("mission_end", "aborted")
    assert json.loads((flight / "report.json").read_text())["end_reason"] == "aborted"
    # both UAVs were told to land: DO_SET_MODE to PX4 LAND (main 4, sub 6) on the wire
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    told = set()
    for rec in read_tlog(flight / "flight.tlog").records:
        for m in parser.parse_buffer(rec.packet) or []:
            if m.get_type() == "COMMAND_LONG" and m.command == 176 and m.get_srcSystem() == 255:
                if (m.param2, m.param3) == (4, 6):
                    told.add(m.target_system)
    assert told == {1, 2}
