"""How far each UAV flew past its targets, read back from a flight's tlog.

A setpoint's velocity feed-forward adds to the autopilot's position loop, so a UAV can settle
past the cell centre it was sent to; the arrival tolerance (0.3 m) bounds what is safe between
tunnel walls. The distance past a target is taken along the move's direction (from the
previous target), over the positions the vehicle reported while that setpoint was the latest
and the vehicle flew by setpoints: a command sent to it (a land-mode switch) ends the move,
since the autopilot then holds or descends where it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from swarmctl.debrief.flightlog import decode_records
from swarmctl.records import read_tlog

GCS_SYSID = 255
AUTOPILOT_COMPID = 1


@dataclass
class _Move:
    target: tuple[float, float]
    unit: tuple[float, float] | None  # direction from the previous target; None: first target
    open: bool = True  # False once a command (mode change, land) was sent to the vehicle


def max_overshoot_m(tlog: Path) -> dict[int, float]:
    """Per system id, the largest distance past a setpoint's position along its move (m)."""
    packets, _ = decode_records(read_tlog(tlog).records)
    moves: dict[int, _Move] = {}
    worst: dict[int, float] = {}
    for p in packets:
        msg = p.msg
        if msg is None:
            continue
        kind = msg.get_type()
        if p.sysid == GCS_SYSID:
            sysid = getattr(msg, "target_system", None)
            move = moves.get(sysid) if sysid is not None else None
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
        elif kind == "LOCAL_POSITION_NED" and p.compid == AUTOPILOT_COMPID:
            move = moves.get(p.sysid)
            if move is None or move.unit is None or not move.open:
                continue
            past = (msg.x - move.target[0]) * move.unit[0] + (msg.y - move.target[1]) * move.unit[1]
            worst[p.sysid] = max(worst.get(p.sysid, -math.inf), past)
    return worst
