"""Telemetry streams per link, as PX4 and ArduPilot keep them, seen by pymavlink over UDP.

ArduPilot sends only HEARTBEAT (and HOME_POSITION / GPS_GLOBAL_ORIGIN once the EKF has them)
until a client asks, and only on the link that asked; PX4 streams its link mode's defaults.
Rates are checked on the vehicle's clock (``time_boot_ms``), so they are simulated Hz.
"""

from __future__ import annotations

import asyncio
import itertools
import math
import statistics
import time
from collections import defaultdict

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from tests.sitl_mock.clients import Pymav, fleet, until

LPN = M.MAVLINK_MSG_ID_LOCAL_POSITION_NED
ESS = M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE
NAN, INF = float("nan"), float("inf")


async def _collect(gcs: Pymav, wall_s: float) -> dict[str, list]:
    """Every message received in ``wall_s`` wall seconds, by type."""
    got: dict[str, list] = defaultdict(list)
    end = time.monotonic() + wall_s
    while (left := end - time.monotonic()) > 0:
        m = await asyncio.to_thread(gcs.conn.recv_match, blocking=True, timeout=min(left, 0.2))
        if m is not None and m.get_type() != "BAD_DATA":
            got[m.get_type()].append(m)
    return got


def _drain(gcs: Pymav) -> None:
    while gcs.conn.recv_match(blocking=False) is not None:
        pass


def _rate_hz(msgs: list) -> float:
    """Median rate of messages on the vehicle's clock (simulated Hz)."""
    gaps = [(b.time_boot_ms - a.time_boot_ms) / 1000 for a, b in itertools.pairwise(msgs)]
    return 1.0 / statistics.median(gaps)


async def test_ardupilot_streams_nothing_unasked_then_only_what_one_link_asked_for() -> None:
    # speedup 5, 50 ticks/s: 0.1 s simulated per tick, fine enough for a 5 Hz stream
    async with fleet("ardupilot", speedup=5.0, ekf_align_s=2.0, gcs_base_port=0) as mock:
        gcs = Pymav(mock.endpoints[0])
        other = Pymav(mock.gcs_endpoints[0])  # the second link (another GCS, a companion)
        try:
            other.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            await gcs.heartbeat()
            unasked = await _collect(gcs, 1.5)  # 7.5 s simulated, across EKF alignment
            assert set(unasked) == {"HEARTBEAT", "HOME_POSITION", "GPS_GLOBAL_ORIGIN"}, set(unasked)
            assert len(unasked["HOME_POSITION"]) == 1  # announced once, when home is set

            assert await gcs.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, LPN, 200_000) == 0
            _drain(other)
            asked = await _collect(gcs, 1.0)
            assert 4.5 < _rate_hz(asked["LOCAL_POSITION_NED"]) < 5.5  # 200 ms = 5 Hz
            assert "ATTITUDE" not in asked and "SYS_STATUS" not in asked
            elsewhere = await _collect(other, 0.5)
            assert "LOCAL_POSITION_NED" not in elsewhere and "HEARTBEAT" in elsewhere

            gcs.conn.mav.command_long_send(1, 1, M.MAV_CMD_GET_MESSAGE_INTERVAL, 0, LPN, *[0] * 6)
            iv = await gcs.recv("MESSAGE_INTERVAL", 2, lambda m: m.message_id == LPN)
            assert iv is not None and iv.interval_us == 200_000
            assert await gcs.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, LPN, -1) == 0
            await asyncio.sleep(0.2)
            _drain(gcs)
            assert "LOCAL_POSITION_NED" not in await _collect(gcs, 0.5)
        finally:
            gcs.close()
            other.close()


