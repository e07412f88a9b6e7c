"""`swarmctl fly` with MAVLink 2 signing: all signed with the right key, refused with another."""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")

import pytest

from sitl_mock.ports import free_udp_port_block
from swarmctl.cli import main
from swarmctl.drill.kill import stop_process
from swarmctl.records import read_tlog
from tests.fly.serving import start_mock, wait_serving

MAGIC_V2 = 0xFD
SIGNED = 0x01  # MAVLink 2 incompat flag: the packet carries a signature
GCS_SYSID = 255


def _signed_mission(quickstart_copy, tmp_path, fleet=None, name="signed"):
    (tmp_path / "good.key").write_text("ab" * 32)
    return quickstart_copy(fleet, extra="signing: {key_file: good.key, require: true}\n", name=name)


def test_fly_with_signing_required_signs_every_packet_both_ways(quickstart_copy, tmp_path):
    mission = _signed_mission(quickstart_copy, tmp_path)
    logs = tmp_path / "logs"
    assert main(["fly", str(mission), "--logs", str(logs), "--no-live"]) == 0
    (flight,) = list(logs.iterdir())
    scan = read_tlog(flight / "flight.tlog")
    assert scan.stopped_at is None
    by_sender: dict[int, list[bool]] = {}
    for rec in scan.records:
        p = rec.packet
        assert p[0] == MAGIC_V2  # no MAVLink 1 either way
        by_sender.setdefault(p[5], []).append(bool(p[2] & SIGNED))
    assert set(by_sender) >= {1, 2, GCS_SYSID}
    assert all(all(flags) for flags in by_sender.values())
    assert len(by_sender[GCS_SYSID]) > 100 and len(by_sender[1]) > 100


@pytest.mark.slow
def test_fly_refuses_vehicles_signing_with_another_key(quickstart_copy, tmp_path, capsys):
    base = free_udp_port_block(2)
    fleet = (
        f"  - {{id: uav1, start: [1, 1], connect: 'udpin:127.0.0.1:{base}'}}\n"
        f"  - {{id: uav2, start: [10, 1], connect: 'udpin:127.0.0.1:{base + 1}'}}\n"
    )
    mission = _signed_mission(quickstart_copy, tmp_path, fleet, name="ext")
    plain = quickstart_copy(name="plain")  # the mock's own mission: no endpoints, no key
    (tmp_path / "other.key").write_text("cd" * 32)
    mock = start_mock(
        plain,
        "--base-port",
        str(base),
        "--count",
        "2",
        "--signing-key-file",
        str(tmp_path / "other.key"),
    )
    try:
        wait_serving(mock, 2)
        code = main(
            [
                "fly",
                str(mission),
                "--logs",
                str(tmp_path / "logs"),
                "--no-live",
                "--connect-timeout-s",
                "3",
            ]
        )
    finally:
        stop_process(mock)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "no MAVLink heartbeat" in err[0] and "signed with another key" in err[0]
    assert "signing.key_file" in err[0]
