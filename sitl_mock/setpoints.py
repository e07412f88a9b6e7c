"""SET_POSITION_TARGET_LOCAL_NED decoding: frames and type_masks into a kinematic Target."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_mock.kinematics import Target

_IGNORE_POS = (1, 2, 4)
_IGNORE_VEL = (8, 16, 32)
_IGNORE_YAW = 1024
_IGNORE_YAW_RATE = 2048
LOCAL_NED = mavlink.MAV_FRAME_LOCAL_NED
LOCAL_OFFSET_NED = mavlink.MAV_FRAME_LOCAL_OFFSET_NED
BODY_NED = mavlink.MAV_FRAME_BODY_NED
BODY_OFFSET_NED = mavlink.MAV_FRAME_BODY_OFFSET_NED
BODY_FRD = mavlink.MAV_FRAME_BODY_FRD
FRAMES = (LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED, BODY_FRD)
_BODY = (BODY_NED, BODY_OFFSET_NED, BODY_FRD)


def from_local_ned(
    msg: mavlink.MAVLink_set_position_target_local_ned_message,
    pos: tuple[float, float, float],
    yaw: float,
) -> Target | None:
    """The target a setpoint asks for, or None for an unsupported frame, an empty mask or a
    non-finite value in a field the mask uses.

    LOCAL_NED: absolute. LOCAL_OFFSET_NED: position relative to the vehicle. BODY_* frames:
    position offset and velocity rotated from the body (forward, right) by the current yaw.
    """
    frame = msg.coordinate_frame
    if frame not in FRAMES:
        return None
    mask = msg.type_mask
    p = [None if mask & b else v for b, v in zip(_IGNORE_POS, (msg.x, msg.y, msg.z), strict=True)]
    vel = (msg.vx, msg.vy, msg.vz)
    v = [None if mask & b else w for b, w in zip(_IGNORE_VEL, vel, strict=True)]
    if all(x is None for x in p) and all(x is None for x in v):
        return None
    yaw_t = None if mask & _IGNORE_YAW else msg.yaw
    rate_t = None if mask & _IGNORE_YAW_RATE else msg.yaw_rate
    used = [x for x in (*p, *v, yaw_t, rate_t) if x is not None]
    if not all(math.isfinite(x) for x in used):
        # PX4 drops setpoints with non-finite values (mavlink_receiver.cpp
        # handle_message_set_position_target_local_ned, ``values_finite``)
        return None
    if frame in _BODY:
        c, s = math.cos(yaw), math.sin(yaw)
        p = _rotate(p, c, s)
        v = _rotate(v, c, s)
    if frame != LOCAL_NED:
        p = [None if x is None else x + pos[i] for i, x in enumerate(p)]
    return Target(pos=p, vel=v, yaw_rad=yaw_t, yaw_rate_rps=rate_t)


def _rotate(xyz: list[float | None], c: float, s: float) -> list[float | None]:
    f, r = xyz[0], xyz[1]
    if f is None and r is None:
        return xyz
    f, r = f or 0.0, r or 0.0
    return [f * c - r * s, f * s + r * c, xyz[2]]
