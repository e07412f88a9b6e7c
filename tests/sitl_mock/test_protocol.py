"""Protocol details: targeting, params, intervals, unknown commands, ping, mission retries,
the shared network, and simulated time."""

from __future__ import annotations

import asyncio
import struct
import time

from pymavlink.dialects.v20 import ardupilotmega as M

from tests.sitl_mock.clients import Pymav, fleet


async def test_params_echo_and_px4_sends_integers_bytewise() -> None:
    async with fleet("px4", count=2, speedup=5.0) as mock:
        gcs = Pymav(mock.endpoints[1])
        try:
            await gcs.heartbeat()
            gcs.conn.mav.param_request_list_send(2, 1)
            values = {}
            while (m := await gcs.recv("PARAM_VALUE", 2)) is not None:
                values[m.param_id] = m
                if len(values) == m.param_count:
                    break
            required = {"MIS_TAKEOFF_ALT", "MPC_XY_VEL_MAX", "COM_OF_LOSS_T", "MAV_SYS_ID"}
            assert required <= set(values)
            sysid = values["MAV_SYS_ID"]
            assert sysid.param_type == M.MAV_PARAM_TYPE_INT32
            assert struct.unpack("<i", struct.pack("<f", sysid.param_value))[0] == 2
            gcs.conn.mav.param_set_send(2, 1, b"MPC_XY_VEL_MAX", 1.5, M.MAV_PARAM_TYPE_REAL32)
            echo = await gcs.recv("PARAM_VALUE", 2, lambda m: m.param_id == "MPC_XY_VEL_MAX")
            assert echo is not None and echo.param_value == 1.5
            assert mock.vehicles[1].limits.speed_xy_mps == 1.5
            assert mock.vehicles[0].limits.speed_xy_mps == 5.0
        finally:
            gcs.close()


async def test_ardupilot_params_are_c_cast_and_read_by_name() -> None:
    async with fleet("ardupilot", speedup=5.0) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            gcs.conn.mav.param_request_read_send(1, 1, b"MAV_SYSID", -1)
            m = await gcs.recv("PARAM_VALUE", 2)
            assert (m.param_id, m.param_value) == ("MAV_SYSID", 1.0)
            gcs.conn.mav.param_set_send(1, 1, b"WPNAV_SPEED", 250.0, M.MAV_PARAM_TYPE_REAL32)
            assert await gcs.recv("PARAM_VALUE", 2, lambda m: m.param_id == "WPNAV_SPEED")
            assert mock.vehicles[0].limits.speed_xy_mps == 2.5
        finally:
            gcs.close()


async def test_commands_ack_unknown_unsupported_ping_and_intervals() -> None:
    async with fleet("px4", speedup=2.0) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            assert await gcs.command(31000) == M.MAV_RESULT_UNSUPPORTED
            assert (
                await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
                == M.MAV_RESULT_ACCEPTED
            )
            av = gcs.conn.messages["AUTOPILOT_VERSION"]  # sent just before the ACK
            assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            gcs.conn.mav.ping_send(123456, 7, 0, 0)
            pong = await gcs.recv("PING", 2)
            assert (pong.time_usec, pong.seq, pong.target_system) == (123456, 7, 255)
            # ATTITUDE at 2 Hz simulated (= 4 Hz wall at speedup 2), then off
            assert (
                await gcs.command(
                    M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 500_000
                )
                == M.MAV_RESULT_ACCEPTED
            )
            await gcs.recv("ATTITUDE", 1)
            t0, n = time.monotonic(), 0
            while time.monotonic() - t0 < 1.0:
                if await gcs.recv("ATTITUDE", 0.5) is not None:
                    n += 1
            assert 3 <= n <= 5
            assert (
                await gcs.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, -1)
                == M.MAV_RESULT_ACCEPTED
            )
            await asyncio.sleep(0.3)
            while gcs.conn.recv_match(type="ATTITUDE", blocking=False) is not None:
                pass
            assert await gcs.recv("ATTITUDE", 1.0) is None
        finally:
            gcs.close()