async def test_ardupilot_request_data_stream_sets_a_group_on_its_link() -> None:
    async with fleet("ardupilot", speedup=2.0, ekf_align_s=0.5) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            gcs.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_POSITION, 4, 1)
            got = await _collect(gcs, 1.0)
            # STREAM_POSITION = GLOBAL_POSITION_INT + LOCAL_POSITION_NED, nothing else
            assert 3.5 < _rate_hz(got["LOCAL_POSITION_NED"]) < 4.5
            assert 3.5 < _rate_hz(got["GLOBAL_POSITION_INT"]) < 4.5
            assert "SYS_STATUS" not in got and "EXTENDED_SYS_STATE" not in got
            # interval 0 = "the group's rate": EXTRA3 holds EKF_STATUS_REPORT, still 0 Hz
            assert await gcs.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, 193, 0) == 0
            gcs.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 2, 1)
            got = await _collect(gcs, 1.0)
            assert {"SYS_STATUS", "ATTITUDE", "VFR_HUD", "EKF_STATUS_REPORT"} <= set(got)
            assert "EXTENDED_SYS_STATE" not in got  # in no group: SET_MESSAGE_INTERVAL only
            gcs.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 0, 0)
            await asyncio.sleep(0.3)
            _drain(gcs)
            assert set(await _collect(gcs, 0.5)) <= {"HEARTBEAT", "STATUSTEXT"}
        finally:
            gcs.close()


async def test_px4_streams_its_link_modes_defaults_unasked_and_ignores_request_data_stream() -> (
    None
):
    # speedup 1 and 100 ticks/s: 30 Hz simulated stays under the tick cap
    async with fleet("px4", speedup=1.0, tick_hz=100.0, gcs_base_port=0) as mock:
        onboard = Pymav(mock.endpoints[0])
        gcs = Pymav(mock.gcs_endpoints[0])
        try:
            gcs.conn.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            await onboard.heartbeat()
            on = await _collect(onboard, 2.0)
            assert 25 < _rate_hz(on["LOCAL_POSITION_NED"]) < 36  # streams_mode_onboard: 30 Hz
            assert 7 <= len(on["EXTENDED_SYS_STATE"]) <= 13  # 5 Hz for 2 s
            assert {"BATTERY_STATUS", "HOME_POSITION", "SYS_STATUS", "GPS_GLOBAL_ORIGIN"} <= set(on)
            assert "EKF_STATUS_REPORT" not in on  # not a PX4 message
            normal = await _collect(gcs, 2.0)
            assert 40 < _rate_hz(normal["LOCAL_POSITION_NED"]) < 60  # px4-rc.mavlink: 50 Hz
            assert len(normal["EXTENDED_SYS_STATE"]) <= 3  # streams_mode_normal: 1 Hz
            # REQUEST_DATA_STREAM is deprecated in PX4 and does nothing
            onboard.conn.mav.request_data_stream_send(1, 1, M.MAV_DATA_STREAM_ALL, 0, 0)
            await asyncio.sleep(0.2)
            _drain(onboard)
            assert "LOCAL_POSITION_NED" in await _collect(onboard, 0.3)
            # a stream stopped on one link goes on on the other
            assert await onboard.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, LPN, -1) == 0
            await asyncio.sleep(0.2)
            _drain(onboard)
            _drain(gcs)
            assert "LOCAL_POSITION_NED" not in await _collect(onboard, 0.3)
            assert "LOCAL_POSITION_NED" in await _collect(gcs, 0.3)
            # interval 0 (and NaN) restores the mode's default
            assert await onboard.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, LPN, NAN) == 0
            _drain(onboard)
            assert 25 < _rate_hz((await _collect(onboard, 1.0))["LOCAL_POSITION_NED"]) < 36
        finally:
            onboard.close()
            gcs.close()


