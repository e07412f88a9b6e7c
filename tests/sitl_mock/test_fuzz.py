"""Bounded fuzzing of a mock vehicle over real UDP: random and mutated MAVLink frames (bit flips,
bad CRC, wrong lengths, truncation, MAVLink 1, unknown ids, extreme and non-finite values and
integers beyond every C type in COMMAND_LONG/INT, SET_MESSAGE_INTERVAL,
SET_POSITION_TARGET_LOCAL_NED and PARAM_SET, raw garbage), after which the mock is still
running and a normal pymavlink client still flies it.

Every handler validates its inputs: no exception may reach the event loop, stop the tick or
even be caught as a malformed field (the mock's log has no ``bad_message``/``bad_command``).
The frames come from a seeded generator, so a failure can be replayed. Each run is bounded in
count (the frames) and in wall time (``asyncio.timeout``).
"""

from __future__ import annotations

import asyncio
import json
import random
import socket
from pathlib import Path

import pytest
from pymavlink.dialects.v10 import ardupilotmega as M1
from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import MockFleet
from tests.mavfuzz import mutated
from tests.sitl_mock.clients import Pymav, fleet, mavutil, until

EXTREMES = (
    float("nan"),
    float("inf"),
    float("-inf"),
    3e38,
    -3e38,
    0.0,
    -0.0,
    -1.0,
    1e-45,  # a float32 subnormal
    65536.0,
    2.0**31,
    -(2.0**31) - 1,
    4.3e9,
    2.0**53,
    1e19,  # beyond int64
    -1e19,
)
#: message ids asked for in SET_MESSAGE_INTERVAL / REQUEST_MESSAGE: real, unknown and huge
MSG_IDS = (0, 30, 32, 33, 147, 242, 65535, 65536, 2**24, 4.3e9, 1e19)
COMMANDS = (511, 510, 512, 400, 22, 176, 21, 20, 300, 178, 224, 520, 31000, 246)
PARAMS = (
    b"MIS_TAKEOFF_ALT",
    b"WPNAV_SPEED",
    b"MAV_SYS_ID",
    b"MPC_XY_VEL_MAX",
    b"\xff\xfe",
    b"X" * 16,
)
#: datagrams sent between two pauses that let the mock's loop run
BURST = 50


def _value(rng: random.Random) -> float:
    return rng.choice(EXTREMES) if rng.random() < 0.5 else rng.uniform(-1e6, 1e6)


def _message(rng: random.Random) -> M.MAVLink_message:
    v = lambda: _value(rng)  # noqa: E731
    kind = rng.randrange(10)
    if kind == 8:  # SET_MESSAGE_INTERVAL / GET_MESSAGE_INTERVAL / REQUEST_MESSAGE
        command = rng.choice((511, 511, 510, 512))
        msg_id = rng.choice(MSG_IDS) if rng.random() < 0.7 else v()
        return M.MAVLink_command_long_message(1, 1, command, 0, msg_id, *[v() for _ in range(6)])
    if kind == 9:  # PARAM_SET of a real parameter with an extreme value and any type
        name = rng.choice(PARAMS[:4])
        return M.MAVLink_param_set_message(1, 1, name, v(), rng.choice((1, 2, 5, 6, 9, 10, 255)))
    if kind == 0:
        return M.MAVLink_command_long_message(
            1, 1, rng.choice(COMMANDS), 0, *[v() for _ in range(7)]
        )
    if kind == 1:
        ends = (-(2**31), 2**31 - 1, 0)  # int32 x, y at their limits, or anywhere
        big = (rng.choice((*ends, rng.randrange(-(2**31), 2**31))) for _ in range(2))
        return M.MAVLink_command_int_message(
            1, 1, 0, rng.choice(COMMANDS), 0, 0, v(), v(), v(), v(), *big, v()
        )
    if kind == 2:
        frame = rng.choice((0, 1, 7, 8, 9, 12, 99))
        return M.MAVLink_set_position_target_local_ned_message(
            0, 1, 1, frame, rng.randrange(65536), *[v() for _ in range(11)]
        )
    if kind == 3:
        return M.MAVLink_param_set_message(1, 1, rng.choice(PARAMS), v(), rng.randrange(256))
    if kind == 4:
        return M.MAVLink_mission_item_message(
            1, 1, rng.randrange(65536), rng.randrange(256), rng.choice((16, 21, 22, 178, 20, 9999)),
            0, 1, *[v() for _ in range(7)], 0,
        )  # fmt: skip
    if kind == 5:
        return M.MAVLink_mission_count_message(1, 1, rng.randrange(65536), rng.randrange(256))
    if kind == 6:
        return M.MAVLink_request_data_stream_message(
            1, 1, rng.randrange(256), rng.randrange(65536), rng.randrange(256)
        )
    return M.MAVLink_set_mode_message(1, rng.randrange(256), rng.randrange(2**32))


def frames(seed: int, count: int) -> list[bytes]:
    """``count`` datagrams: valid frames with extreme values, and their mutations."""
    rng = random.Random(seed)
    v2 = M.MAVLink(None, srcSystem=255, srcComponent=190)
    v1 = M1.MAVLink(None, srcSystem=255, srcComponent=190)
    out = []
    for _ in range(count):
        buf = bytearray(_message(rng).pack(v2))
        mutation = rng.randrange(8)
        if mutation == 5:  # MAVLink 1 (the same kinds of message, where MAVLink 1 has them)
            cmd = M1.MAVLink_command_long_message(
                1, 1, rng.choice(COMMANDS), 0, *[_value(rng) for _ in range(7)]
            )
            if rng.random() < 0.5:
                cmd = M1.MAVLink_param_set_message(1, 1, rng.choice(PARAMS), _value(rng), 9)
            buf = bytearray(cmd.pack(v1))
        else:
            buf = mutated(rng, buf, mutation)
        out.append(bytes(buf))
    return out