async def test_simulated_time_runs_at_speedup() -> None:
    async with fleet("px4", speedup=8.0) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            first = await gcs.recv("ATTITUDE", 2)
            t0 = time.monotonic()
            await asyncio.sleep(0.5)
            while gcs.conn.recv_match(type="ATTITUDE", blocking=False) is not None:
                pass
            last = await gcs.recv("ATTITUDE", 1)
            wall = time.monotonic() - t0
            sim = (last.time_boot_ms - first.time_boot_ms) / 1000
            assert 0.8 * 8 * wall < sim < 1.2 * 8 * wall + 0.2
        finally:
            gcs.close()


async def test_mission_upload_retries_a_lost_request_and_refuses_float_request() -> None:
    async with fleet("px4", speedup=5.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            gcs.conn.mav.mission_count_send(1, 1, 2, 0)
            first = await gcs.recv("MISSION_REQUEST_INT", 2, lambda m: m.seq == 0)
            again = await gcs.recv("MISSION_REQUEST_INT", 2, lambda m: m.seq == 0)
            assert first is not None and again is not None  # we "lost" it: the vehicle retries
            for seq, (x, y) in enumerate(((20000, 0), (20000, 20000))):
                gcs.conn.mav.mission_item_int_send(
                    1,
                    1,
                    seq,
                    M.MAV_FRAME_LOCAL_NED,
                    M.MAV_CMD_NAV_WAYPOINT,
                    0,
                    1,
                    0,
                    0,
                    0,
                    0,
                    x,
                    y,
                    -2.0,
                    0,
                )
                if seq == 0:
                    assert await gcs.recv("MISSION_REQUEST_INT", 2, lambda m: m.seq == 1)
            ack = await gcs.recv("MISSION_ACK", 2)
            assert ack.type == M.MAV_MISSION_ACCEPTED and len(v.mission.items) == 2
            gcs.conn.mav.mission_request_send(1, 1, 0, 0)
            ack = await gcs.recv("MISSION_ACK", 2)
            assert ack.type == M.MAV_MISSION_UNSUPPORTED
            gcs.conn.mav.mission_request_int_send(1, 1, 1, 0)
            item = await gcs.recv("MISSION_ITEM_INT", 2)
            assert (item.seq, item.x, item.y, item.z) == (1, 20000, 20000, -2.0)
            gcs.conn.mav.mission_clear_all_send(1, 1, 0)
            ack = await gcs.recv("MISSION_ACK", 2)
            assert ack.type == M.MAV_MISSION_ACCEPTED and v.mission.items == []
            cur = await gcs.recv("MISSION_CURRENT", 3, lambda m: m.total == 0)
            assert cur.mission_state == M.MISSION_STATE_NO_MISSION
        finally:
            gcs.close()


async def test_shared_network_is_keyed_by_system_id() -> None:
    probe = Pymav("udpin:127.0.0.1:0")
    port = probe.conn.port.getsockname()[1]
    probe.close()
    async with fleet("ardupilot", count=3, network=f"udp:127.0.0.1:{port}", speedup=5.0) as mock:
        assert mock.endpoints == [f"udpin:127.0.0.1:{port}"] * 3
        gcs = Pymav(mock.endpoints[0])
        try:
            seen = set()
            while len(seen) < 3:
                hb = await gcs.recv("HEARTBEAT", 3)
                assert hb is not None
                seen.add(hb.get_srcSystem())
            assert seen == {1, 2, 3}
            gcs.conn.mav.command_long_send(
                2, 0, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            )
            ack = await gcs.recv("COMMAND_ACK", 2)
            assert ack.get_srcSystem() == 2 and ack.result == M.MAV_RESULT_ACCEPTED
            assert [v.armed for v in mock.vehicles] == [False, True, False]
            gcs.conn.mav.command_long_send(
                3, 5, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0
            )  # other component: ignored
            await asyncio.sleep(0.3)
            assert not mock.vehicles[2].armed
        finally:
            gcs.close()
