"""The setpoint stream: rate as asked, stops when the watchdog is not fed, target guard."""

from __future__ import annotations

import asyncio
import time

import pytest

from swarmctl.fleet import Vehicle, VehicleConfig
from tests.fleet.peer import PeerAutopilot, PeerConfig


def _count_between(peer: PeerAutopilot, t0: float, t1: float) -> int:
    return sum(1 for t, _ in peer.state.setpoints if t0 <= t < t1)


@pytest.mark.parametrize("rate_hz", [20.0, 50.0, 200.0])
async def test_stream_rate_is_as_asked(link, rate_hz):
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1, config=VehicleConfig(setpoint_rate_hz=rate_hz)) as v:
            await v.wait_connected(2.0)
            v.set_target((1, 1), 2.0)
            v.feed_watchdog(2.0)
            await asyncio.sleep(0.2)
            t0 = time.monotonic()
            await asyncio.sleep(1.0)
            count = _count_between(peer, t0, time.monotonic())
    assert abs(count - rate_hz) <= max(3, 0.05 * rate_hz), count


async def test_rate_is_capped(link):
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1) as v:
            await v.wait_connected(2.0)
            v.set_stream_rate(5000.0)
            v.set_target((0, 0), 2.0)
            v.feed_watchdog(2.0)
            t0 = time.monotonic()
            await asyncio.sleep(0.5)
            count = _count_between(peer, t0, time.monotonic())
    assert 90 <= count <= 105  # 200 Hz cap


async def test_watchdog_stops_the_stream_and_fires_once(link):
    trips = []
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1, config=VehicleConfig(setpoint_rate_hz=100)) as v:
            v.on_watchdog = lambda: trips.append(time.monotonic())
            await v.wait_connected(2.0)
            v.set_target((1, 0), 2.0)
            fed = time.monotonic()
            v.feed_watchdog(0.2)
            await asyncio.sleep(0.6)
            assert len(trips) == 1
            assert 0.2 <= trips[0] - fed <= 0.25
            assert not v.streaming
            quiet_from = trips[0] + 0.02  # a datagram in flight may land just after
            assert _count_between(peer, quiet_from, time.monotonic()) == 0
            assert 15 <= _count_between(peer, fed, trips[0]) <= 22
            # feeding again resumes the stream
            v.feed_watchdog(0.2)
            t1 = time.monotonic()
            await asyncio.sleep(0.1)
            assert v.streaming and _count_between(peer, t1, time.monotonic()) >= 5
            await asyncio.sleep(0.3)
            assert len(trips) == 2


async def test_never_fed_never_streams(link):
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1) as v:
            await v.wait_connected(2.0)
            v.set_target((1, 0), 2.0)
            await asyncio.sleep(0.2)
            assert not v.streaming
    assert peer.state.setpoints == []


async def test_stop_stream_is_deliberate_no_watchdog_event(link):
    trips = []
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1, config=VehicleConfig(setpoint_rate_hz=100)) as v:
            v.on_watchdog = lambda: trips.append(1)
            await v.wait_connected(2.0)
            v.set_target((1, 0), 2.0)
            v.feed_watchdog(0.1)
            await asyncio.sleep(0.05)
            v.stop_stream()
            stopped = time.monotonic()
            await asyncio.sleep(0.2)
            assert _count_between(peer, stopped + 0.02, time.monotonic()) == 0
    assert trips == []


async def test_target_guard_refuses_and_reports(link):
    refused = []
    walls = {(2, 0)}
    async with PeerAutopilot(link.local_address, PeerConfig()) as peer:
        async with Vehicle(link, 1, start_cell=(1, 0), cell_size_m=4.0) as v:
            v.target_guard = lambda cell: "wall" if cell in walls else None
            v.on_refused = lambda cell, reason: refused.append((cell, reason))
            await v.wait_connected(2.0)
            v.set_target((1, 1), 2.0)
            v.feed_watchdog(1.0)
            v.set_target((2, 0), 2.0)  # refused: the previous target stays
            await asyncio.sleep(0.15)
            assert refused == [((2, 0), "wall")] and v.refused == 1
            assert v.target_cell == (1, 1)
    # the wall cell's centre (north 4 m from the start cell) was never sent
    assert peer.state.setpoints
    assert {(m.x, m.y, m.z) for _, m in peer.state.setpoints} == {(0.0, 4.0, -2.0)}


async def test_shared_clock_streams_each_vehicle_and_trips_watchdogs_separately(link):
    from swarmctl.fleet.setpoints import StreamClock
    from swarmctl.wire.tasks import TaskOwner

    clock = StreamClock(50.0)
    trips = []
    try:
        async with (
            TaskOwner("test") as tasks,
            PeerAutopilot(link.local_address, PeerConfig(sysid=1)) as p1,
            PeerAutopilot(link.local_address, PeerConfig(sysid=2)) as p2,
            Vehicle(link, 1, clock=clock) as v1,
            Vehicle(link, 2, clock=clock) as v2,
        ):
            clock.start("test clock", tasks)
            v1.on_watchdog = lambda: trips.append(1)
            v2.on_watchdog = lambda: trips.append(2)
            await v1.wait_connected(2.0)
            await v2.wait_connected(2.0)
            for v in (v1, v2):
                v.set_target((1, 1), 2.0)
            v1.feed_watchdog(0.2)
            t0 = time.monotonic()
            for _ in range(10):
                v2.feed_watchdog(0.2)
                await asyncio.sleep(0.05)
            t1 = time.monotonic()
            assert trips == [1]
            # v1 streamed 0.2 s and stopped (nothing sent after its deadline; what was sent
            # may arrive a little late on a loaded machine), v2 the whole 0.5 s
            assert _count_between(p1, t0 + 0.45, t1 + 1.0) == 0
            assert _count_between(p2, t0 + 0.3, t1) >= 1
            assert _count_between(p2, t0, t1) >= 2 * _count_between(p1, t0, t1) > 0
    finally:
        await clock.aclose()
