"""The forged-traffic drill's attacker: another local socket that sends MAVLink claiming the
vehicles' system ids, to the very ports the controller listens on (as issue 10 found them:
HEARTBEAT disarmed, LOCAL_POSITION_NED far away or NaN, OBSTACLE_DISTANCE from the perception
component, COMMAND_ACK, SYS_STATUS with 0 % battery), and plain garbage.

It learns the ports as an attacker on the network would see the traffic, here from the
record's ``vehicle`` events, and starts once the search has begun. It runs in a thread (the
flight owns the event loop), bounded in frames and wall time, and keeps every frame it sent so
the audit can tell them from the vehicles' own.
"""

from __future__ import annotations

import socket
import threading
import time
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from swarmctl import events as ev
from swarmctl.records import read_events

#: at most this many forged frames, this many wall seconds, one round every ROUND_S
MAX_FRAMES = 6000
MAX_WALL_S = 60.0
ROUND_S = 0.01
#: how the perception companion and the autopilot are addressed (docs/architecture.md)
PERCEPTION_COMPID = 191
AUTOPILOT_COMPID = 1
_GARBAGE = bytes(range(256))


class Forger:
    """Forges traffic at the controller of the flight recorded in ``logs`` (``with`` runs it)."""

    def __init__(self, logs: Path, seed: int = 0) -> None:
        self.logs = logs
        self.sent: set[bytes] = set()
        self.frames = 0
        self.targets: dict[int, int] = {}  # sysid -> the controller's port for it
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="forger", daemon=True)
        self._seq = seed

    def __enter__(self) -> Forger:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(MAX_WALL_S)

    def _run(self) -> None:
        deadline = time.monotonic() + MAX_WALL_S
        while not self._stop.is_set() and time.monotonic() < deadline and not self.targets:
            self.targets = self._ports_once_searching()
            self._stop.wait(0.02)
        if not self.targets:
            return
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            senders = {
                sysid: mavlink.MAVLink(None, sysid, AUTOPILOT_COMPID) for sysid in self.targets
            }
            while (
                not self._stop.is_set() and time.monotonic() < deadline and self.frames < MAX_FRAMES
            ):
                for sysid, port in self.targets.items():
                    for frame in self._round(senders[sysid], sysid):
                        sock.sendto(frame, ("127.0.0.1", port))
                        self.frames += 1
                self._stop.wait(ROUND_S)

    def _ports_once_searching(self) -> dict[int, int]:
        """The controller's port per vehicle, once the record shows the search running."""
        found = list(self.logs.glob("*/events.jsonl"))
        if not found:
            return {}
        events = read_events(found[0]).events
        if not any(e["type"] == ev.Arrived.TYPE and e.get("step", 0) >= 1 for e in events):
            return {}
        ports = {}
        for e in events:
            if e["type"] == ev.VehicleSeen.TYPE and str(e.get("endpoint", "")).startswith("udpin:"):
                ports[int(e["sysid"])] = int(str(e["endpoint"]).rsplit(":", 1)[1])
        return ports

    def _round(self, mav: mavlink.MAVLink, sysid: int) -> list[bytes]:
        """One round of forged frames claiming ``sysid``, and a little garbage."""
        self._seq += 1
        nan = float("nan")
        far = 500.0 if self._seq % 2 else nan
        messages: list[tuple[int, mavlink.MAVLink_message]] = [
            (AUTOPILOT_COMPID, mav.heartbeat_encode(2, 12, 0, 0, 3)),  # PX4 quad, disarmed
            (AUTOPILOT_COMPID, mav.local_position_ned_encode(10**6, far, far, -1.5, 0, 0, 0)),
            (AUTOPILOT_COMPID, mav.sys_status_encode(0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0, 0)),
            (AUTOPILOT_COMPID, mav.command_ack_encode(176, 0)),
            (
                PERCEPTION_COMPID,
                mav.obstacle_distance_encode(10**6, 0, [10] * 72, 5, 10, 200, 5.0, 0.0, 12),
            ),
        ]
        out = []
        for compid, msg in messages:
            mav.srcComponent = compid
            frame = bytes(msg.pack(mav))
            self.sent.add(frame)
            out.append(frame)
        start = self._seq % len(_GARBAGE)
        garbage = (_GARBAGE[start:] + _GARBAGE[:start])[: 16 + self._seq % 48]
        self.sent.add(garbage)
        out.append(garbage)
        return out
