"""Invalid commands and parameters, one at a time from a real pymavlink client: every command
gets its COMMAND_ACK with the refusal the autopilot answers, and a non-finite PARAM_SET changes
nothing."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as M

from tests.sitl_mock.clients import Pymav, fleet

NAN, INF = float("nan"), float("inf")
DENIED, FAILED = M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED
UNSUPPORTED = M.MAV_RESULT_UNSUPPORTED
ARM = M.MAV_CMD_COMPONENT_ARM_DISARM
SET_INTERVAL = M.MAV_CMD_SET_MESSAGE_INTERVAL
LOCAL_POSITION_NED = M.MAVLINK_MSG_ID_LOCAL_POSITION_NED

#: (command, params, PX4 result, ArduPilot result); sources in docs/sitl_mock.md
CASES = [
    (ARM, (NAN,), DENIED, UNSUPPORTED),
    (ARM, (INF,), DENIED, UNSUPPORTED),
    (ARM, (7.0,), DENIED, UNSUPPORTED),
    (ARM, (0.7,), M.MAV_RESULT_ACCEPTED, UNSUPPORTED),  # PX4 rounds 0.7 to 1: it arms
    (SET_INTERVAL, (NAN, 1e5), FAILED, DENIED),
    (SET_INTERVAL, (1e19, 1e5), FAILED, DENIED),
    (SET_INTERVAL, (-INF, 1e5), FAILED, DENIED),
    (SET_INTERVAL, (LOCAL_POSITION_NED, 1e19), None, DENIED),
    (SET_INTERVAL, (LOCAL_POSITION_NED, NAN), None, DENIED),
    (M.MAV_CMD_GET_MESSAGE_INTERVAL, (4.3e9,), None, FAILED),
    (M.MAV_CMD_REQUEST_MESSAGE, (NAN,), DENIED, FAILED),
    (M.MAV_CMD_REQUEST_MESSAGE, (3e38,), DENIED, FAILED),
    (M.MAV_CMD_DO_CHANGE_SPEED, (0.0, NAN), DENIED, DENIED),
    (M.MAV_CMD_DO_CHANGE_SPEED, (0.0, -INF), DENIED, DENIED),
    (M.MAV_CMD_DO_SET_MISSION_CURRENT, (NAN,), DENIED, DENIED),
    (M.MAV_CMD_MISSION_START, (INF, INF), DENIED, DENIED),
    (M.MAV_CMD_DO_SET_MODE, (NAN, NAN, NAN), UNSUPPORTED, UNSUPPORTED),
    (31000, (NAN,) * 7, UNSUPPORTED, UNSUPPORTED),
]


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
async def test_invalid_commands_are_refused_with_an_ack(autopilot: str) -> None:
    async with fleet(autopilot, speedup=5.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            got, want = [], []
            for command, params, px4, ardupilot in CASES:
                expected = px4 if autopilot == "px4" else ardupilot
                if expected is None:  # PX4 takes it (the mock's reading of PX4, see docs)
                    continue
                if v.armed:  # PX4 armed on 0.7: disarm before the next case
                    assert await gcs.command(ARM, 0) == M.MAV_RESULT_ACCEPTED
                got.append((command, params, await gcs.command(command, *params)))
                want.append((command, params, expected))
            assert got == want
            assert await gcs.command(ARM, 1) == M.MAV_RESULT_ACCEPTED  # still a vehicle
        finally:
            gcs.close()


@pytest.mark.parametrize("value", [NAN, INF, -INF])
async def test_a_non_finite_param_set_changes_nothing(value: float) -> None:
    async with fleet("px4", speedup=5.0) as mock:
        v = mock.vehicles[0]
        gcs = Pymav(mock.endpoints[0])
        try:
            await gcs.heartbeat()
            before = v.params["MPC_XY_VEL_MAX"]
            limit = v.limits.speed_xy_mps
            gcs.conn.mav.param_set_send(1, 1, b"MPC_XY_VEL_MAX", value, M.MAV_PARAM_TYPE_REAL32)
            gcs.conn.mav.param_request_read_send(1, 1, b"MPC_XY_VEL_MAX", -1)
            reply = await gcs.recv("PARAM_VALUE", 3, lambda m: m.param_id == "MPC_XY_VEL_MAX")
            assert reply is not None and reply.param_value == before  # no echo of the bad set
            assert v.params["MPC_XY_VEL_MAX"] == before and v.limits.speed_xy_mps == limit
        finally:
            gcs.close()