@pytest.mark.parametrize(
    ("autopilot", "param1", "param2", "param3", "result"),
    [
        # PX4 MavlinkReceiver::set_message_interval: unknown id or HEARTBEAT -> FAILED
        ("px4", NAN, 100_000, 0, M.MAV_RESULT_FAILED),
        ("px4", INF, 100_000, 0, M.MAV_RESULT_FAILED),
        ("px4", 70_000, 100_000, 0, M.MAV_RESULT_FAILED),
        ("px4", 0, 100_000, 0, M.MAV_RESULT_FAILED),  # HEARTBEAT's rate is fixed
        ("px4", 193, 100_000, 0, M.MAV_RESULT_FAILED),  # EKF_STATUS_REPORT: no PX4 stream
        ("px4", 32, INF, 0, M.MAV_RESULT_ACCEPTED),  # 1e6 / inf = 0 Hz: stopped
        # ArduPilot GCS_MAVLINK::set_message_interval; casts of NaN/inf/out-of-range refused
        ("ardupilot", NAN, 100_000, 0, M.MAV_RESULT_DENIED),
        ("ardupilot", 32, NAN, 0, M.MAV_RESULT_DENIED),
        ("ardupilot", 32, -INF, 0, M.MAV_RESULT_DENIED),
        ("ardupilot", 70_000, 100_000, 0, M.MAV_RESULT_DENIED),  # no ap_message
        ("ardupilot", -5, 100_000, 0, M.MAV_RESULT_DENIED),
        ("ardupilot", 32, 3e10, 0, M.MAV_RESULT_DENIED),
        ("ardupilot", 32, -5, 0, M.MAV_RESULT_DENIED),  # negative other than -1
        ("ardupilot", 32, 500, 0, M.MAV_RESULT_DENIED),  # faster than the 400 Hz loop
        ("ardupilot", 32, 100_000, 1, M.MAV_RESULT_DENIED),  # param3 must be 0
        ("ardupilot", 245, 0, 0, M.MAV_RESULT_ACCEPTED),  # default of a message in no group: off
    ],
)
async def test_invalid_message_intervals_are_refused_and_stream_nothing(
    autopilot: str, param1: float, param2: float, param3: float, result: int
) -> None:
    async with fleet(autopilot, speedup=10.0) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            table = mock.vehicles[0].streams[0]
            before = dict(table.interval_s)
            ack = await gcs.command(M.MAV_CMD_SET_MESSAGE_INTERVAL, param1, param2, param3)
            assert ack == result
            if result != M.MAV_RESULT_ACCEPTED:
                assert table.interval_s == before  # nothing changed, nothing streams every tick
            else:
                assert int(param1) not in table.interval_s
            if autopilot == "ardupilot" and param1 == 70_000:
                text = gcs.conn.messages.get("STATUSTEXT")  # sent just before the ACK
                assert text is not None and text.text == "No ap_message for mavlink id (70000)"
            if autopilot == "ardupilot" and param2 == 500:
                text = gcs.conn.messages.get("STATUSTEXT")  # the last of its 2 chunks
                assert text is not None and text.text == "e SCHED_LOOP_RATE" and text.chunk_seq == 1
            # GET_MESSAGE_INTERVAL (510) with the same id never raises (struct.error)
            gcs.conn.mav.command_long_send(
                1, 1, M.MAV_CMD_GET_MESSAGE_INTERVAL, 0, param1, *[0] * 6
            )
            ack = await gcs.recv(
                "COMMAND_ACK", 2, lambda m: m.command == M.MAV_CMD_GET_MESSAGE_INTERVAL
            )
            assert ack is not None
        finally:
            gcs.close()


@pytest.mark.parametrize(
    ("autopilot", "unknown_result"),
    [("px4", M.MAV_RESULT_DENIED), ("ardupilot", M.MAV_RESULT_FAILED)],
)
async def test_request_message_sends_one_message_on_the_asking_link(
    autopilot: str, unknown_result: int
) -> None:
    async with fleet(autopilot, speedup=10.0) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            assert await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, ESS) == M.MAV_RESULT_ACCEPTED
            if autopilot == "px4":
                assert "EXTENDED_SYS_STATE" in gcs.conn.messages  # sent just before the ACK
            else:  # queued, sent after the ACK
                assert "EXTENDED_SYS_STATE" not in gcs.conn.messages
                assert await gcs.recv("EXTENDED_SYS_STATE", 2) is not None
            assert await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, 31_000) == unknown_result
            assert await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, NAN) == unknown_result
            if autopilot == "ardupilot":
                _drain(gcs)
                assert "EXTENDED_SYS_STATE" not in await _collect(gcs, 0.5)  # once, no stream
        finally:
            gcs.close()


async def test_heartbeat_hz_slows_heartbeats_in_simulated_time() -> None:
    # 0.1 Hz simulated at speedup 10: one heartbeat per wall second, like the real 1 Hz
    async with fleet("px4", speedup=10.0, heartbeat_hz=0.1) as mock:
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            got = await _collect(gcs, 2.1)
            assert 1 <= len(got["HEARTBEAT"]) <= 3
        finally:
            gcs.close()


