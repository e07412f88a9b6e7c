"""The fleet layer flies sitl_mock vehicles: connect, arm, take off, offboard, move, land,
for both flavours, on per-vehicle ports and on one shared network."""

from __future__ import annotations

import asyncio
import contextlib

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock import MockConfig, MockFleet
from sitl_mock.ports import free_udp_port
from swarmctl.fleet import Fleet, FleetConfig, Vehicle, VehicleConfig, VehicleSpec

SPEEDUP = 5.0
CELL_M = 2.0  # the mock's cell size in open space
ALT_M = 2.0


@contextlib.asynccontextmanager
async def _fed(vehicles: list[Vehicle], every_s: float = 0.05, deadline_s: float = 0.3):
    """Feed the watchdogs like a live mission loop while the body runs."""

    async def feed() -> None:
        while True:
            for v in vehicles:
                v.feed_watchdog(deadline_s)
            await asyncio.sleep(every_s)

    task = asyncio.create_task(feed())
    try:
        yield
    finally:
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)


def _stream_keeping() -> FleetConfig:
    """Stream checks at the mock's speedup: stale after 3 vehicle seconds, checked every 0.5."""
    return FleetConfig(
        discover_timeout_s=5.0,
        vehicle=VehicleConfig(
            setpoint_rate_hz=20.0 * SPEEDUP,
            link_timeout_s=3.0 / SPEEDUP,
            stream_stale_s=3.0 / SPEEDUP,
            stream_check_s=0.5 / SPEEDUP,
            time_scale=SPEEDUP,
        ),
    )


async def _sortie(v: Vehicle, start: tuple[int, int]) -> None:
    await v.wait_ready(10.0)
    await v.arm()
    await v.takeoff(ALT_M)
    assert await v.wait_altitude(ALT_M, 0.5, 10.0), f"{v.name} altitude {v.altitude_m}"
    v.set_target(start, ALT_M)
    await v.start_offboard()
    assert v.mode_name == v.flavour.offboard_mode
    target = (start[0] + 1, start[1])
    v.set_target(target, ALT_M, velocity_ff_ned=(1.0, 0.0, 0.0))
    assert await v.wait_arrived(target, 0.3, 10.0), f"{v.name} at {v.position_ned}"
    assert v.cell == target
    await v.land()
    assert await v.wait_landed(15.0)


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
@pytest.mark.parametrize("shared", [False, True], ids=["per-vehicle", "network"])
async def test_fleet_flies_the_mock(autopilot, shared):
    network = f"udp:127.0.0.1:{free_udp_port()}" if shared else None
    mock_cfg = MockConfig(
        count=2, autopilot=autopilot, speedup=SPEEDUP, base_port=0, network=network
    )
    async with MockFleet(mock_cfg) as mock:
        starts = [(0, 0), (0, 1)]
        specs = [
            VehicleSpec(f"u{i}", s, connect=None if shared else mock.endpoints[i])
            for i, s in enumerate(starts)
        ]
        config = FleetConfig(
            discover_timeout_s=5.0,
            vehicle=VehicleConfig(setpoint_rate_hz=20.0 * SPEEDUP),
        )
        net = mock.endpoints[0] if shared else None
        async with Fleet(specs, CELL_M, network=net, config=config) as fleet:
            vehicles = list(fleet.vehicles.values())
            assert [v.sysid for v in vehicles] == [1, 2]
            assert {v.flavour.name for v in vehicles} == {autopilot}
            async with _fed(vehicles):
                await asyncio.gather(
                    *(_sortie(v, s) for v, s in zip(vehicles, starts, strict=True))
                )
            assert all(v.link_ok for v in vehicles)
            assert len(fleet.links) == (1 if shared else 2)


async def test_watchdog_lets_the_mock_failsafe_act():
    """Stop feeding in offboard: the stream stops and the autopilot leaves offboard by itself."""
    tripped = []
    async with MockFleet(
        MockConfig(count=1, autopilot="px4", speedup=SPEEDUP, base_port=0)
    ) as mock:
        specs = [VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])]
        config = FleetConfig(
            discover_timeout_s=5.0, vehicle=VehicleConfig(setpoint_rate_hz=20.0 * SPEEDUP)
        )
        async with Fleet(specs, CELL_M, config=config) as fleet:
            v = fleet.vehicles["u0"]
            v.on_watchdog = lambda: tripped.append(v.mode_name)
            async with _fed([v]):
                await v.wait_ready(10.0)
                await v.arm()
                await v.takeoff(ALT_M)
                assert await v.wait_altitude(ALT_M, 0.5, 10.0)
                v.set_target((0, 0), ALT_M)
                await v.start_offboard()
            # no more feeding: once the last deadline (start_offboard feeds offboard_feed_s) has
            # passed the stream stops, then PX4's offboard-loss failsafe changes mode by itself
            await asyncio.sleep(v.config.offboard_feed_s + 0.2)
            assert tripped == ["OFFBOARD"] and not v.streaming
            for _ in range(100):
                if v.mode_name != "OFFBOARD":
                    break
                await asyncio.sleep(0.05)
            assert v.mode_name != "OFFBOARD", "mock stayed in OFFBOARD without setpoints"
            assert v.armed


