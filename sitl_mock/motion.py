"""How a mock vehicle moves each tick: thrust toward its target, free fall when disarmed,
and the crashes that end its mission (a wall cell of ``blocked``, the ground too fast).

Attitude (roll, pitch) follows from the horizontal acceleration; walls are checked at quarter
cell steps so a fast vehicle cannot pass through one.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sitl_mock import kinematics
from swarmctl.wire.grid import ned_to_cell

if TYPE_CHECKING:
    from sitl_mock.vehicle import Vehicle

#: height above ground (m) above which the vehicle is in the air
IN_AIR_M = 0.1
#: altitude error (m) within which a climb or descent target counts as reached
ARRIVE_ALT_M = 0.3
_FALL_CRASH_MPS = 2.0
#: longest physics step (simulated s): a longer tick (high speedup, a stalled process) is flown
#: in sub-steps, so the position loop keeps braking instead of coasting through a wall
MAX_STEP_S = 0.05


def advance(v: Vehicle, dt: float, blocked: np.ndarray | None, t_s: float) -> None:
    """Move ``v`` by ``dt`` s toward its target (armed) or let it fall (disarmed)."""
    steps = max(1, math.ceil(dt / MAX_STEP_S))
    h = dt / steps
    for k in range(steps):
        _advance(v, h, blocked, t_s - dt + (k + 1) * h)


def _advance(v: Vehicle, dt: float, blocked: np.ndarray | None, t_s: float) -> None:
    lim = v.limits
    if not v.armed:
        if v.d < 0.0 or v.vd < 0:  # no thrust: fall until the ground (not just below IN_AIR_M)
            v.vd += kinematics.GRAVITY_MPS2 * dt
            v.vn *= 0.98
            v.ve *= 0.98
            _integrate(v, dt, blocked, t_s)
        else:
            v.vn = v.ve = v.vd = 0.0
        return
    t = v.guide.target
    if t is None:
        return
    want = kinematics.desired_velocity((v.n, v.e, v.d), t, lim)
    if not v.in_air and want[2] >= 0:
        v.vn = v.ve = v.vd = 0.0
        v.d = 0.0
        v.guide.touchdown = True
        return
    v.guide.touchdown = False
    v0n, v0e = v.vn, v.ve
    v.vn, v.ve, v.vd = kinematics.track((v.vn, v.ve, v.vd), want, lim, dt)
    v.yaw_rad, v.yaw_rate_rps = kinematics.turn(v.yaw_rad, t, lim, dt)
    an, ae = (v.vn - v0n) / dt, (v.ve - v0e) / dt
    c, s = math.cos(v.yaw_rad), math.sin(v.yaw_rad)
    g = kinematics.GRAVITY_MPS2
    v.pitch_rad = -math.atan2(an * c + ae * s, g)
    v.roll_rad = math.atan2(-an * s + ae * c, g)
    _integrate(v, dt, blocked, t_s)


def _integrate(v: Vehicle, dt: float, blocked: np.ndarray | None, t_s: float) -> None:
    cs = v.env.cell_size_m
    travel = math.hypot(v.vn, v.ve) * dt
    steps = max(1, math.ceil(travel / (0.25 * cs))) if blocked is not None else 1
    h = dt / steps
    for _ in range(steps):
        v.n += v.vn * h
        v.e += v.ve * h
        v.d += v.vd * h
        if blocked is not None and not v.crashed:
            r, c = ned_to_cell(v.n, v.e, cs, origin=v.start_cell)
            if not (0 <= r < blocked.shape[0] and 0 <= c < blocked.shape[1]) or blocked[r, c]:
                v.go_out(f"crash: wall at cell ({r}, {c})")
    if v.d >= 0.0:
        if v.vd > _FALL_CRASH_MPS and not v.armed:
            v.go_out(f"crash: hit the ground at {v.vd:.1f} m/s")
        v.d = 0.0
        v.vd = min(v.vd, 0.0)
        if not v.armed:
            v.vn = v.ve = v.vd = 0.0
