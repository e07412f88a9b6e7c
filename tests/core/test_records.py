import json

import numpy as np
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


def test_tlog_records_are_written_in_batches_bounded_in_time_and_size(tmp_path, monkeypatch):
    """Pending records reach the file once TLOG_FLUSH_S has passed since the oldest (at the
    next write), once 64 KiB are pending, and at close; never one system call per packet."""
    now = [1000.0]
    monkeypatch.setattr(records.time, "monotonic", lambda: now[0])
    path = tmp_path / "batched.tlog"
    tlog = records.TlogWriter(path)
    packets = _packets(3)
    tlog.write(packets[0])
    tlog.write(packets[1])
    assert path.stat().st_size == 0
    now[0] += records.TLOG_FLUSH_S
    tlog.write(packets[2])
    assert len(records.read_tlog(path).records) == 3
    big = bytes(_packets(1)[0])
    for _ in range((1 << 16) // (8 + len(big)) + 1):
        tlog.write(big)
    assert path.stat().st_size > 1 << 16
    tlog.write(packets[0])
    tlog.close()
    assert len(records.read_tlog(path).records) == tlog.packets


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


def _mixed_tlog(path, n: int) -> list[bytes]:
    """``n`` packets of a vehicle (heartbeats, positions, 158-byte range scans), MAVLink 2 and
    1, written 20 ms apart through TlogWriter; returns the packets in order (each one unique:
    ``i`` is in every payload)."""
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    mav1 = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    mav1.WIRE_PROTOCOL_VERSION = "1.0"
    packets = []
    for i in range(n):
        kind = i % 4
        if kind == 0:
            msg = mav.heartbeat_encode(2, 12, 129, i, 4)
        elif kind == 1:
            msg = mav.local_position_ned_encode(i, i * 0.1, -i * 0.2, -1.5, 0.5, 0.0, 0.0)
        elif kind == 2:
            dists = [(i * 7 + k) % 600 + 20 for k in range(72)]
            msg = mav.obstacle_distance_encode(i, 0, dists, 5, 10, 400, 5.0, 2.5, 12)
        else:
            msg = mav1.sys_status_encode(0, 0, 0, 500, 12000, -1, 80 - i % 50, i, 0, 0, 0, 0, 0)
        packets.append(bytes(msg.pack(mav1 if kind == 3 else mav)))
    with records.TlogWriter(path) as tlog:
        for i, pkt in enumerate(packets):
            tlog.write(pkt, t_unix_s=1_750_000_000 + 0.02 * i)
    return packets


@pytest.mark.parametrize("mode", ["inserted", "overwritten"])
def test_garbage_every_2_kb_is_skipped_and_nearly_every_packet_recovered(tmp_path, mode):
    path = tmp_path / "flight.tlog"
    packets = _mixed_tlog(path, 8000)
    data = path.read_bytes()
    rng = np.random.default_rng(5)
    out, places = bytearray(), 0
    for start in range(0, len(data), 2048):
        chunk = data[start : start + 2048]
        if start:
            garbage = rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
            places += 1
            chunk = garbage + (chunk[len(garbage) :] if mode == "overwritten" else chunk)
        out += chunk
    path.write_bytes(bytes(out))
    scan = records.read_tlog(path)
    # every packet read whole is one that was written, in the written order; garbage costs at
    # most the packet it lands in and the one it cuts into
    where = {p: i for i, p in enumerate(packets)}
    whole = [where[r.packet] for r in scan.records if r.packet in where]
    assert whole == sorted(set(whole))
    assert len(whole) >= len(packets) - 2 * places
    assert len(whole) / len(packets) > 0.93  # measured: 96.3 % inserted, 94.7 % overwritten
    # an overwritten payload inside an intact frame is kept, and its checksum says it is broken
    broken = [r for r in scan.records if r.packet not in where]
    assert not any(records._checksum_ok(r.packet) for r in broken)
    assert 1 <= len(scan.skipped) <= places and scan.stopped_at is None
    assert scan.skipped_bytes >= (places if mode == "inserted" else 0)


def test_a_record_with_a_bad_checksum_is_skipped_without_losing_its_neighbours(tmp_path):
    path = tmp_path / "flight.tlog"
    packets = _mixed_tlog(path, 40)
    scan = records.read_tlog(path)
    victim = scan.records[10]
    data = bytearray(path.read_bytes())
    data[victim.offset + 8 + 1] = 0xFF  # its length byte: the next frame no longer lines up
    path.write_bytes(bytes(data))
    scan = records.read_tlog(path)
    assert [r.packet for r in scan.records] == packets[:10] + packets[11:]
    assert scan.skipped == [(victim.offset, 8 + len(packets[10]))]


def test_a_garbage_tail_is_skipped_to_the_end_and_reported(tmp_path):
    path = tmp_path / "flight.tlog"
    packets = _mixed_tlog(path, 20)
    whole = path.stat().st_size
    path.write_bytes(path.read_bytes() + b"\x00" * 300)
    scan = records.read_tlog(path)
    assert len(scan.records) == len(packets)
    assert scan.stopped_at == whole and scan.skipped == [(whole, 300)]


def test_a_broken_event_line_keeps_every_later_event(tmp_path):
    path = tmp_path / "events.jsonl"
    with records.EventLog(path) as log:
        for step in range(6):
            log.emit("arrived", float(step), uav="uav1", cell=[1, step], step=step)
        log.emit("victim_found", 6.0, uav="uav1", cell=[1, 5], step=5)
    lines = path.read_text().splitlines(keepends=True)
    lines[2] = lines[2][:17] + "\x00garbage\n"  # a line torn and overwritten
    lines.insert(4, "[1, 2, 3]\n")  # JSON, but not an event
    path.write_text("".join(lines))
    scan = records.read_events(path)
    assert [e.get("step") for e in scan.events] == [0, 1, 3, 4, 5, 5]
    assert scan.events[-1]["type"] == "victim_found"
    assert scan.skipped == [(3, "line is not JSON"), (5, "line is not an event object")]
    assert scan.stopped_at_line is None
