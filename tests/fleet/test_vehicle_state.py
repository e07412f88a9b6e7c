"""Telemetry state, link loss and regain, and routing of every component to its Vehicle."""

from __future__ import annotations

import asyncio
import contextlib
import socket
import threading
import time

import pytest

from swarmctl.fleet import Vehicle, VehicleConfig
from tests.fleet.peer import PeerAutopilot, PeerConfig
from tests.fleet.waits import until


async def test_link_loss_and_regain_are_reported(link):
    changes = []
    cfg = VehicleConfig(link_timeout_s=0.3, link_check_interval_s=0.02)
    async with PeerAutopilot(link.local_address, PeerConfig(heartbeat_hz=20)) as peer:
        async with Vehicle(link, 1, config=cfg) as v:
            v.on_link_change = lambda ok: changes.append((ok, time.monotonic()))
            await v.wait_connected(2.0)
            assert v.link_ok and changes == []  # connecting is not a regain
            peer.silent = True
            silent_at = time.monotonic()
            assert await until(lambda: not v.link_ok, 10.0)
            assert [ok for ok, _ in changes] == [False]
            # never before the timeout, counted from the last message (up to one telemetry
            # period, 1/20 s, before the silence); a loaded machine may only make it later
            assert changes[0][1] - silent_at >= 0.3 - 1 / 20
            peer.silent = False
            assert await until(lambda: v.link_ok, 10.0)
            assert [ok for ok, _ in changes] == [False, True]


@contextlib.asynccontextmanager
async def _watched(link):
    """A peer beating at 20 Hz and its connected vehicle (link timeout 1 s), with the link
    changes it reports."""
    changes: list[bool] = []
    cfg = VehicleConfig(link_timeout_s=1.0, link_check_interval_s=0.02)
    async with PeerAutopilot(link.local_address, PeerConfig(heartbeat_hz=20)) as peer:
        async with Vehicle(link, 1, config=cfg) as v:
            v.on_link_change = changes.append
            await v.wait_connected(2.0)
            yield peer, v, changes


async def test_telemetry_without_heartbeats_keeps_the_link(link):
    """PX4 SIH on a loaded machine paused its heartbeats past the threshold while its
    telemetry went on: the link is what is heard, not only the heartbeat."""
    async with _watched(link) as (peer, v, changes):
        peer.heartbeats_silent = True
        heard = v.last_heard_s
        await asyncio.sleep(2.5)  # 2.5 link timeouts without a heartbeat
        assert v.last_heard_s > heard  # telemetry was heard meanwhile
        assert v.link_ok and changes == []
        peer.silent = True  # and silence of everything still loses it
        assert await until(lambda: not v.link_ok, 10.0)
        assert changes == [False]


async def test_a_stall_of_the_controller_loop_loses_no_link(link):
    """The controller's own loop blocked for 1.5 link timeouts while the autopilot
    kept sending (from a thread, on the autopilot's socket): its datagrams wait in the
    socket, the first read after the stall is a message nobody decodes, and the link check
    must not call the link lost while they wait unread."""
    async with _watched(link) as (peer, v, changes):
        # a duplicate of the autopilot's socket: the same address, usable from a thread
        own = peer.transport.get_extra_info("socket")
        sock = socket.fromfd(own.fileno(), own.family, own.type)
        skimmed = peer.mav.attitude_encode(0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).pack(peer.mav)
        heartbeat = peer.mav.heartbeat_encode(2, 12, 1, 0, 4).pack(peer.mav)
        stop = threading.Event()

        def keep_sending() -> None:
            for _ in range(200):  # bounded: 10 s at most
                for frame in (skimmed, skimmed, heartbeat):
                    sock.sendto(frame, link.local_address)
                if stop.wait(0.05):
                    return

        peer.silent = True  # from now on only the thread sends: its frames come first
        await asyncio.sleep(0.05)  # what the peer sent before is read
        sender = threading.Thread(target=keep_sending)
        sender.start()
        try:
            time.sleep(1.5)  # the stall: nothing in this loop runs (bound: 2 timeouts)
            await asyncio.sleep(0.3)
        finally:
            stop.set()
            sender.join()
            sock.close()
        assert changes == [] and v.link_ok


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


async def test_the_battery_minimum_is_kept_while_armed_and_not_after_a_refill(link):
    """PX4's simulated battery is full again once disarmed; a battery armed on the ground after
    the touchdown still drains, and that reading counts."""
    async with PeerAutopilot(link.local_address, PeerConfig(heartbeat_hz=20)) as peer:
        async with Vehicle(link, 1) as v:
            await v.wait_connected(2.0)
            peer.state.battery_percent = 60  # disarmed: not what a flight used
            assert await until(lambda: v.battery_percent == 60, 5.0)
            assert v.battery_min_percent is None
            peer.state.armed, peer.state.battery_percent = True, 90
            peer.state.position = [0.0, 0.0, -2.0]
            assert await until(lambda: v.in_air and v.battery_percent == 90, 5.0)
            peer.state.battery_percent = 70
            assert await until(lambda: v.battery_min_percent == 70, 5.0)
            peer.state.position = [0.0, 0.0, 0.0]  # down, still armed, still draining
            assert await until(lambda: not v.in_air and v.armed, 5.0)
            peer.state.battery_percent = 69
            assert await until(lambda: v.battery_min_percent == 69, 5.0)
            peer.state.armed = False
            assert await until(lambda: not v.armed, 5.0)
            peer.state.battery_percent = 100  # the refill
            assert await until(lambda: v.battery_percent == 100, 5.0)
            assert v.battery_min_percent == 69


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
                assert time.monotonic() - t0 < 5.0  # it gives up rather than hang
