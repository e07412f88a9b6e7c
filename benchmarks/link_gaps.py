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

from swarmctl.debrief.flightlog import decode_records
from swarmctl.records import read_tlog

#: the ground station's own system id: its setpoints are in the record too
GCS_SYSID = 255
MAVLINK2 = 0xFD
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
    """Read ``tlog`` as the debrief does (``swarmctl.records.read_tlog``: garbage skipped, a
    cut-off tail tolerated): the autopilot component 1 of every system but the ground station."""
    last: dict[tuple[int, str], float] = {}
    gaps: dict[int, dict[str, list[float]]] = defaultdict(lambda: defaultdict(list))
    rates: dict[int, list[float]] = defaultdict(list)
    window: dict[int, tuple[float, float]] = {}  # wall, vehicle time at its start
    seq: dict[int, int] = {}
    missing: dict[int, int] = defaultdict(int)
    packets, _ = decode_records(read_tlog(tlog).records)
    for p in packets:
        msg, sysid, wall = p.msg, p.sysid, p.t_unix_s
        if msg is None or sysid in (0, GCS_SYSID) or p.compid != 1:
            continue
        number = p.raw[4] if p.raw[0] == MAVLINK2 else p.raw[2]  # from the header: pymavlink
        if sysid in seq:  # gives a message id it does not know sequence 0
            missing[sysid] += (number - seq[sysid] - 1) % 256
        seq[sysid] = number
        kind = msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            boot = msg.time_boot_ms / 1000.0
            start = window.setdefault(sysid, (wall, boot))
            if wall - start[0] >= RATE_WINDOW_S:
                rates[sysid].append((boot - start[1]) / (wall - start[0]))
                window[sysid] = (wall, boot)
        for key in ("any", kind) if kind in ("HEARTBEAT", "LOCAL_POSITION_NED") else ("any",):
            then = last.get((sysid, key))
            if then is not None:
                gaps[sysid][key].append(wall - then)
            last[(sysid, key)] = wall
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
