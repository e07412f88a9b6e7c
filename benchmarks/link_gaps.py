"""The longest silences in a flight's tlog, per system: between its HEARTBEATs, between its
LOCAL_POSITION_NED, and between any two of its messages (wall time of the controller's record);
and how fast its clock ran (LOCAL_POSITION_NED ``time_boot_ms`` per wall second, over 2 s windows).

Why the controller judges a link by everything it hears (docs/fly.md, Link loss): on a loaded
machine PX4 SIH paused its heartbeats for far longer than its telemetry.

    python benchmarks/link_gaps.py logs/<flight>/flight.tlog
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict
from pathlib import Path

from pymavlink import mavutil

#: the ground station's own system id: its setpoints are in the record too
GCS_SYSID = 255
#: wall seconds over which the vehicle clock's rate is measured
RATE_WINDOW_S = 2.0


def silences(tlog: Path) -> tuple[dict[int, dict[str, list[float]]], dict[int, list[float]]]:
    """Per system id: the gaps (s) between consecutive HEARTBEATs, positions and messages;
    and its clock's rate (vehicle s per wall s) per window."""
    last: dict[tuple[int, str], float] = {}
    gaps: dict[int, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    rates: dict[int, list[float]] = defaultdict(list)
    window: dict[int, tuple[float, float]] = {}  # wall, vehicle time at its start
    log = mavutil.mavlink_connection(str(tlog))
    while (msg := log.recv_match()) is not None:
        sysid = msg.get_srcSystem()
        if sysid in (0, GCS_SYSID) or msg.get_srcComponent() != 1:
            continue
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
    return gaps, rates


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("tlog", type=Path)
    args = parser.parse_args()
    gaps, rates = silences(args.tlog)
    print(
        "| system | messages | longest gap: HEARTBEAT | LOCAL_POSITION_NED | any message "
        "| clock rate: min, median, max |"
    )
    print("|---|---|---|---|---|---|")
    for sysid, by_kind in sorted(gaps.items()):

        def worst(kind: str, by_kind: dict[str, list[float]] = by_kind) -> str:
            g = by_kind.get(kind)
            return f"{max(g):.2f} s (median {statistics.median(g):.2f})" if g else "-"

        count = len(by_kind["any"]) + 1
        r = rates.get(sysid)
        rate = f"{min(r):.1f}, {statistics.median(r):.1f}, {max(r):.1f}" if r else "-"
        print(
            f"| {sysid} | {count} | {worst('HEARTBEAT')} | {worst('LOCAL_POSITION_NED')} "
            f"| {worst('any')} | {rate} |"
        )


if __name__ == "__main__":
    main()
