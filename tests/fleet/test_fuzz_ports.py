"""Bounded fuzzing of the controller's listening UDP port over real sockets (issue 10 item 3):
random and mutated telemetry frames (bit flips, bad CRC, wrong lengths, truncation, MAVLink 1,
unknown ids, extreme and non-finite values, raw garbage) arrive while the controller holds a
link to a mock vehicle. No exception reaches the event loop, no fleet task crashes, nothing is
logged as an error; afterwards the mock vehicle's telemetry is still read and a command is
acknowledged. The fuzzer binds system 7 to its own address first, so its frames also reach a
vehicle's handlers, not only the parser. The frames come from a seeded generator."""

from __future__ import annotations

import asyncio
import logging
import random
import socket

import pytest
from pymavlink.dialects.v10 import ardupilotmega as M1
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import MockConfig, MockFleet
from swarmctl.fleet import Fleet, FleetConfig, Vehicle, VehicleConfig, VehicleSpec
from tests.mavfuzz import mutated

SPEEDUP = 5.0
FUZZED_SYSID = 7
FLOATS = (float("nan"), float("inf"), float("-inf"), 3e38, -3e38, 0.0, -1.0, 1e-45, 65536.0)
#: datagrams sent between two pauses that let the controller's loop read
BURST = 50


def _f(rng: random.Random) -> float:
    return rng.choice(FLOATS) if rng.random() < 0.5 else rng.uniform(-1e6, 1e6)


def _u(rng: random.Random, bits: int) -> int:
    return rng.choice((0, 1, (1 << bits) - 1, rng.randrange(1 << bits)))


def _i8(rng: random.Random) -> int:
    return rng.choice((-128, -1, 0, 100, 101, 127, rng.randrange(-128, 128)))


def _message(rng: random.Random, m: object) -> object:
    """One telemetry message as an autopilot or companion sends it, with extreme values."""
    kind = rng.randrange(12)
    if kind == 0:
        autopilot = rng.choice((3, 12, 8, _u(rng, 8)))
        return m.MAVLink_heartbeat_message(
            _u(rng, 8), autopilot, _u(rng, 8), _u(rng, 32), _u(rng, 8), 3
        )
    if kind == 1:
        return m.MAVLink_local_position_ned_message(_u(rng, 32), *[_f(rng) for _ in range(6)])
    if kind == 2:
        return m.MAVLink_sys_status_message(
            _u(rng, 32), _u(rng, 32), _u(rng, 32), _u(rng, 16), _u(rng, 16),
            rng.randrange(-(1 << 15), 1 << 15), _i8(rng), *[_u(rng, 16) for _ in range(6)],
        )  # fmt: skip
    if kind == 3:
        return m.MAVLink_extended_sys_state_message(_u(rng, 8), _u(rng, 8))
    if kind == 4:
        return m.MAVLink_command_ack_message(_u(rng, 16), _u(rng, 8))
    if kind == 5:
        name = bytes(rng.randrange(256) for _ in range(rng.randrange(17)))
        return m.MAVLink_param_value_message(name, _f(rng), _u(rng, 8), _u(rng, 16), _u(rng, 16))
    if kind == 6:
        text = bytes(rng.randrange(256) for _ in range(rng.randrange(51)))
        return m.MAVLink_statustext_message(_u(rng, 8), text)
    if kind == 7:
        return m.MAVLink_ekf_status_report_message(_u(rng, 16), *[_f(rng) for _ in range(5)])
    if kind == 8:
        return m.MAVLink_attitude_message(_u(rng, 32), *[_f(rng) for _ in range(6)])
    if kind == 9 and m is M:
        return m.MAVLink_obstacle_distance_message(
            _u(rng, 64), _u(rng, 8), [_u(rng, 16) for _ in range(72)], _u(rng, 8),
            _u(rng, 16), _u(rng, 16), _f(rng), _f(rng), _u(rng, 8),
        )  # fmt: skip
    if kind == 10 and m is M:
        return m.MAVLink_landing_target_message(
            _u(rng, 64), _u(rng, 8), _u(rng, 8), *[_f(rng) for _ in range(5)]
        )
    if m is M:
        return m.MAVLink_battery_status_message(
            _u(rng, 8), _u(rng, 8), _u(rng, 8), rng.randrange(-(1 << 15), 1 << 15),
            [_u(rng, 16) for _ in range(10)], rng.randrange(-(1 << 15), 1 << 15),
            rng.randrange(-(1 << 31), 1 << 31), rng.randrange(-(1 << 31), 1 << 31), _i8(rng),
        )  # fmt: skip
    return m.MAVLink_heartbeat_message(2, 12, _u(rng, 8), _u(rng, 32), 4, 3)


