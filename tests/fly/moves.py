"""Reading a flight's moves back from its tlog: how far each UAV flew past its targets."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

GCS_SYSID = 255
AUTOPILOT_COMPID = 1
_MAX_MESSAGES = 5_000_000


@dataclass
class _Move:
    target: tuple[float, float]
    unit: tuple[float, float] | None  # direction from the previous target; None: first target
    open: bool = True  # False once a command (mode change, land) was sent to the vehicle


def max_overshoot_m(tlog: Path) -> dict[int, float]:
    """Per system id: the largest distance past a setpoint's position along its move direction
    (from the previous setpoint's position), over the LOCAL_POSITION_NED samples received while
    that setpoint was the latest and the vehicle flew by setpoints (until the next command we
    sent it, e.g. a land-mode switch, which holds where the vehicle is)."""
    log = mavutil.mavlink_connection(str(tlog))
    moves: dict[int, _Move] = {}
    worst: dict[int, float] = {}
    for _ in range(_MAX_MESSAGES):
        msg = log.recv_match()
        if msg is None:
            break
        kind = msg.get_type()
        if msg.get_srcSystem() == GCS_SYSID:
            sysid = getattr(msg, "target_system", None)
            move = moves.get(sysid)
            if kind == "SET_POSITION_TARGET_LOCAL_NED":
                target = (msg.x, msg.y)
                if move is None or math.dist(move.target, target) > 1e-6:
                    unit = None
                    if move is not None:
                        d = (target[0] - move.target[0], target[1] - move.target[1])
                        unit = (d[0] / math.hypot(*d), d[1] / math.hypot(*d))
                    moves[sysid] = _Move(target, unit)
            elif kind in ("COMMAND_LONG", "COMMAND_INT") and move is not None:
                move.open = False
        elif kind == "LOCAL_POSITION_NED" and msg.get_srcComponent() == AUTOPILOT_COMPID:
            sysid = msg.get_srcSystem()
            move = moves.get(sysid)
            if move is None or move.unit is None or not move.open:
                continue
            past = (msg.x - move.target[0]) * move.unit[0] + (msg.y - move.target[1]) * move.unit[1]
            worst[sysid] = max(worst.get(sysid, -math.inf), past)
    return worst
