"""The MAVLink mission protocol on the vehicle side, and the stored mission.

Upload: MISSION_COUNT -> MISSION_REQUEST_INT (retried) -> MISSION_ITEM_INT ... -> MISSION_ACK.
Download: MISSION_REQUEST_LIST -> MISSION_COUNT, MISSION_REQUEST_INT -> MISSION_ITEM_INT.
The float MISSION_REQUEST is answered MISSION_ACK UNSUPPORTED, as measured on the real ones.
Only the plain mission type is stored; fence and rally report empty and refuse uploads.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as M

Src = tuple[int, int]
#: items the vehicle flies to (mission_exec): their x, y, z must be finite
POSITION_COMMANDS = frozenset({M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF})
MISSION = M.MAV_MISSION_TYPE_MISSION


@dataclass(frozen=True)
class Item:
    """One stored mission item, as MISSION_ITEM_INT carries it (x, y scaled integers)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    params: tuple[float, float, float, float]
    x: int
    y: int
    z: float

    def message(self, target: Src) -> M.MAVLink_mission_item_int_message:
        return M.MAVLink_mission_item_int_message(
            target[0],
            target[1],
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            *self.params,
            self.x,
            self.y,
            self.z,
            MISSION,
        )


_FLOAT_FRAMES_SCALED = (
    M.MAV_FRAME_GLOBAL,
    M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    M.MAV_FRAME_GLOBAL_TERRAIN_ALT,
)


def item_from(msg: M.MAVLink_message) -> Item:
    """An Item from MISSION_ITEM_INT or the float MISSION_ITEM (global x/y scaled by 1e7,
    local by 1e4, like the INT message)."""
    params = (msg.param1, msg.param2, msg.param3, msg.param4)
    if msg.get_type() == "MISSION_ITEM_INT":
        x, y = msg.x, msg.y
    else:
        scale = 1e7 if msg.frame in _FLOAT_FRAMES_SCALED else 1e4
        # items without a position (DO_*) may carry NaN there, as MAVSDK sends them
        x, y = (int(round(c * scale)) if math.isfinite(c) else 0 for c in (msg.x, msg.y))
    return Item(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, params, x, y, msg.z)


@dataclass
class MissionProtocolParams:
    """Vehicle-side timing of an upload (simulated seconds)."""

    retry_s: float = 1.0
    retries: int = 5


class MissionProtocol:
    """Answers mission messages for one vehicle; ``items`` is the stored mission."""

    def __init__(
        self,
        send: Callable[[M.MAVLink_message], None],
        on_new_mission: Callable[[], None],
        note: Callable[[str], None],
        params: MissionProtocolParams | None = None,
    ) -> None:
        self.items: list[Item] = []
        self._send = send
        self._on_new = on_new_mission
        self._note = note
        self.params = params or MissionProtocolParams()
        self._up: dict | None = None  # partner, count, items, next, deadline, tries
        self._last_upload: tuple[Src, int] | None = None

    def handle(self, msg: M.MAVLink_message, src: Src, t_s: float) -> None:
        kind = msg.get_type()
        mtype = getattr(msg, "mission_type", MISSION)
        if kind == "MISSION_COUNT":
            self._begin_upload(msg.count, mtype, src, t_s)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(msg, src, t_s)
        elif kind == "MISSION_REQUEST_LIST":
            n = len(self.items) if mtype == MISSION else 0
            self._send(M.MAVLink_mission_count_message(src[0], src[1], n, mtype))
        elif kind == "MISSION_REQUEST_INT":
            if mtype == MISSION and 0 <= msg.seq < len(self.items):
                self._send(self.items[msg.seq].message(src))
            else:
                self._ack(src, M.MAV_MISSION_INVALID_SEQUENCE, mtype)
        elif kind == "MISSION_REQUEST":
            self._ack(src, M.MAV_MISSION_UNSUPPORTED, mtype)
        elif kind == "MISSION_CLEAR_ALL":
            if mtype in (MISSION, M.MAV_MISSION_TYPE_ALL):
                self.items = []
                self._up = None
                self._on_new()
            self._ack(src, M.MAV_MISSION_ACCEPTED, mtype)

    def tick(self, t_s: float) -> None:
        """Retry an upload request that got no item; give up after the retries."""
        up = self._up
        if up is None or t_s < up["deadline"]:
            return
        if up["tries"] >= self.params.retries:
            self._note("mission upload timed out")
            self._ack(up["partner"], M.MAV_MISSION_OPERATION_CANCELLED, MISSION)
            self._up = None
            return
        up["tries"] += 1
        self._request(t_s)

    def _ack(self, dst: Src, result: int, mtype: int) -> None:
        self._send(M.MAVLink_mission_ack_message(dst[0], dst[1], result, mtype))

    def _begin_upload(self, count: int, mtype: int, src: Src, t_s: float) -> None:
        if mtype != MISSION:
            self._ack(src, M.MAV_MISSION_UNSUPPORTED, mtype)
            return
        if count == 0:
            self.items = []
            self._up = None
            self._on_new()
            self._ack(src, M.MAV_MISSION_ACCEPTED, mtype)
            return
        self._up = {"partner": src, "count": count, "items": [], "tries": 0, "deadline": 0.0}
        self._request(t_s)

    def _request(self, t_s: float) -> None:
        up = self._up
        assert up is not None
        partner = up["partner"]
        self._send(
            M.MAVLink_mission_request_int_message(partner[0], partner[1], len(up["items"]), MISSION)
        )
        up["deadline"] = t_s + self.params.retry_s

    def _item(self, msg: M.MAVLink_message, src: Src, t_s: float) -> None:
        up = self._up
        if msg.command in POSITION_COMMANDS and not all(
            math.isfinite(c) for c in (msg.x, msg.y, msg.z)
        ):
            # a position that cannot be flown: refused, the transfer ends (mock's choice of
            # MAV_MISSION_INVALID; both autopilots refuse invalid items with a MISSION_ACK)
            self._ack(src, M.MAV_MISSION_INVALID, MISSION)
            self._up = None
            return
        if up is None:
            # our final ACK was lost: the partner resends the last item
            if self._last_upload == (src, msg.seq + 1):
                self._ack(src, M.MAV_MISSION_ACCEPTED, MISSION)
            return
        if src != up["partner"]:
            self._ack(src, M.MAV_MISSION_DENIED, MISSION)
            return
        if msg.seq != len(up["items"]):
            self._request(t_s)  # duplicate or out of order: ask again for the one we need
            return
        up["items"].append(item_from(msg))
        up["tries"] = 0
        if len(up["items"]) < up["count"]:
            self._request(t_s)
            return
        self.items = up["items"]
        self._up = None
        self._last_upload = (src, len(self.items))
        self._ack(src, M.MAV_MISSION_ACCEPTED, MISSION)
        self._on_new()
