"""The user examples in docs/examples/ run as they are against a ``sitl-mock`` process.

Each example is started as a user would (``python docs/examples/X.py --connect ...``) against its
own mock on free ports; the test asserts exit 0 and the lines that prove the flight happened.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "docs" / "examples"
QUICKSTART = ROOT / "missions" / "quickstart.yaml"
TUNNEL_FIRE = ROOT / "missions" / "tunnel-fire.yaml"
#: wall-clock bound on one example; each takes ~5 s against the mock at speedup 4
EXAMPLE_TIMEOUT_S = 45


@pytest.fixture
def mock_process(request: pytest.FixtureRequest) -> Iterator[list[str]]:
    """A ``sitl-mock`` subprocess (args from the test's parameter); yields its endpoints."""
    args = [sys.executable, "-m", "sitl_mock", "--base-port", "0", "--speedup", "4", *request.param]
    proc = subprocess.Popen(
        args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
    )
    try:
        first = proc.stdout.readline().split()  # "sysid 1 FLAVOUR udpin:127.0.0.1:PORT"
        assert first[:2] == ["sysid", "1"], proc.stderr.read()
        yield [first[3]]
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def _run(example: str, connect: str) -> str:
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / example), "--connect", connect],
        capture_output=True,
        text=True,
        timeout=EXAMPLE_TIMEOUT_S,
        cwd=ROOT,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def _mavsdk_url(endpoint: str) -> str:
    return endpoint.replace("udpin:", "udpin://", 1)


@pytest.mark.parametrize(
    ("mock_process", "takeoff_alt_m"),
    [
        # open space, like a plain PX4 SITL: MIS_TAKEOFF_ALT is PX4's default 2.5 m
        (["--autopilot", "px4"], 2.5),
        # a GPS-denied tunnel mission: the mock takes the mission's flight.altitude_m
        (["--autopilot", "px4", "--count", "3", "--mission", str(TUNNEL_FIRE)], 1.5),
    ],
    indirect=["mock_process"],
    ids=["open-space", "gps-denied-tunnel"],
)
def test_mavsdk_takeoff_and_land_lands_and_disarms(
    mock_process: list[str], takeoff_alt_m: float
) -> None:
    out = _run("mavsdk_takeoff_and_land.py", _mavsdk_url(mock_process[0]))
    lines = out.splitlines()
    assert lines[-1] == "landed and disarmed"
    hover = next(ln for ln in lines if ln.startswith("hovering at "))
    assert abs(float(hover.split()[2]) - takeoff_alt_m) <= 0.5


@pytest.mark.parametrize("mock_process", [["--autopilot", "px4"]], indirect=True)
def test_mavsdk_offboard_position_flies_all_four_corners(mock_process: list[str]) -> None:
    out = _run("mavsdk_offboard_position.py", _mavsdk_url(mock_process[0]))
    corners = [ln for ln in out.splitlines() if ln.startswith("corner ")]
    assert corners == [
        "corner 1: north 4.0 m, east 0.0 m",
        "corner 2: north 4.0 m, east 4.0 m",
        "corner 3: north 0.0 m, east 4.0 m",
        "corner 4: north 0.0 m, east 0.0 m",
    ]
    assert out.splitlines()[-1] == "square done, landed"


@pytest.mark.parametrize(
    "mock_process", [["--autopilot", "ardupilot", "--mission", str(QUICKSTART)]], indirect=True
)
def test_pymavlink_guided_moves_one_cell_and_reads_the_range_scan(mock_process: list[str]) -> None:
    out = _run("pymavlink_guided.py", mock_process[0])
    lines = out.splitlines()
    # ArduPilot streams nothing but HEARTBEAT until asked: the example asks before it waits
    assert lines.index("telemetry requested") < lines.index("EKF has a position")
    east = next(ln for ln in lines if ln.startswith("one cell east:"))
    assert abs(float(east.split("east")[-1].split()[0]) - 2.0) < 0.3  # 2 m cells
    scan = next(ln for ln in lines if ln.startswith("OBSTACLE_DISTANCE from component 191"))
    assert "72 sectors" in scan  # quickstart.yaml: sensor sectors 72
    assert lines[-1] == "landed and disarmed"
