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
    if v.mode.behaviour == OFFBOARD:
        _offboard_loss(v, t_s)
    if not v.armed:
        if f.battery_refills_disarmed and v.battery_fraction < 1.0:
            v.set_battery_fraction(1.0)
        return
    drain = dt / v.env.battery_capacity_s
    v.battery_fraction = max(0.0, v.battery_fraction - drain)
    _battery(v)
    if v.battery_fraction <= 0.0 and v.in_air:
        v.go_out("battery depleted")
        return
    if v.in_air:
        v.ground.flown = True
        v.ground.ground_s = 0.0
    else:
        v.ground.ground_s += dt
        limit = v.role("disarm_land_s" if v.ground.flown else "disarm_preflight_s")
        if limit > 0 and v.ground.ground_s >= limit and not _wants_climb(v):
            v.disarm("landed" if v.ground.flown else "auto-disarm: no takeoff")


def _offboard_loss(v: Vehicle, t_s: float) -> None:
    """Setpoints stopped for longer than the flavour's timeout, in the vehicle's simulated
    time. PX4: COM_OF_LOSS_T (default 1 s), then the COM_OBL_RC_ACT action, hold here
    (``Commander::offboardControlCheck`` / ``offboard_control_signal_lost``); ArduPilot Copter:
    GUID_TIMEOUT (3 s) in ``ModeGuided::velocity_control_run`` / ``posvel_control_run``, which
    zeroes the velocity and keeps the position target."""
    sp = v.setpoint
    if sp.target is None or sp.silent_s(t_s) <= v.role("offboard_loss_s"):
        return
    f = v.flavour
    if f.offboard_loss == "hold" and v.guide.target is sp.target:
        v.note("Offboard lost: switching to hold")
        v.log_event("failsafe", kind="offboard_loss")
        v.enter_mode(f.mode(f.hold_mode))
    elif f.offboard_loss == "zero_velocity" and not sp.velocity_zeroed:
        sp.velocity_zeroed = True
        if v.guide.target is sp.target:
            v.guide.target = _zero_velocity(sp.target)
            v.log_event("failsafe", kind="guided_velocity_timeout")


def _wants_climb(v: Vehicle) -> bool:
    t = v.guide.target
    return t is not None and t.pos[2] is not None and t.pos[2] < -IN_AIR_M


def _battery(v: Vehicle) -> None:
    for b in v.flavour.battery:
        if b.level in v.battery_levels_fired:
            continue
        if v.battery_fraction > v.params[b.threshold_param]:
            continue
        v.battery_levels_fired.add(b.level)
        action = b.action
        if b.action_param is not None:
            code = int(v.params[b.action_param])
            action = b.action_codes[code] if 0 <= code < len(b.action_codes) else "warn"
        pct = int(round(v.battery_fraction * 100))
        v.statustext(M.MAV_SEVERITY_CRITICAL, f"Battery {b.level} {pct}%: {action}")
        v.log_event("battery", level=b.level, action=action, fraction=v.battery_fraction)
        if v.in_air:
            if action == "rtl" and v.mode.behaviour not in (RTL, LAND):
                v.enter_mode(v.flavour.mode(v.flavour.rtl_mode))
            elif action == "land" and v.mode.behaviour != LAND:
                v.enter_mode(v.flavour.mode(v.flavour.land_mode))


def _zero_velocity(t: Target) -> Target:
    """ArduPilot's guided timeout: velocity (and feed-forward) to zero, position axes kept."""
    return Target(
        pos=list(t.pos),
        vel=[0.0, 0.0, 0.0],
        yaw_rad=t.yaw_rad,
        yaw_rate_rps=None,
        speed_xy_mps=t.speed_xy_mps,
    )