def frames(seed: int, count: int) -> list[bytes]:
    """``count`` datagrams: valid frames from systems 7, 1 (bound to the mock) or any, with
    extreme values, and their mutations."""
    rng = random.Random(seed)
    out = []
    for _ in range(count):
        sysid = rng.choice((FUZZED_SYSID, FUZZED_SYSID, 1, rng.randrange(256)))
        compid = rng.choice((1, 1, 191, rng.randrange(256)))
        mutation = rng.randrange(9)
        dialect = M1 if mutation == 5 else M
        mav = dialect.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        buf = bytearray(_message(rng, dialect).pack(mav))
        if mutation == 8:  # several frames in one datagram, the last one cut
            more = _message(rng, M).pack(M.MAVLink(None, sysid, compid))
            buf += more + more[: rng.randrange(len(more))]
        else:  # 5 = MAVLink 1 (the dialect above), 0 = whole
            buf = mutated(rng, buf, mutation)
        out.append(bytes(buf))
    return out


async def _blast(port: int, datagrams: list[bytes]) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.setblocking(False)
        hello = M.MAVLink(None, FUZZED_SYSID, 1)
        s.sendto(M.MAVLink_heartbeat_message(2, 12, 1, 0, 3, 3).pack(hello), ("127.0.0.1", port))
        await asyncio.sleep(0.05)
        for i, data in enumerate(datagrams):
            try:
                s.sendto(data, ("127.0.0.1", port))
            except BlockingIOError:
                pass  # the socket buffer is full: UDP drops, as on a real network
            if i % BURST == BURST - 1:
                await asyncio.sleep(0.002)
    await asyncio.sleep(0.3)


async def _fuzz(count: int, seed: int, caplog: pytest.LogCaptureFixture) -> None:
    loop = asyncio.get_running_loop()
    errors: list[dict] = []
    previous = loop.get_exception_handler()
    loop.set_exception_handler(lambda _loop, context: errors.append(context))
    mock_cfg = MockConfig(count=1, autopilot="px4", speedup=SPEEDUP, base_port=0)
    config = FleetConfig(
        discover_timeout_s=5.0, vehicle=VehicleConfig(setpoint_rate_hz=20.0 * SPEEDUP)
    )
    try:
        with caplog.at_level(logging.ERROR):
            async with MockFleet(mock_cfg) as mock:
                spec = VehicleSpec("u0", (0, 0), connect=mock.endpoints[0])
                async with Fleet([spec], 2.0, config=config) as fleet:
                    v = fleet.vehicles["u0"]
                    (link,) = fleet.links.values()
                    await v.wait_ready(10.0)
                    async with Vehicle(link, FUZZED_SYSID, name="fuzzed") as fuzzed:
                        await _blast(link.local_address[1], frames(seed, count))
                        assert link.stats.bad_packets > count // 10
                        assert link.stats.source_conflicts > 0  # frames claiming system 1
                        assert fuzzed.flavour is not None  # its frames reached the handlers
                    fleet.check()  # no fleet task crashed
                    before = v.time_boot_s
                    for _ in range(300):  # bounded: 3 s
                        if (
                            v.time_boot_s is not None
                            and before is not None
                            and v.time_boot_s > before
                        ):
                            break
                        await asyncio.sleep(0.01)
                    assert v.time_boot_s > before, "no telemetry after the fuzz"
                    assert v.link_ok and v.flavour.name == "px4"
                    await v.arm()  # acknowledged, and the heartbeat shows it
                    await v.disarm()
    finally:
        loop.set_exception_handler(previous)
    assert errors == []
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR] == []


async def test_5000_fuzzed_frames_at_the_controller_then_the_link_still_works(caplog):
    await _fuzz(5_000, seed=0, caplog=caplog)


@pytest.mark.slow
async def test_100000_fuzzed_frames_at_the_controller_then_the_link_still_works(caplog):
    await _fuzz(100_000, seed=1, caplog=caplog)
