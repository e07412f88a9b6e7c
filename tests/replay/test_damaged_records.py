"""Replaying damaged records through ``swarmctl replay``: garbage inside the tlog and broken
event lines are skipped and counted, and a record cut mid-flight is said to be cut off, with
where (the last event's and the last packet's mission time)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from swarmctl.debrief import flightlog
from swarmctl.records import read_tlog
from tests.replay.flightgen import PATHS, VICTIMS, build_flight


def _replay_json(replay_cli, folder) -> tuple[dict, str]:
    code, out, err = replay_cli(str(folder), "--json", "--no-figures")
    assert code == 0, err
    return json.loads(out), err


def test_a_whole_flight_is_not_cut_off_and_nothing_is_skipped(shared_flight, replay_cli, tmp_path):
    code, out, err = replay_cli(
        str(shared_flight.folder), "--json", "--no-figures", "--out", str(tmp_path)
    )
    assert code == 0 and err == ""
    records = json.loads(out)["records"]
    assert records["cut_off"] is None
    assert records["skipped"] == {"tlog_bytes": 0, "tlog_places": 0, "event_lines": 0}


def test_garbage_every_2_kb_of_the_tlog_is_skipped_and_the_debrief_stays_whole(
    tmp_path, replay_cli
):
    flight = build_flight(tmp_path / "garbled")
    data = flight.tlog.read_bytes()
    rng = np.random.default_rng(11)
    out, places = bytearray(), 0
    for start in range(0, len(data), 2048):
        if start:
            out += rng.integers(0, 256, int(rng.integers(8, 48)), dtype=np.uint8).tobytes()
            places += 1
        out += data[start : start + 2048]
    flight.tlog.write_bytes(bytes(out))
    doc, err = _replay_json(replay_cli, flight.folder)
    skipped = doc["records"]["skipped"]
    assert 1 <= skipped["tlog_places"] <= places and skipped["tlog_bytes"] > 0
    assert doc["totals"]["packets"] >= len(flight.offsets) - places  # one packet per insertion
    note = next(n for n in doc["records"]["notes"] if "unreadable bytes" in n)
    assert note.startswith(f"flight.tlog: skipped {skipped['tlog_bytes']} unreadable bytes in ")
    assert "skipped" in err and "unreadable bytes" in err
    # the vehicles' tracks still end where they ended
    assert {u["uav"]: u["final_cell"] for u in doc["uavs"]} == {
        u: list(p[-1]) for u, p in PATHS.items()
    }
    assert doc["records"]["cut_off"] is None


def test_one_broken_event_line_keeps_every_later_event(tmp_path, replay_cli):
    flight = build_flight(tmp_path / "broken-line")
    lines = flight.events.read_text().splitlines(keepends=True)
    first_victim = next(i for i, line in enumerate(lines) if '"victim_found"' in line)
    broken = first_victim - 2
    lines[broken] = lines[broken][: len(lines[broken]) // 2] + "\n"  # torn in the middle
    flight.events.write_text("".join(lines))
    doc, err = _replay_json(replay_cli, flight.folder)
    assert doc["records"]["skipped"]["event_lines"] == 1
    assert doc["totals"]["victims_found"] == 2
    assert doc["totals"]["end_reason"] == "max_steps"
    assert sorted(tuple(c) for c in doc["victims"]) == sorted(VICTIMS)
    found = [e for e in doc["timeline"] if e["kind"] == "victim_found"]
    assert len(found) == 2
    assert (
        f"events.jsonl: skipped 1 broken line (line {broken + 1}: line is not JSON); "
        "the events after them are kept"
    ) in doc["records"]["notes"]
    assert "skipped 1 broken line" in err
    read = flightlog.load_flight(flight.folder).events
    assert len(read) == len(lines) - 1


@pytest.mark.parametrize("after", ["victim_found", "coverage"])
def test_a_record_cut_mid_flight_says_it_was_cut_off_and_where(tmp_path, replay_cli, after):
    """As kill -9 leaves it: both files whole up to a moment mid-flight, no mission_end, no
    report (fly writes each record whole and flushed)."""
    flight = build_flight(tmp_path / "killed")
    events = [json.loads(line) for line in flight.events.read_text().splitlines()]
    last = next(i for i, e in enumerate(events) if e["type"] == after)
    kept = events[: last + 1]
    flight.events.write_text("".join(json.dumps(e) + "\n" for e in kept))
    cut_wall = kept[-1]["wall"] + 0.3
    scan = read_tlog(flight.tlog)
    whole = [r for r in scan.records if r.t_unix_s <= cut_wall]
    flight.tlog.write_bytes(
        flight.tlog.read_bytes()[: whole[-1].offset + 8 + len(whole[-1].packet)]
    )
    flight.report.unlink()

    doc, err = _replay_json(replay_cli, flight.folder)
    cut = doc["records"]["cut_off"]
    clock = flightlog.fit_clock(kept, flightlog.load_flight(flight.folder).packets)
    assert cut["last_event_type"] == after
    assert cut["last_event_t"] == pytest.approx(kept[-1]["t"], abs=1e-3)
    assert cut["last_packet_t"] == pytest.approx(clock.mission_s(whole[-1].t_unix_s), abs=1e-3)
    assert cut["last_packet_utc"].endswith("Z") and cut["last_packet_utc"].startswith("2025-")
    assert doc["totals"]["end_reason"] is None
    assert doc["totals"]["mission_time_s"] == pytest.approx(
        max(cut["last_event_t"], cut["last_packet_t"]), abs=0.01
    )
    note = next(n for n in doc["records"]["notes"] if "without mission_end" in n)
    assert note == (
        "record ends without mission_end (controller killed or power lost?): "
        f"last event {after} at {cut['last_event_t']:.2f} s, "
        f"last packet at {cut['last_packet_t']:.2f} s ({cut['last_packet_utc']})"
    )
    assert note in err
    assert doc["timeline"][-1]["kind"] == "cut_off"
    assert doc["timeline"][-1]["t"] == pytest.approx(
        max(cut["last_event_t"], cut["last_packet_t"]), abs=1e-3
    )


def _with_resume(flight, after: str, end: bool) -> dict:
    """The synthetic record as ``fly --resume`` leaves it: the killed controller's events up to
    ``after``, the line the kill cut, then a ``resumed`` event and the rest (``end``: through
    ``mission_end``; else cut again)."""
    events = [json.loads(line) for line in flight.events.read_text().splitlines()]
    cut = next(i for i, e in enumerate(events) if e["type"] == after) + 1
    before, rest = events[:cut], events[cut:]
    if not end:
        rest = [e for e in rest if e["type"] not in ("mission_end", "belief")]
    resumed = {
        "t": before[-1]["t"] + 1.0,
        "wall": before[-1]["wall"] + 0.1,
        "type": "resumed",
        "after_t": before[-1]["t"],
        "after_event": after,
        "step": 3,
        "airborne": ["uav1", "uav2"],
        "landed": [],
    }
    text = "".join(json.dumps(e) + "\n" for e in before) + '{"t": 9, "wa\n'
    text += "".join(json.dumps(e) + "\n" for e in [resumed, *rest])
    flight.events.write_text(text)
    return resumed


def test_a_resumed_record_is_one_record_that_says_where_it_was_resumed(tmp_path, replay_cli):
    flight = build_flight(tmp_path / "resumed")
    resumed = _with_resume(flight, "victim_found", end=True)
    doc, err = _replay_json(replay_cli, flight.folder)
    assert doc["records"]["cut_off"] is None
    (resume,) = doc["records"]["resumes"]
    assert resume["after_event"] == "victim_found" and resume["step"] == 3
    assert resume["after_t"] == pytest.approx(resumed["after_t"])
    note = next(n for n in doc["records"]["notes"] if "resumed" in n)
    assert note.startswith("controller cut off after victim_found at ") and note in err
    assert doc["records"]["skipped"]["event_lines"] == 1  # the line the kill cut
    assert [e["kind"] for e in doc["timeline"]].count("resumed") == 1
    assert doc["totals"]["end_reason"] is not None


def test_a_resumed_record_cut_again_is_cut_off(tmp_path, replay_cli):
    flight = build_flight(tmp_path / "twice")
    _with_resume(flight, "victim_found", end=False)
    flight.report.unlink()
    doc, _ = _replay_json(replay_cli, flight.folder)
    assert len(doc["records"]["resumes"]) == 1
    last = [json.loads(line) for line in flight.events.read_text().splitlines()[-1:]][0]
    assert doc["records"]["cut_off"]["last_event_type"] == last["type"]
    assert "cut_off" in [e["kind"] for e in doc["timeline"]]
