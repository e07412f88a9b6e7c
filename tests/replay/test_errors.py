"""User mistakes give one line on stderr and exit code 2, never a traceback."""

from __future__ import annotations

import pytest


def _one_line_error(code: int, out: str, err: str) -> str:
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swarmctl replay: error: ")
    assert "Traceback" not in err
    return lines[0]


def test_missing_path(tmp_path, replay_cli):
    line = _one_line_error(*replay_cli(str(tmp_path / "nope")))
    assert "nope: no such file or directory" in line


def test_empty_folder(tmp_path, replay_cli):
    line = _one_line_error(*replay_cli(str(tmp_path)))
    assert str(tmp_path) in line and "no flight records" in line


def test_file_that_is_not_a_tlog(tmp_path, replay_cli):
    bogus = tmp_path / "notes.tlog"
    bogus.write_text("this is not MAVLink at all\n" * 20)
    line = _one_line_error(*replay_cli(str(bogus)))
    assert "notes.tlog: not a MAVLink telemetry log" in line


def test_empty_tlog(tmp_path, replay_cli):
    (tmp_path / "flight.tlog").write_bytes(b"")
    line = _one_line_error(*replay_cli(str(tmp_path)))
    assert "flight.tlog: empty flight record" in line


def test_events_file_that_is_not_json_lines(tmp_path, replay_cli):
    (tmp_path / "events.jsonl").write_text("<html>oops</html>\n")
    line = _one_line_error(*replay_cli(str(tmp_path)))
    assert "events.jsonl:1: not an events log" in line


@pytest.mark.parametrize(
    "endpoint", ["127.0.0.1:14550", "udpin:127.0.0.1:14550", "udpout:127.0.0.1", "udpout::1"]
)
def test_bad_rebroadcast_endpoint(shared_flight, replay_cli, endpoint):
    line = _one_line_error(*replay_cli(str(shared_flight.folder), "--to", endpoint))
    assert "--to: expected udpout:HOST:PORT" in line


def test_bad_rate(shared_flight, replay_cli):
    line = _one_line_error(
        *replay_cli(str(shared_flight.folder), "--to", "udpout:127.0.0.1:9", "--rate", "0")
    )
    assert "--rate: must be positive" in line


def test_unwritable_output(tmp_path, shared_flight, replay_cli):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    line = _one_line_error(*replay_cli(str(shared_flight.folder), "--out", str(blocker / "sub")))
    assert "--out" in line and "cannot write" in line
