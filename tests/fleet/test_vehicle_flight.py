"""Connect, arm, take off, fly offboard to cells and land, for both flavours, against the
test peer over real UDP."""

from __future__ import annotations

import math

import pytest

from swarmctl.fleet import ARDUPILOT, PX4, Vehicle, VehicleConfig
from tests.fleet.peer import AP_GUIDED, PX4_OFFBOARD, PeerAutopilot, PeerConfig


@pytest.mark.parametrize("autopilot", [PX4.autopilot, ARDUPILOT.autopilot])
async def test_full_flight_each_flavour(link, autopilot):
    peer_cfg = PeerConfig(sysid=3, autopilot=autopilot)
    async with PeerAutopilot(link.local_address, peer_cfg) as peer:
        async with Vehicle(link, 3, start_cell=(2, 2), cell_size_m=2.0) as v:
            await v.wait_connected(2.0)
            assert v.flavour is (PX4 if autopilot == PX4.autopilot else ARDUPILOT)
            await v.wait_ready(2.0)
            await v.arm()
            assert v.armed
            await v.takeoff(3.0)
            assert await v.wait_altitude(3.0, 0.2, 3.0)  # PX4 too: MIS_TAKEOFF_ALT is set
            assert v.in_air
            v.set_target((2, 2), 3.0)
            await v.start_offboard()
            assert peer.state.custom_mode == (PX4_OFFBOARD if autopilot == 12 else AP_GUIDED)
            v.set_target((3, 4), 3.0, velocity_ff_ned=(1.0, 2.0, 0.0))
            v.feed_watchdog(2.0)
            assert await v.wait_arrived((3, 4), 0.1, 3.0)
            assert v.cell == (3, 4)
            n, e, d = v.position_ned
            assert math.isclose(n, 2.0, abs_tol=0.1) and math.isclose(e, 4.0, abs_tol=0.1)
            sp = peer.state.setpoints[-1][1]
            assert (sp.coordinate_frame, sp.type_mask) == (1, 0x1C0 | 0x400 | 0x800)
            assert (sp.vx, sp.vy) == (1.0, 2.0)
            await v.land()
            assert not v.streaming
            assert await v.wait_landed(3.0)
            assert v.mode_name == "LAND"


async def test_takeoff_follows_flavour_rule(link):
    """PX4 gets NaN params in its current mode; ArduPilot is switched to GUIDED with param7."""
    for sysid, autopilot in ((1, 12), (2, 3)):
        async with PeerAutopilot(
            link.local_address, PeerConfig(sysid=sysid, autopilot=autopilot)
        ) as peer:
            async with Vehicle(link, sysid) as v:
                await v.wait_connected(2.0)
                await v.arm()
                await v.takeoff(4.0)
                takeoff = [c for c in peer.state.commands if c.command == 22][-1]
                if autopilot == 12:
                    assert all(math.isnan(getattr(takeoff, f"param{i}")) for i in range(1, 8))
                    assert not [c for c in peer.state.commands if c.command == 176]
                else:
                    assert takeoff.param7 == 4.0
                    modes = [c for c in peer.state.commands if c.command == 176]
                    assert modes and modes[0].param2 == 4


async def test_px4_offboard_streams_before_mode_switch(link):
    async with PeerAutopilot(link.local_address, PeerConfig(autopilot=12)) as peer:
        cfg = VehicleConfig(setpoint_rate_hz=50)
        async with Vehicle(link, 1, config=cfg) as v:
            await v.wait_ready(2.0)
            await v.start_offboard()  # no target: hold where it is
            index = next(i for i, c in enumerate(peer.state.commands) if c.command == 176)
            assert peer.state.setpoints_before_command[index] >= PX4.setpoints_before_offboard
            assert v.mode_name == "OFFBOARD"
