"""The mock's simulated clock stops when its loop stalls (as a SITL autopilot's clock stops
with its process), so a stall cannot trip the offboard-loss timeout; and its tasks have an
owner: a crash in the tick ends the ``async with`` with ``MockCrashed``, logged."""

from __future__ import annotations

import asyncio
import json
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import MockCrashed
from tests.sitl_mock.clients import Pymav, fleet, until

STALL_WALL_S = 1.0


async def test_a_stalled_loop_does_not_advance_simulated_time_past_two_ticks() -> None:
    async with fleet("px4", speedup=10.0) as mock:
        await until(lambda: mock.ticks > 3, 3, "ticking")
        max_step = 2 * mock.speedup / mock.config.tick_hz  # two tick periods (docs)
        before = mock.clock()
        time.sleep(STALL_WALL_S)  # the whole loop stalls: 10 simulated s by the wall clock
        after = mock.clock()
        assert 0 <= after - before <= max_step
        ticks = mock.ticks
        await until(lambda: mock.ticks > ticks, 3, "a tick after the stall")
        await until(lambda: mock.clock() > after + 5.0, 5, "simulated time runs on")


async def test_px4_offboard_survives_a_stall_and_is_lost_after_com_of_loss_t() -> None:
    """At speedup 2 COM_OF_LOSS_T (1 s) is 0.5 s of wall time: a 1 s stall would be 2 s of
    simulated silence by the wall clock. The stall starts in the first tick in OFFBOARD
    (PX4 switched with a setpoint at most 0.5 s old), so the tick after it has seen at most
    0.5 s + two steps of silence and must still be in OFFBOARD."""
    async with fleet("px4", speedup=2.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        seen: dict[str, object] = {}

        def stall_in_offboard(t: float) -> None:
            if "stalled_at" not in seen:
                if v.mode_name == "OFFBOARD":
                    seen["stalled_at"] = t
                    seen["setpoint_t"] = v.setpoint.t_s
                    time.sleep(STALL_WALL_S)
            elif "mode_after" not in seen:
                seen["mode_after"] = v.mode_name
                seen["silent_after"] = v.setpoint.silent_s(t)

        try:
            await gcs.heartbeat()
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            takeoff = await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *[0.0] * 6, float("nan"))
            assert takeoff == M.MAV_RESULT_ACCEPTED
            await until(lambda: v.mode_name == "LOITER" and v.in_air, 10, "hold after takeoff")
            mock.on_tick.append(stall_in_offboard)
            gcs.setpoint(0.0, 0.0, -2.5)  # the only setpoint: then the mode, then silence
            offboard = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 0)
            assert await gcs.command(M.MAV_CMD_DO_SET_MODE, *offboard) == M.MAV_RESULT_ACCEPTED
            await until(lambda: "mode_after" in seen, 5, "the tick after the stall")
            assert seen["mode_after"] == "OFFBOARD", seen
            assert seen["silent_after"] < v.role("offboard_loss_s"), seen
            text = await gcs.recv("STATUSTEXT", 5, lambda m: "Offboard lost" in m.text)
            assert text is not None and v.mode_name == "LOITER"
            assert v.setpoint.t_s == seen["setpoint_t"]  # lost after that very setpoint
        finally:
            gcs.close()


async def test_a_crash_in_the_tick_ends_the_mock_with_an_error(tmp_path: Path) -> None:
    log = tmp_path / "mock.jsonl"

    def broken(t: float) -> None:
        raise ZeroDivisionError("a bug in a tick callback")

    with pytest.raises(MockCrashed, match="ZeroDivisionError"):
        async with fleet("px4", speedup=5.0, log_path=log) as mock:
            mock.on_tick.append(broken)
            await asyncio.sleep(10.0)  # cancelled by the crash, long before
            pytest.fail("the crash did not end the block")
    events = [json.loads(line) for line in log.read_text().splitlines()]
    crash = [e for e in events if e["event"] == "crash"]
    assert len(crash) == 1 and "a bug in a tick callback" in crash[0]["error"]
    assert events[-1]["event"] == "stop"


async def test_an_error_in_the_block_is_not_taken_for_a_crash() -> None:
    with pytest.raises(KeyError, match="the test's own"):
        async with fleet("px4", speedup=5.0) as mock:
            await until(lambda: mock.ticks > 1, 3, "ticking")
            raise KeyError("the test's own")


async def test_stop_cancels_the_tick_and_a_second_stop_is_harmless() -> None:
    mock = fleet("ardupilot", speedup=5.0)
    await mock.start()
    await until(lambda: mock.ticks > 1, 3, "ticking")
    assert mock.running
    await mock.stop()
    assert not mock.running
    ticks = mock.ticks
    await asyncio.sleep(0.1)
    assert mock.ticks == ticks
    await mock.stop()


def test_sitl_mock_exits_1_with_one_line_when_its_tick_crashes(monkeypatch, capsys) -> None:
    from sitl_mock import cli
    from sitl_mock.vehicle import Vehicle

    def broken_step(self, t_s, dt, blocked):
        raise RuntimeError("a bug in a vehicle")

    monkeypatch.setattr(Vehicle, "step", broken_step)
    assert cli.main(["--count", "1", "--base-port", "0", "--speedup", "5"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("sitl-mock: error: a task of the mock crashed: RuntimeError")
