"""Point-mass multicopter: velocity tracking with speed, acceleration and yaw-rate limits.

Position targets are flown with a square-root approach profile (brakes in time, no overshoot
for a stationary target); horizontal position targets are flown along the straight line so a
move between neighbouring cell centres stays inside those cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

GRAVITY_MPS2 = 9.80665
_KP = 2.0  # 1/s: position error -> velocity near the target


@dataclass
class Limits:
    """Kinematic limits in SI units (from the flavour's parameters)."""

    speed_xy_mps: float = 5.0
    speed_up_mps: float = 3.0
    speed_down_mps: float = 1.5
    accel_mps2: float = 3.0
    yaw_rate_dps: float = 45.0


@dataclass
class Target:
    """What the vehicle flies now, per axis (north, east, down).

    ``pos[i]`` None: axis ``i`` is velocity-controlled by ``vel[i]`` (None: keep 0). Otherwise
    ``vel[i]`` is a feed-forward added to the position loop. ``yaw_rad`` None keeps the heading
    unless ``yaw_rate_rps`` is given.
    """

    pos: list[float | None]
    vel: list[float | None]
    yaw_rad: float | None = None
    yaw_rate_rps: float | None = None
    speed_xy_mps: float | None = None  # a lower speed limit (DO_CHANGE_SPEED, LAND)
    speed_down_mps: float | None = None


def hold_at(n: float, e: float, d: float) -> Target:
    return Target(pos=[n, e, d], vel=[None, None, None])


def _approach(dist: float, vmax: float, accel: float) -> float:
    """Speed toward a target ``dist`` away that can still stop at it."""
    return min(vmax, math.sqrt(2.0 * accel * dist), _KP * dist)


def desired_velocity(
    pos: tuple[float, float, float], t: Target, lim: Limits
) -> tuple[float, float, float]:
    """The velocity the position/velocity loops ask for, within the speed limits."""
    vxy = lim.speed_xy_mps if t.speed_xy_mps is None else min(t.speed_xy_mps, lim.speed_xy_mps)
    a = lim.accel_mps2
    out = [0.0, 0.0, 0.0]
    tp, tv = t.pos, t.vel
    if tp[0] is not None and tp[1] is not None:
        dn, de = tp[0] - pos[0], tp[1] - pos[1]
        dist = math.hypot(dn, de)
        if dist > 1e-9:
            s = _approach(dist, vxy, a) / dist
            out[0], out[1] = dn * s, de * s
        out[0] += tv[0] or 0.0
        out[1] += tv[1] or 0.0
    else:
        for i in (0, 1):
            if tp[i] is not None:
                err = tp[i] - pos[i]
                out[i] = math.copysign(_approach(abs(err), vxy, a), err) + (tv[i] or 0.0)
            else:
                out[i] = tv[i] or 0.0
    h = math.hypot(out[0], out[1])
    if h > vxy:
        out[0] *= vxy / h
        out[1] *= vxy / h
    down = lim.speed_down_mps if t.speed_down_mps is None else t.speed_down_mps
    if tp[2] is not None:
        err = tp[2] - pos[2]
        vmax = down if err > 0 else lim.speed_up_mps
        out[2] = math.copysign(_approach(abs(err), vmax, a), err) + (tv[2] or 0.0)
    else:
        out[2] = tv[2] or 0.0
    out[2] = max(-lim.speed_up_mps, min(down, out[2]))
    return out[0], out[1], out[2]


def track(
    vel: tuple[float, float, float], want: tuple[float, float, float], lim: Limits, dt: float
) -> tuple[float, float, float]:
    """New velocity: ``vel`` moved toward ``want`` by at most accel * dt (horizontal, vertical)."""
    step = lim.accel_mps2 * dt
    dn, de, dd = want[0] - vel[0], want[1] - vel[1], want[2] - vel[2]
    h = math.hypot(dn, de)
    if h > step:
        dn, de = dn * step / h, de * step / h
    dd = max(-step, min(step, dd))
    return vel[0] + dn, vel[1] + de, vel[2] + dd


def turn(yaw: float, t: Target, lim: Limits, dt: float) -> tuple[float, float]:
    """New (yaw, yaw rate) within the yaw-rate limit; yaw in (-pi, pi]."""
    rmax = math.radians(lim.yaw_rate_dps)
    if t.yaw_rad is not None:
        err = math.remainder(t.yaw_rad - yaw, 2 * math.pi)
        rate = max(-rmax, min(rmax, err / dt if dt > 0 else 0.0))
    elif t.yaw_rate_rps is not None:
        rate = max(-rmax, min(rmax, t.yaw_rate_rps))
    else:
        rate = 0.0
    return math.remainder(yaw + rate * dt, 2 * math.pi), rate
