"""The longest silences in a flight's tlog, per system: between its HEARTBEATs, between its
LOCAL_POSITION_NED, and between any two of its messages (wall time of the controller's record);
how fast its clock ran (LOCAL_POSITION_NED ``time_boot_ms`` per wall second, over 2 s windows);
and how many of its messages never reached the record (gaps in its MAVLink sequence numbers).

Why the controller judges a link by everything it hears (docs/fly.md, Link loss): on a loaded
machine PX4 SIH paused its heartbeats for far longer than its telemetry.

    python benchmarks/link_gaps.py logs/<flight>/flight.tlog
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from pymavlink import mavutil

#: the ground station's own system id: its setpoints are in the record too
GCS_SYSID = 255
#: wall seconds over which the vehicle clock's rate is measured
RATE_WINDOW_S = 2.0


@dataclass
class Silences:
    """Per system id: the gaps (s) between consecutive HEARTBEATs, positions and messages,
    its clock's rate (vehicle s per wall s) per window, and its messages missing by sequence."""

    gaps: dict[int, dict[str, list[float]]]
    rates: dict[int, list[float]]
    missing: dict[int, int]


def silences(tlog: Path) -> Silences:
    """Read ``tlog`` (the autopilot component 1 of every system but the ground station)."""
    last: dict[tuple[int, str], float] = {}
    gaps: dict[int, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    rates: dict[int, list[float]] = defaultdict(list)
    window: dict[int, tuple[float, float]] = {}  # wall, vehicle time at its start
    seq: dict[int, int] = {}
    missing: dict[int, int] = defaultdict(int)
    log = mavutil.mavlink_connection(str(tlog))
    while (msg := log.recv_match()) is not None:
        sysid = msg.get_srcSystem()
        if sysid in (0, GCS_SYSID) or msg.get_srcComponent() != 1:
            continue
        if sysid in seq:
            missing[sysid] += (msg.get_seq() - seq[sysid] - 1) % 256
        seq[sysid] = msg.get_seq()
        if msg.get_type() == "LOCAL_POSITION_NED":
            wall, boot = msg._timestamp, msg.time_boot_ms / 1000.0
            start = window.setdefault(sysid, (wall, boot))
            if wall - start[0] >= RATE_WINDOW_S:
                rates[sysid].append((boot - start[1]) / (wall - start[0]))
                window[sysid] = (wall, boot)
        kinds = ["any"] + [k for k in ("HEARTBEAT", "LOCAL_POSITION_NED") if k == msg.get_type()]
        for kind in kinds:
            then = last.get((sysid, kind))
            if then is not None:
                gaps[sysid][kind].append(msg._timestamp - then)
            last[(sysid, kind)] = msg._timestamp
    return Silences(gaps, rates, missing)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tlog", type=Path)
    args = parser.parse_args()
    found = silences(args.tlog)
    print(
        "| system | messages | missing (sequence) | longest gap: HEARTBEAT | LOCAL_POSITION_NED "
        "| any message | clock rate: min, median, max |"
    )
    print("|---|---|---|---|---|---|---|")
    for sysid, by_kind in sorted(found.gaps.items()):

        def worst(kind: str, by_kind: dict[str, list[float]] = by_kind) -> str:
            g = by_kind.get(kind)
            return f"{max(g):.2f} s (median {statistics.median(g):.2f})" if g else "-"

        count = len(by_kind["any"]) + 1
        r = found.rates.get(sysid)
        rate = f"{min(r):.1f}, {statistics.median(r):.1f}, {max(r):.1f}" if r else "-"
        print(
            f"| {sysid} | {count} | {found.missing[sysid]} | {worst('HEARTBEAT')} "
            f"| {worst('LOCAL_POSITION_NED')} "
            f"| {worst('any')} | {rate} |"
        )


if __name__ == "__main__":
    main()
