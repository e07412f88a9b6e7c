"""Telemetry state, link loss and regain, and routing of every component to its Vehicle."""

from __future__ import annotations

import asyncio
import time

import pytest

from swarmctl.fleet import Vehicle, VehicleConfig
from tests.fleet.peer import PeerAutopilot, PeerConfig


async def test_link_loss_and_regain_are_reported(link):
    changes = []
    cfg = VehicleConfig(heartbeat_timeout_s=0.3, link_check_interval_s=0.02)
    async with PeerAutopilot(link.local_address, PeerConfig(heartbeat_hz=20)) as peer:
        async with Vehicle(link, 1, config=cfg) as v:
            v.on_link_change = lambda ok: changes.append((ok, time.monotonic()))
            await v.wait_connected(2.0)
            assert v.link_ok and changes == []  # connecting is not a regain
            peer.silent = True
            silent_at = time.monotonic()
            await asyncio.sleep(0.5)
            assert not v.link_ok
            assert [ok for ok, _ in changes] == [False]
            # the timeout runs from the last heartbeat, up to one period (1/20 s) before silence
            assert 0.3 - 1 / 20 <= changes[0][1] - silent_at <= 0.5
            peer.silent = False
            await asyncio.sleep(0.2)
            assert v.link_ok
            assert [ok for ok, _ in changes] == [False, True]


async def test_state_comes_from_the_autopilot_and_listeners_see_the_companion(link):
    scans = []
    cfg = PeerConfig(sysid=5, autopilot=3, companion=True)
    async with PeerAutopilot(link.local_address, cfg) as peer:
        async with Vehicle(link, 5, start_cell=(10, 10), cell_size_m=2.0) as v:
            v.add_listener("OBSTACLE_DISTANCE", scans.append)
            await v.wait_connected(2.0)
            await v.wait_ready(2.0)
            await asyncio.sleep(0.3)  # companion heartbeats (autopilot 8) arrived meanwhile
            assert v.compid == 1 and v.flavour.name == "ardupilot"
            assert v.mode_name == "STABILIZE" and not v.armed
            peer.send_obstacle_distance()
            peer.state.position = [2.1, -3.9, -0.0]
            await asyncio.sleep(0.2)
            assert v.cell == (11, 8)
            assert v.battery_percent == 80.0
            assert v.time_boot_s is not None and v.time_boot_s > 0
            assert not v.in_air
    assert len(scans) == 1 and scans[0].get_srcComponent() == 191


async def test_not_ready_vehicle_times_out_naming_the_system(link):
    from swarmctl.fleet import VehicleTimeoutError

    # one system per peer: a system stays bound to the address it was first heard from
    for sysid, autopilot in ((1, 12), (2, 3)):
        config = PeerConfig(sysid=sysid, autopilot=autopilot, ready=False)
        async with PeerAutopilot(link.local_address, config):
            async with Vehicle(link, sysid) as v:
                await v.wait_connected(2.0)
                t0 = time.monotonic()
                with pytest.raises(VehicleTimeoutError, match=f"system {sysid}: not ready"):
                    await v.wait_ready(0.3)
                assert time.monotonic() - t0 < 0.5
