"""``benchmarks/link_gaps.py`` reads the silences, the clock rate and the missing messages a
flight record holds."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from benchmarks.link_gaps import silences
from swarmctl.records import TlogWriter


def _pack(mav: mavlink.MAVLink, msg: mavlink.MAVLink_message) -> bytes:
    """One frame with the sender's next sequence number (``pack`` alone does not count)."""
    frame = msg.pack(mav)
    mav.seq = (mav.seq + 1) % 256
    return frame


def _record(path, frames: list[tuple[float, bytes]]) -> None:
    with TlogWriter(path) as tlog:
        for wall, frame in frames:
            tlog.write(frame, wall)


def test_the_longest_heartbeat_gap_the_position_gap_and_the_clock_rate(tmp_path):
    autopilot = mavlink.MAVLink(None, 7, 1)
    frames = []
    for i in range(81):  # 8 wall seconds of positions at 10 Hz, the clock running at 3x
        wall = 100.0 + i / 10
        msg = autopilot.local_position_ned_encode(int(i * 300), 0, 0, 0, 0, 0, 0)
        frames.append((wall, _pack(autopilot, msg)))
        if i in (0, 5, 40):  # heartbeats 0.5 s, then 3.5 s apart
            hb = autopilot.heartbeat_encode(2, 12, 0, 0, 4)
            frames.append((wall, _pack(autopilot, hb)))
    _record(tmp_path / "flight.tlog", frames)
    found = silences(tmp_path / "flight.tlog")
    assert max(found.gaps[7]["HEARTBEAT"]) == pytest.approx(3.5, abs=1e-3)
    assert max(found.gaps[7]["LOCAL_POSITION_NED"]) == pytest.approx(0.1, abs=1e-3)
    assert found.rates[7] and all(r == pytest.approx(3.0, rel=1e-3) for r in found.rates[7])
    assert found.missing[7] == 0


def test_messages_lost_on_the_way_are_counted_by_sequence(tmp_path):
    autopilot = mavlink.MAVLink(None, 4, 1)
    frames = []
    for i in range(300):  # every third message never reached the record; 300 wraps the seq
        frame = _pack(autopilot, autopilot.local_position_ned_encode(i * 100, 0, 0, 0, 0, 0, 0))
        if i % 3 != 1:
            frames.append((10.0 + i / 10, frame))
    _record(tmp_path / "flight.tlog", frames)
    assert silences(tmp_path / "flight.tlog").missing[4] == 100