async def _blast(mock: MockFleet, datagrams: list[bytes]) -> None:
    """Send the datagrams from the first endpoint's port (where vehicle 1 talks to), a burst at
    a time, each burst only once the mock has received the one before (so none is lost in a
    full socket buffer: every frame counted is one the mock read)."""
    port = int(mock.endpoints[0].rsplit(":", 1)[1])
    start = mock.datagrams_in
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", port))
        s.settimeout(5.0)
        _, vehicle = await asyncio.to_thread(s.recvfrom, 4096)  # its first telemetry
        for i, data in enumerate(datagrams):
            s.sendto(data, vehicle)
            if i % BURST == BURST - 1:
                read = lambda n=i + 1: mock.datagrams_in - start >= n  # noqa: E731
                await until(read, 5, "the burst read", poll_s=0.001)
        await until(lambda: mock.datagrams_in - start >= len(datagrams), 5, "every datagram read")
        # Recovery starts here, while the vehicle's address is known: the fuzz may validly have
        # stopped HEARTBEAT (ArduPilot lets SET_MESSAGE_INTERVAL change it) and every other
        # stream, and a client can only talk to a vehicle it hears. Ask for 1 Hz again.
        await asyncio.sleep(0.3)
        mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
        ask = M.MAVLink_command_long_message(
            1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, M.MAVLINK_MSG_ID_HEARTBEAT, 1e6, 0, 0, 0, 0, 0
        )
        s.sendto(ask.pack(mav), vehicle)
    await asyncio.sleep(0.3)


async def _recover_and_fly(mock: MockFleet, autopilot: str) -> None:
    """What an operator does after garbage on the link: put the parameters back, land if it
    is flying, choose the mode to take off in, then a whole normal flight: heartbeat, arm, take
    off, land, disarmed (each command answered ACCEPTED)."""
    v = mock.vehicles[0]
    gcs = Pymav(mock.endpoints[0])
    try:
        await gcs.heartbeat()
        for name, value in v.flavour.params.items():
            value = v.sysid if name in ("MAV_SYS_ID", "MAV_SYSID") else value
            gcs.conn.mav.param_set_send(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
        speed = v.flavour.roles["speed_xy"][0]
        await until(lambda: v.params[speed] == v.flavour.params[speed], 3, "parameters restored")
        if v.armed:
            assert await gcs.command(M.MAV_CMD_NAV_LAND) == M.MAV_RESULT_ACCEPTED
            await until(lambda: not v.armed, 30, "landed after the fuzz")
        if autopilot == "ardupilot":
            await until(v.ekf_position_ok, 5, "EKF aligned")
            gcs.conn.set_mode("GUIDED")
            await gcs.recv("HEARTBEAT", 3, lambda m: mavutil.mode_string_v10(m) == "GUIDED")
        else:  # the fuzz may have left it in any mode (RTL would climb once armed): LOITER
            hold = (M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3)
            assert await gcs.command(M.MAV_CMD_DO_SET_MODE, *hold) == M.MAV_RESULT_ACCEPTED
        assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        alt = float("nan") if autopilot == "px4" else 2.5
        assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *[0.0] * 6, alt) == M.MAV_RESULT_ACCEPTED
        await until(lambda: v.position_ned[2] < -2.2, 10, "climb")
        assert await gcs.command(M.MAV_CMD_NAV_LAND) == M.MAV_RESULT_ACCEPTED
        await until(lambda: not v.armed, 20, "landed and disarmed")
        assert not v.crashed
    finally:
        gcs.close()


async def _fuzz(autopilot: str, count: int, seed: int, wall_limit_s: float, log: Path) -> None:
    loop = asyncio.get_running_loop()
    errors: list[dict] = []
    previous = loop.get_exception_handler()
    loop.set_exception_handler(lambda _loop, context: errors.append(context))
    try:
        async with asyncio.timeout(wall_limit_s):
            async with fleet(autopilot, speedup=20.0, ekf_align_s=0.5, log_path=log) as mock:
                await _blast(mock, frames(seed, count))
                assert mock.running, "the tick stopped"
                assert mock.handled > count // 10  # most valid frames were acted on
                await _recover_and_fly(mock, autopilot)
    finally:
        loop.set_exception_handler(previous)
    assert errors == []
    events = [json.loads(line)["event"] for line in log.read_text().splitlines()]
    assert "bad_message" not in events and "bad_command" not in events
    assert "crash" not in events


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_5000_fuzzed_frames_then_a_normal_flight(autopilot: str, tmp_path: Path) -> None:
    await _fuzz(autopilot, 5_000, seed=0, wall_limit_s=60.0, log=tmp_path / "mock.jsonl")


@pytest.mark.slow
@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_100000_fuzzed_frames_then_a_normal_flight(autopilot: str, tmp_path: Path) -> None:
    await _fuzz(autopilot, 100_000, seed=1, wall_limit_s=280.0, log=tmp_path / "mock.jsonl")
