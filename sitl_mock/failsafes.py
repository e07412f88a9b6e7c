"""The failsafes of a mock vehicle, checked every tick as the autopilot it imitates does.

Offboard loss (PX4: hold; ArduPilot: velocity to zero, position kept), battery drain and the
flavour's battery levels with their actions, a depleted battery in the air (out of the mission),
auto-disarm on the ground (after landing, or without takeoff), and PX4 SIH's battery that
is full again as soon as it is disarmed (BatterySimulator::Run).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock.flavours import LAND, OFFBOARD, RTL
from sitl_mock.kinematics import Target
from sitl_mock.motion import IN_AIR_M

if TYPE_CHECKING:
    from sitl_mock.vehicle import Vehicle


def apply(v: Vehicle, t_s: float, dt: float) -> None:
    """One tick of the failsafes: offboard loss, battery drain and levels, auto-disarm."""
    f = v.flavour
    if v.out:
        return
    if v.mode.behaviour == OFFBOARD and v._sp is not None:
        silent = t_s - v._sp_t
        if silent > v._role("offboard_loss_s"):
            if f.offboard_loss == "hold" and v._target is v._sp:
                v._note("Offboard lost: switching to hold")
                v._log("failsafe", kind="offboard_loss")
                v._enter(f.mode(f.hold_mode))
            elif f.offboard_loss == "zero_velocity" and not v._velocity_zeroed:
                v._velocity_zeroed = True
                if v._target is v._sp:
                    v._target = _zero_velocity(v._target)
                    v._log("failsafe", kind="guided_velocity_timeout")
    if not v.armed:
        if f.battery_refills_disarmed and v.battery_fraction < 1.0:
            v.set_battery_fraction(1.0)
        return
    drain = dt / v.env.battery_capacity_s
    v.battery_fraction = max(0.0, v.battery_fraction - drain)
    _battery(v)
    if v.battery_fraction <= 0.0 and v.in_air:
        v._go_out("battery depleted")
        return
    if v.in_air:
        v._flown = True
        v._ground_s = 0.0
    else:
        v._ground_s += dt
        limit = v._role("disarm_land_s" if v._flown else "disarm_preflight_s")
        if limit > 0 and v._ground_s >= limit and not _wants_climb(v):
            v._disarm("landed" if v._flown else "auto-disarm: no takeoff")


def _wants_climb(v: Vehicle) -> bool:
    t = v._target
    return t is not None and t.pos[2] is not None and t.pos[2] < -IN_AIR_M


def _battery(v: Vehicle) -> None:
    for b in v.flavour.battery:
        if b.level in v._battery_fired:
            continue
        if v.battery_fraction > v.params[b.threshold_param]:
            continue
        v._battery_fired.add(b.level)
        action = b.action
        if b.action_param is not None:
            code = int(v.params[b.action_param])
            action = b.action_codes[code] if 0 <= code < len(b.action_codes) else "warn"
        pct = int(round(v.battery_fraction * 100))
        v.statustext(M.MAV_SEVERITY_CRITICAL, f"Battery {b.level} {pct}%: {action}")
        v._log("battery", level=b.level, action=action, fraction=v.battery_fraction)
        if v.in_air:
            if action == "rtl" and v.mode.behaviour not in (RTL, LAND):
                v._enter(v.flavour.mode(v.flavour.rtl_mode))
            elif action == "land" and v.mode.behaviour != LAND:
                v._enter(v.flavour.mode(v.flavour.land_mode))


def _zero_velocity(t: Target) -> Target:
    """ArduPilot's guided timeout: velocity (and feed-forward) to zero, position axes kept."""
    return Target(
        pos=list(t.pos),
        vel=[0.0, 0.0, 0.0],
        yaw_rad=t.yaw_rad,
        yaw_rate_rps=None,
        speed_xy_mps=t.speed_xy_mps,
    )
