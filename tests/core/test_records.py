import json

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from swarmctl import records


def _packets(n: int) -> list[bytes]:
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    for i in range(n):
        msg = mav.local_position_ned_encode(i * 100, float(i), 2.0 * i, -1.5, 0.0, 0.0, 0.0)
        out.append(bytes(msg.pack(mav)))
    return out


def test_tlog_is_read_back_by_pymavlink(tmp_path):
    path = tmp_path / "flight.tlog"
    with records.TlogWriter(path) as tlog:
        for i, pkt in enumerate(_packets(5)):
            tlog.write(pkt, t_unix_s=1_700_000_000 + i)
    log = mavutil.mavlink_connection(str(path))
    xs = []
    while (msg := log.recv_match(type="LOCAL_POSITION_NED")) is not None:
        xs.append(msg.x)
        assert abs(msg._timestamp - (1_700_000_000 + len(xs) - 1)) < 1e-3
    assert xs == [0.0, 1.0, 2.0, 3.0, 4.0]


def test_truncated_tlog_stops_at_the_last_whole_record(tmp_path):
    path = tmp_path / "cut.tlog"
    with records.TlogWriter(path) as tlog:
        for pkt in _packets(4):
            tlog.write(pkt)
    data = path.read_bytes()
    path.write_bytes(data[:-5])
    scan = records.read_tlog(path)
    assert len(scan.records) == 3
    assert scan.stopped_at == scan.records[-1].offset + 8 + len(scan.records[-1].packet)
    assert "truncated" in scan.reason


def test_a_file_that_is_not_a_tlog_is_refused(tmp_path):
    path = tmp_path / "notes.tlog"
    path.write_text("these are not MAVLink packets at all\n")
    with pytest.raises(ValueError, match="not a MAVLink"):
        records.read_tlog(path)


def test_events_are_flushed_per_line_and_a_cut_tail_is_reported(tmp_path):
    path = tmp_path / "events.jsonl"
    log = records.EventLog(path)
    log.emit("takeoff", 1.0, uav="uav1", cell=(1, 2))
    log.emit("victim_found", 12.5, uav="uav1", cell=[3, 4], step=7)
    # flushed: visible before close
    lines = path.read_text().splitlines()
    assert [json.loads(x)["type"] for x in lines] == ["takeoff", "victim_found"]
    log.close()
    path.write_text(path.read_text() + '{"t": 3, "ty')
    scan = records.read_events(path)
    assert [e["type"] for e in scan.events] == ["takeoff", "victim_found"]
    assert scan.events[0]["cell"] == [1, 2]
    assert scan.stopped_at_line == 3 and "truncated" in scan.reason
    assert [e["step"] for e in records.iter_events(scan, "victim_found")] == [7]
