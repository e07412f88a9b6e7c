"""Every fleet task has an owner: the fleet's TaskGroup (or a lone link's or vehicle's own); a
crash is logged with its traceback, raised once by ``check()``, and fails the flight, which
still lands; closing cancels and awaits everything, bounded."""

from __future__ import annotations

import asyncio
import logging

import pytest

from sitl_mock.ports import free_udp_port
from swarmctl.fleet import Fleet, FleetConfig, Vehicle, VehicleSpec
from swarmctl.wire.tasks import TaskFailed, TaskOwner
from tests.fleet.peer import PeerAutopilot, PeerConfig
from tests.fly.conftest import assert_aborted_and_landed, fly_quickstart

FAST = FleetConfig(discover_timeout_s=1.0, settle_s=0.3)


async def _until(predicate, what: str, polls: int = 400) -> None:
    for _ in range(polls):  # bounded: 400 polls of 10 ms
        if predicate():
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"never: {what}")


def _task_names() -> set[str]:
    return {t.get_name() for t in asyncio.all_tasks()}


async def test_a_crashed_fleet_task_is_logged_raised_once_and_the_others_keep_running(
    monkeypatch, caplog
):
    async def crash(self: Vehicle) -> None:
        raise RuntimeError("monitor boom")

    monkeypatch.setattr(Vehicle, "_watch_link", crash)
    port = free_udp_port()
    spec = VehicleSpec("u0", (0, 0))
    async with PeerAutopilot(("127.0.0.1", port), PeerConfig(sysid=1)) as peer:
        async with Fleet([spec], 1.0, network=f"udpin:127.0.0.1:{port}", config=FAST) as fleet:
            await _until(lambda: fleet.tasks.failure is not None, "the crash is recorded")
            with pytest.raises(TaskFailed, match="fleet task u0 link failed: RuntimeError"):
                fleet.check()
            fleet.check()  # once: the abort that follows must be able to tick
            beats = peer.state.heartbeats_from_gcs
            v = fleet.vehicles["u0"]
            await v.wait_ready(2.0)
            await v.arm()  # the vehicle's other tasks and the link still work
            assert v.armed
            await _until(lambda: peer.state.heartbeats_from_gcs > beats, "the GCS heartbeat")
            assert "u0 streams" in _task_names()
        assert fleet.tasks.running == 0 and not fleet.tasks.is_open
    assert "u0 streams" not in _task_names()
    crashed = [r for r in caplog.records if "task u0 link failed" in r.getMessage()]
    assert crashed and crashed[0].exc_info is not None  # logged with its traceback


async def test_a_lone_link_and_vehicle_own_their_tasks_and_cancel_them_on_close(link):
    async with PeerAutopilot(link.local_address, PeerConfig(sysid=3)):
        async with Vehicle(link, 3, name="lone") as v:
            await v.wait_connected(2.0)
            assert {"lone link", "lone streams", "lone setpoints"} <= _task_names()
        assert not {"lone link", "lone streams", "lone setpoints"} & _task_names()
        assert any(n.startswith("gcs heartbeat") for n in _task_names())  # the link's own


async def test_closing_is_bounded_when_a_task_ignores_its_cancellation(caplog):
    release = asyncio.Event()

    async def stubborn() -> None:
        while not release.is_set():
            try:
                await release.wait()
            except asyncio.CancelledError:
                continue  # ignores it

    owner = TaskOwner("test", close_timeout_s=0.2)
    await owner.open()
    task = owner.spawn("stubborn", stubborn())
    await asyncio.sleep(0)
    with caplog.at_level(logging.ERROR):
        await owner.aclose()  # returns although the task still runs
    assert not task.done()
    assert any("did not stop when cancelled: stubborn" in r.getMessage() for r in caplog.records)
    release.set()
    await task
    with pytest.raises(RuntimeError, match="while the owner is closed"):
        owner.spawn("late", stubborn())


async def test_a_crashing_fleet_task_aborts_the_flight_and_lands_the_fleet(tmp_path, monkeypatch):
    """A vehicle's link monitor crashes in the air: the flight fails loudly and lands."""

    async def crash_in_the_air(self: Vehicle) -> None:
        for _ in range(100_000):  # bounded: the flight takes off long before
            if self.in_air:
                raise RuntimeError("monitor boom")
            await asyncio.sleep(0.01)

    monkeypatch.setattr(Vehicle, "_watch_link", crash_in_the_air)
    assert_aborted_and_landed(*await fly_quickstart(tmp_path))
