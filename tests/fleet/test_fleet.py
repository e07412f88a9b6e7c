"""Fleet discovery: binding by sysid, order of sysid, per-vehicle links, and the user errors."""

from __future__ import annotations

import asyncio
import contextlib
import socket

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.ports import free_udp_port
from swarmctl.errors import UserError
from swarmctl.fleet import Fleet, FleetConfig, VehicleSpec
from tests.fleet.peer import PeerAutopilot, PeerConfig

FAST = FleetConfig(discover_timeout_s=1.0, settle_s=0.3)


@contextlib.asynccontextmanager
async def _peers(port: int, configs: list[PeerConfig]):
    async with contextlib.AsyncExitStack() as stack:
        peers = [
            await stack.enter_async_context(PeerAutopilot(("127.0.0.1", port), c)) for c in configs
        ]
        yield peers


async def test_shared_network_assigns_by_sysid_order_and_binds_explicit_sysids():
    port = free_udp_port()
    specs = [
        VehicleSpec("a", (0, 0)),
        VehicleSpec("b", (0, 1), sysid=2),
        VehicleSpec("c", (0, 2)),
    ]
    configs = [PeerConfig(sysid=s, autopilot=a) for s, a in ((7, 12), (2, 3), (4, 12))]
    async with _peers(port, configs):
        async with Fleet(specs, 2.0, network=f"udpin:127.0.0.1:{port}", config=FAST) as fleet:
            got = {name: (v.sysid, v.flavour.name) for name, v in fleet.vehicles.items()}
            assert list(fleet.vehicles) == ["a", "b", "c"]
            assert got == {"a": (4, "px4"), "b": (2, "ardupilot"), "c": (7, "px4")}
            assert all(v.link_ok for v in fleet.vehicles.values())
            assert len(fleet.links) == 1


async def test_per_vehicle_endpoints_each_with_sysid_one():
    """SITL instances all boot as system 1, one endpoint each."""
    ports = [free_udp_port() for _ in range(2)]
    specs = [
        VehicleSpec(f"u{i}", (0, i), connect=f"udpin:127.0.0.1:{p}") for i, p in enumerate(ports)
    ]
    async with _peers(ports[0], [PeerConfig(sysid=1)]), _peers(ports[1], [PeerConfig(sysid=1)]):
        async with Fleet(specs, 1.0, config=FAST) as fleet:
            links = {v.link for v in fleet.vehicles.values()}
            assert len(links) == 2 and [v.sysid for v in fleet.vehicles.values()] == [1, 1]
            v = fleet.vehicles["u1"]
            await v.wait_ready(1.0)
            await v.arm()
            assert v.armed and not fleet.vehicles["u0"].armed


async def test_no_heartbeat_names_the_endpoint():
    port = free_udp_port()
    text = f"udpin:127.0.0.1:{port}"
    with pytest.raises(UserError, match=f"no MAVLink heartbeat on {text} within 1 s"):
        async with Fleet([VehicleSpec("a", (0, 0))], 1.0, network=text, config=FAST):
            pass


async def test_only_a_gcs_on_the_endpoint_is_reported():
    port = free_udp_port()
    text = f"udpin:127.0.0.1:{port}"

    async def gcs():
        mav = mavlink.MAVLink(None, 42, 190)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for _ in range(20):
                s.sendto(mav.heartbeat_encode(6, 8, 0, 0, 4).pack(mav), ("127.0.0.1", port))
                await asyncio.sleep(0.05)

    task = asyncio.create_task(gcs())
    try:
        with pytest.raises(UserError, match="system 42 component 190 .*no autopilot"):
            async with Fleet([VehicleSpec("a", (0, 0))], 1.0, network=text, config=FAST):
                pass
    finally:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)


async def test_fleet_size_mismatch_names_expected_and_found_sysids():
    port = free_udp_port()
    text = f"udpin:127.0.0.1:{port}"
    specs = [VehicleSpec("a", (0, 0)), VehicleSpec("b", (0, 1), sysid=9), VehicleSpec("c", (1, 1))]
    async with _peers(port, [PeerConfig(sysid=1), PeerConfig(sysid=3)]):
        with pytest.raises(UserError) as info:
            async with Fleet(specs, 1.0, network=text, config=FAST):
                pass
    msg = str(info.value)
    assert "expects 3 vehicle(s) (sysids any, 9, any)" in msg and "(sysids 1, 3)" in msg


async def test_extra_vehicle_on_the_network_is_a_mismatch():
    port = free_udp_port()
    text = f"udpin:127.0.0.1:{port}"
    async with _peers(port, [PeerConfig(sysid=1), PeerConfig(sysid=2)]):
        with pytest.raises(UserError, match="expects 1 vehicle.*found 2"):
            async with Fleet([VehicleSpec("a", (0, 0))], 1.0, network=text, config=FAST):
                pass


async def test_unsupported_autopilot_is_named():
    port = free_udp_port()
    text = f"udpin:127.0.0.1:{port}"
    async with _peers(port, [PeerConfig(sysid=1, autopilot=0)]):
        with pytest.raises(UserError, match="system 1 has autopilot type 0"):
            async with Fleet([VehicleSpec("a", (0, 0))], 1.0, network=text, config=FAST):
                pass


def test_entry_without_any_endpoint_is_a_user_error():
    fleet = Fleet([VehicleSpec("scout", (0, 0))], 1.0)
    with pytest.raises(UserError, match="fleet entry 'scout': no connect"):
        asyncio.run(fleet.open())
