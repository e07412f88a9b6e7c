"""Mission execution of a mock vehicle: fly the uploaded items in order, report progress.

Items come from ``MissionProtocol`` (the upload); here they become kinematic targets.
NAV_WAYPOINT/TAKEOFF/LAND fly, DO_CHANGE_SPEED and RETURN_TO_LAUNCH act at once, others are
skipped with a STATUSTEXT. MISSION_ITEM_REACHED goes out as each item completes.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import ardupilotmega as M

from sitl_mock import geo
from sitl_mock.flavours import MISSION
from sitl_mock.kinematics import hold_at
from sitl_mock.missions import Item
from sitl_mock.motion import ARRIVE_ALT_M

if TYPE_CHECKING:
    from sitl_mock.vehicle import Vehicle

#: global frames of mission items (x, y = lat, lon * 1e7 in MISSION_ITEM_INT, whichever name)
_GLOBAL_FRAMES = (
    M.MAV_FRAME_GLOBAL,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
    M.MAV_FRAME_GLOBAL_INT,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
)
_AMSL_FRAMES = (M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT)


def set_current(v: Vehicle, seq: int) -> bool:
    """Make item ``seq`` current (flown next when in mission mode); False if out of range."""
    if not 0 <= seq < len(v.mission.items):
        return False
    v.mission_seq = seq
    v.guide.wp_hold_until = None
    if v.mode.behaviour == MISSION:
        mission_target(v)
    return True


def on_new_mission(v: Vehicle) -> None:
    """A new plan was uploaded or cleared: stop flying the old one, start from item 0."""
    if v.mode.behaviour == MISSION:
        v.enter_mode(v.flavour.mode(v.flavour.hold_mode))
    v.mission_seq = 0
    v.mission_state = M.MISSION_STATE_NOT_STARTED if v.mission.items else M.MISSION_STATE_NO_MISSION


def _item_local(v: Vehicle, item: Item) -> tuple[float | None, float | None, float | None]:
    """(n, e, d) an item asks for in this vehicle's frame; None keeps the current value."""
    fr = item.frame
    if fr == M.MAV_FRAME_LOCAL_NED:
        return item.x / 1e4, item.y / 1e4, item.z
    if fr in _GLOBAL_FRAMES:
        up = item.z - v.home_alt_m if fr in _AMSL_FRAMES else item.z
        if item.x == 0 and item.y == 0:
            return None, None, -up
        wn, we = geo.global_to_offset(v.env.origin, item.x / 1e7, item.y / 1e7)
        cs = v.env.cell_size_m
        return wn - v.start_cell[0] * cs, we - v.start_cell[1] * cs, -up
    return None, None, None


def mission_target(v: Vehicle) -> None:
    """Set the target for the current item; instantaneous items complete here."""
    items = v.mission.items
    while v.mission_seq < len(items):
        item = items[v.mission_seq]
        cmd = item.command
        if cmd in (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND):
            n, e, d = _item_local(v, item)
            n = v.n if n is None else n
            e = v.e if e is None else e
            if cmd == M.MAV_CMD_NAV_LAND:
                t = hold_at(n, e, 0.5)
                t.speed_down_mps = v.role("speed_land")
            else:
                t = hold_at(n, e, v.d if d is None else d)
            t.speed_xy_mps = v.speed_override_mps
            v.guide.target = t
            v.guide.taking_off = cmd == M.MAV_CMD_NAV_TAKEOFF
            return
        if cmd == M.MAV_CMD_DO_CHANGE_SPEED:
            if item.params[1] > 0:
                v.speed_override_mps = item.params[1]
        elif cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            _item_reached(v)
            v.mission_state = M.MISSION_STATE_COMPLETE
            v.enter_mode(v.flavour.mode(v.flavour.rtl_mode))
            v.mission_state = M.MISSION_STATE_COMPLETE
            return
        else:
            v.note(f"mission item {v.mission_seq}: cmd {cmd} skipped")
        _item_reached(v)
        v.mission_seq += 1
    _mission_complete(v)


def _item_reached(v: Vehicle) -> None:
    v.send(M.MAVLink_mission_item_reached_message(v.mission_seq))


def _mission_complete(v: Vehicle) -> None:
    v.mission_seq = max(0, len(v.mission.items) - 1)
    v.mission_state = M.MISSION_STATE_COMPLETE
    v.statustext(M.MAV_SEVERITY_INFO, "Mission finished")
    end = v.flavour.mission_end_mode
    if end is not None:
        v.enter_mode(v.flavour.mode(end))
        v.mission_state = M.MISSION_STATE_COMPLETE
    else:
        v.guide.target = hold_at(v.n, v.e, v.d if v.in_air else 0.0)


def progress(v: Vehicle, t_s: float) -> None:
    """Advance past the current item once reached (acceptance radius, hold time, touchdown)."""
    if v.mission_state != M.MISSION_STATE_ACTIVE or v.guide.target is None:
        return
    items = v.mission.items
    if v.mission_seq >= len(items):
        return
    item = items[v.mission_seq]
    tp = v.guide.target.pos
    if item.command == M.MAV_CMD_NAV_LAND:
        if not v.guide.touchdown:
            return
    else:
        radius = item.params[1] if item.params[1] > 0 else v.role("acceptance_m")
        dist = math.dist((v.n, v.e, v.d), (tp[0], tp[1], tp[2]))
        if dist > max(radius, ARRIVE_ALT_M):
            return
        if item.command == M.MAV_CMD_NAV_WAYPOINT and item.params[0] > 0:
            if v.guide.wp_hold_until is None:
                v.guide.wp_hold_until = t_s + item.params[0]
            if t_s < v.guide.wp_hold_until:
                return
    v.guide.wp_hold_until = None
    v.guide.taking_off = False
    _item_reached(v)
    v.mission_seq += 1
    mission_target(v)
