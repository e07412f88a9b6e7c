"""`swarmctl fly` against vehicles it did not start: `sitl-mock` as a separate process on
per-vehicle ports (like SITL instances) and on one shared network; and endpoint mistakes."""

from __future__ import annotations

import json
import os
import threading
import time

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink import mavutil

from sitl_mock.ports import free_udp_port_block, free_udp_ports
from swarmctl.cli import main
from swarmctl.drill.kill import stop_process
from tests.fly.serving import start_mock, wait_serving

QUICK_FLEET = "  - {{id: uav1, start: [1, 1], {a}}}\n  - {{id: uav2, start: [10, 1], {b}}}\n"


def per_vehicle_missions(quickstart_copy):
    """The quickstart as the mock runs it (no endpoints) and as the controller flies it (one
    udpin port per vehicle), with the free base port of the two."""
    base = free_udp_port_block(2)
    plain = quickstart_copy(name="plain")
    mission = quickstart_copy(
        QUICK_FLEET.format(
            a=f"connect: 'udpin:127.0.0.1:{base}'", b=f"connect: 'udpin:127.0.0.1:{base + 1}'"
        ),
        name="ext",
    )
    return plain, mission, base


def _fly_ok(mission, tmp_path):
    logs = tmp_path / "logs"
    code = main(["fly", str(mission), "--logs", str(logs), "--no-live", "--speedup", "10"])
    assert code == 0
    (flight,) = list(logs.iterdir())
    report = json.loads((flight / "report.json").read_text())
    assert report["victims"]["found"] == 2
    assert [u["state"] for u in report["uavs"]] == ["landed", "landed"]
    return report


@pytest.mark.slow
def test_fly_per_vehicle_ports_of_a_separatestart_mock(quickstart_copy, tmp_path):
    plain, mission, base = per_vehicle_missions(quickstart_copy)
    proc = start_mock(plain, "--count", "2", "--base-port", str(base))
    try:
        report = _fly_ok(mission, tmp_path)
    finally:
        stop_process(proc)
    assert [u["endpoint"] for u in report["uavs"]] == [
        f"udpin:127.0.0.1:{base}",
        f"udpin:127.0.0.1:{base + 1}",
    ]


@pytest.mark.slow
def test_fly_one_shared_network_told_apart_by_sysid(quickstart_copy, tmp_path):
    (port,) = free_udp_ports("127.0.0.1", 1)
    plain = quickstart_copy(name="plain")
    mission = quickstart_copy(
        QUICK_FLEET.format(a="sysid: 2", b="sysid: 1"), extra=f"network: 'udpin:127.0.0.1:{port}'\n"
    )
    proc = start_mock(plain, "--count", "2", "--network", f"udp:127.0.0.1:{port}")
    try:
        report = _fly_ok(mission, tmp_path)
    finally:
        stop_process(proc)
    assert [u["sysid"] for u in report["uavs"]] == [2, 1]


def test_unreachable_endpoint_is_one_line_exit_2(quickstart_copy, tmp_path, capsys):
    (port,) = free_udp_ports("127.0.0.1", 1)
    mission = quickstart_copy(extra=f"network: 'udpin:127.0.0.1:{port}'\n")
    t0 = time.monotonic()
    code = main(["fly", str(mission), "--logs", str(tmp_path / "l"), "--connect-timeout-s", "1"])
    assert code == 2 and time.monotonic() - t0 < 10
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no MAVLink heartbeat" in err[0] and str(port) in err[0]


def test_an_endpoint_that_is_not_an_autopilot_is_refused(quickstart_copy, tmp_path, capsys):
    (port,) = free_udp_ports("127.0.0.1", 1)
    mission = quickstart_copy(extra=f"network: 'udpin:127.0.0.1:{port}'\n")
    stop = threading.Event()

    def gcs():  # a ground station's heartbeat only (type 6, autopilot invalid)
        out = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=7)
        for _ in range(200):
            if stop.is_set():
                break
            out.mav.heartbeat_send(6, 8, 0, 0, 4)
            time.sleep(0.05)
        out.close()

    thread = threading.Thread(target=gcs, daemon=True)
    thread.start()
    try:
        code = main(
            ["fly", str(mission), "--logs", str(tmp_path / "l"), "--connect-timeout-s", "2"]
        )
    finally:
        stop.set()
        thread.join(5)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no autopilot" in err[0]


def test_a_fleet_larger_than_the_vehicles_found_is_refused(quickstart_copy, tmp_path, capsys):
    (port,) = free_udp_ports("127.0.0.1", 1)
    # the mock flies the fleet of the mission it is given: one vehicle
    single = quickstart_copy("  - {id: uav1, start: [1, 1]}\n", name="single")
    mission = quickstart_copy(extra=f"network: 'udpin:127.0.0.1:{port}'\n")
    proc = start_mock(single, "--network", f"udp:127.0.0.1:{port}")
    try:
        wait_serving(proc, 1)
        code = main(
            ["fly", str(mission), "--logs", str(tmp_path / "l"), "--connect-timeout-s", "3"]
        )
    finally:
        stop_process(proc)
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "expects 2 vehicle(s)" in err[0] and "found 1" in err[0]