async def test_px4_battery_refills_when_disarmed_ardupilot_reports_unknown_at_boot() -> None:
    async with fleet("px4", speedup=20.0) as px4, fleet("ardupilot", speedup=2.0) as ap:
        v = px4.vehicles[0]
        v.set_battery_fraction(0.5)
        await until(lambda: v.battery_fraction == 1.0, 3, "PX4 battery full again disarmed")
        gcs = Pymav(ap.endpoints[0])
        try:
            await gcs.heartbeat()
            sysid = M.MAVLINK_MSG_ID_SYS_STATUS
            assert await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, sysid) == M.MAV_RESULT_ACCEPTED
            first = await gcs.recv("SYS_STATUS", 2)
            assert first.battery_remaining == -1 and first.get_header() is not None
            assert ap.vehicles[0].time_boot_s < 3.0
            await until(lambda: ap.vehicles[0].time_boot_s > 3.2, 5, "battery monitor started")
            assert await gcs.command(M.MAV_CMD_REQUEST_MESSAGE, sysid) == M.MAV_RESULT_ACCEPTED
            assert (await gcs.recv("SYS_STATUS", 2)).battery_remaining == 100
            assert ap.vehicles[0].battery_fraction == 1.0
        finally:
            gcs.close()


async def test_px4_takeoff_altitude_from_mis_takeoff_alt_or_amsl_param7() -> None:
    async with fleet("px4", speedup=10.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            gcs.conn.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 4.0, M.MAV_PARAM_TYPE_REAL32)
            echo = await gcs.recv("PARAM_VALUE", 2, lambda m: m.param_id == "MIS_TAKEOFF_ALT")
            assert echo is not None and echo.param_value == 4.0
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
            # param7 AMSL far below home (as measured on PX4 SITL): accepted, stays down
            takeoff = [0.0] * 6
            assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *takeoff, 5.0) == 0
            await asyncio.sleep(0.3)
            assert v.mode_name == "TAKEOFF" and not v.in_air
            assert await gcs.command(M.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7) == 0
            await until(lambda: v.mode_name == "LOITER", 8, "takeoff done")
            assert math.isclose(-v.position_ned[2], 4.0, abs_tol=0.2)
            assert await gcs.command(M.MAV_CMD_NAV_LAND) == M.MAV_RESULT_ACCEPTED
            text = await gcs.recv("STATUSTEXT", 10, lambda m: m.text == "Disarmed by landing")
            assert text is not None and not v.armed
        finally:
            gcs.close()


async def test_second_link_messages_reach_the_first_like_autopilot_routing() -> None:
    async with fleet("ardupilot", speedup=5.0, gcs_base_port=0) as mock:
        gcs = Pymav(mock.endpoints[0])
        companion = Pymav(mock.gcs_endpoints[0], source_component=191)
        try:
            await gcs.heartbeat()
            companion.conn.mav.srcSystem = 1  # the vehicle's own companion computer
            companion.conn.mav.heartbeat_send(
                M.MAV_TYPE_ONBOARD_CONTROLLER, M.MAV_AUTOPILOT_INVALID, 0, 0, 0
            )
            hb = await gcs.recv("HEARTBEAT", 3, lambda m: m.get_srcComponent() == 191)
            assert hb is not None and hb.get_srcSystem() == 1
            # a command for the autopilot alone is not passed on
            companion.conn.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, 0, *[0] * 6)
            assert await gcs.recv("COMMAND_LONG", 1.0) is None
        finally:
            gcs.close()
            companion.close()


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_reboot_restarts_the_clock_and_the_streams_so_clients_must_ask_again(
    autopilot: str,
) -> None:
    async with fleet(autopilot, speedup=5.0, ekf_align_s=0.5) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            await gcs.ask_all({LPN: 5.0})
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
            refused = M.MAV_RESULT_DENIED if autopilot == "px4" else M.MAV_RESULT_FAILED
            assert await gcs.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1) == refused
            assert await gcs.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0) == 0
            await until(lambda: v.time_boot_s > 4.0, 3, "4 s after boot")
            before = v.time_boot_s
            assert await gcs.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1) == 0
            _drain(gcs)
            assert not (await _collect(gcs, 0.3))  # 2 s simulated of silence
            hb = await gcs.recv("HEARTBEAT", 2)
            assert hb is not None and v.time_boot_s < 2.0 < before
            got = await _collect(gcs, 0.6)
            if autopilot == "ardupilot":  # back to 0 Hz: the client must ask again
                assert "LOCAL_POSITION_NED" not in got
                await gcs.ask_all({LPN: 5.0})
                got = await _collect(gcs, 0.6)
            assert got["LOCAL_POSITION_NED"][0].time_boot_ms < 4000  # the new clock
        finally:
            gcs.close()
