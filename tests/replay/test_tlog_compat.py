"""Our tlogs are what pymavlink's own readers expect: mavutil's log reader and mavlogdump.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest
from pymavlink import mavutil

from swarmctl.debrief import flightlog


def _mavlogdump() -> Path:
    """The mavlogdump.py installed with pymavlink (console script beside the interpreter)."""
    script = Path(sys.executable).parent / "mavlogdump.py"
    if not script.is_file():
        pytest.skip("mavlogdump.py is not installed beside this interpreter")
    return script


def test_mavutil_log_reader_reads_every_packet_with_our_stamps(shared_flight):
    conn = mavutil.mavlink_connection(str(shared_flight.tlog))
    counts: Counter[str] = Counter()
    stamps = []
    for _ in range(10 * len(shared_flight.offsets)):  # bounded: the log is finite
        msg = conn.recv_match()
        if msg is None:
            break
        if msg.get_type() != "BAD_DATA":
            counts[msg.get_type()] += 1
            stamps.append(msg._timestamp)
    assert counts == shared_flight.counts
    assert stamps == sorted(stamps)
    ours = [p.t_unix_s for p in flightlog.load_flight(shared_flight.folder).packets]
    assert stamps == pytest.approx(ours, abs=1e-6)


def test_mavlogdump_counts_match_what_was_written(shared_flight):
    env = {**os.environ, "MAVLINK20": "1"}
    proc = subprocess.run(
        [sys.executable, str(_mavlogdump()), "--format", "json", str(shared_flight.tlog)],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
        check=True,
    )
    counts: Counter[str] = Counter()
    for line in proc.stdout.splitlines():
        if line.strip():
            counts[json.loads(line)["meta"]["type"]] += 1
    assert counts == shared_flight.counts