async def test_signed_fleet_flies_a_signing_mock_and_unsigned_commands_are_refused():
    from swarmctl.fleet import CommandError, SigningConfig

    key = bytes(range(32))
    mock_cfg = MockConfig(
        count=1, autopilot="ardupilot", speedup=SPEEDUP, base_port=0, signing_key=key
    )
    config = FleetConfig(discover_timeout_s=5.0, vehicle=VehicleConfig(command_retries=1))
    async with MockFleet(mock_cfg) as mock:
        specs = [VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])]
        async with Fleet(
            specs, CELL_M, signing=SigningConfig(key, require=True), config=config
        ) as fleet:
            v = fleet.vehicles["u0"]
            await v.wait_ready(10.0)
            await v.arm()
            assert v.armed
            assert all(link.stats.refused_signatures == 0 for link in fleet.links.values())
            await v.disarm()
        async with Fleet(specs, CELL_M, config=config) as unsigned:
            v = unsigned.vehicles["u0"]  # it hears the signed vehicle, which ignores us
            with pytest.raises(CommandError, match="arm: no COMMAND_ACK"):
                await v.arm()


async def test_the_controller_asks_again_after_an_autopilot_reboot():
    """An ArduPilot reboot resets every stream rate to 0 (the mock models it, as
    GCS_MAVLINK::handle_preflight_reboot and the MAVn_* defaults do): the vehicle sees its
    position stop, asks again, and the position comes back."""
    async with MockFleet(
        MockConfig(count=1, autopilot="ardupilot", speedup=SPEEDUP, base_port=0, ekf_align_s=0)
    ) as mock:
        specs = [VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])]
        async with Fleet(specs, CELL_M, config=_stream_keeping()) as fleet:
            v = fleet.vehicles["u0"]
            await v.wait_ready(10.0)
            asks = {s.request.name: s.asks for s in v.streams.status.values()}
            assert all(n == 1 for n in asks.values()), asks
            await v.command(246, 1)  # MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: reboot the autopilot
            booted = v.time_boot_s

            def back() -> bool:
                status = v.streams.status.values()
                return (
                    v.time_boot_s is not None
                    and v.time_boot_s < booted
                    and all(s.asks >= 2 for s in status)
                    and not v.streams.missing()
                )

            for _ in range(200):  # bounded: 10 s
                if back():
                    break
                await asyncio.sleep(0.05)
            assert back(), {s.request.name: (s.asks, s.result) for s in v.streams.status.values()}


async def test_the_controller_stops_the_streams_nobody_reads():
    """PX4 streams ATTITUDE (50 Hz on the mock's GCS link) and VFR_HUD unasked; the controller
    reads neither, so once STOP_UNREAD_AFTER frames have come it asks the autopilot to stop
    them, and they stop, while what it reads keeps coming."""
    async with MockFleet(
        MockConfig(count=1, autopilot="px4", speedup=SPEEDUP, base_port=0)
    ) as mock:
        specs = [VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])]
        config = FleetConfig(
            discover_timeout_s=5.0,
            vehicle=VehicleConfig(stream_check_s=0.5 / SPEEDUP, time_scale=SPEEDUP),
        )
        async with Fleet(specs, CELL_M, config=config) as fleet:
            v = fleet.vehicles["u0"]
            await v.wait_ready(10.0)
            stop = {mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_VFR_HUD}

            def stopped() -> bool:
                done = v.streams.stopped
                return all(m in done and done[m].result == "ACCEPTED" for m in stop)

            for _ in range(200):  # bounded: 10 s
                if stopped():
                    break
                await asyncio.sleep(0.05)
            assert stopped(), {m: s.result for m, s in v.streams.stopped.items()}
            assert not v.streams.status.keys() & v.streams.stopped.keys()
            await asyncio.sleep(0.1)  # frames already on their way
            before = v.link.unread(v.sysid, v.compid)
            booted, positions = v.time_boot_s, []
            v.add_listener("LOCAL_POSITION_NED", positions.append)
            for _ in range(200):  # bounded: 10 s wall, 2 s of the vehicle's time
                if v.time_boot_s - booted >= 2.0:
                    break
                await asyncio.sleep(0.05)
            after = v.link.unread(v.sysid, v.compid)
            assert v.time_boot_s - booted >= 2.0
            assert all(after[m] == before[m] for m in stop), (before, after)
            assert len(positions) >= 10  # 10 Hz asked, 2 s of vehicle time


async def test_a_stream_faster_than_asked_is_asked_again():
    """A SET_MESSAGE_INTERVAL lost on the way while an ack seemed to answer it (COMMAND_ACK
    names only the command) leaves the stream at the autopilot's default: the controller sees
    EXTENDED_SYS_STATE come at PX4's 5 Hz where it asked 2 Hz, and asks again."""
    ess = mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
    async with MockFleet(
        MockConfig(count=1, autopilot="px4", speedup=SPEEDUP, base_port=0)
    ) as mock:
        specs = [VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])]
        async with Fleet(specs, CELL_M, config=_stream_keeping()) as fleet:
            v = fleet.vehicles["u0"]
            await v.wait_ready(10.0)
            status = v.streams.status[ess]
            assert status.result == "ACCEPTED" and status.asks == 1
            (autopilot,) = mock.vehicles
            table = autopilot.streams[autopilot.reply_channel]
            table.set_hz(ess, 5.0, mock.clock())  # the request undone: PX4's onboard default

            def asked_again() -> bool:
                return status.asks == 2 and table.interval_s.get(ess) == pytest.approx(0.5)

            for _ in range(400):  # bounded: 20 s wall, 100 s of the vehicle's time
                if asked_again():
                    break
                await asyncio.sleep(0.05)
            assert asked_again(), (status.asks, status.too_fast_asks, table.interval_s.get(ess))
            assert status.too_fast_asks == 1
            others = [s.asks for m, s in v.streams.status.items() if m != ess]
            assert others == [1] * len(others)  # streams at their rate are not asked again
