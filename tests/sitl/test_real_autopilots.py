"""The quickstart flown on real autopilots: two ArduCopter SITL instances (``ARDUCOPTER_SITL``,
the arducopter binary) and two PX4 SIH instances (``PX4_SITL``, the extracted px4-sitl folder),
started by ``swarmctl fly --sitl``. Each test skips, saying why, when its variable is unset;
``.ci/run`` sets both where the builds exist, so CI flies the real autopilots every time.

The SITL runs faster than real time (``--speedup``) and the controller's timing follows it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from swarmctl.bench.simulate import run_mission
from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events

pytestmark = [pytest.mark.sitl, pytest.mark.slow]

QUICKSTART = Path(__file__).resolve().parents[2] / "missions" / "quickstart.yaml"
BUILDS = {"ardupilot": "ARDUCOPTER_SITL", "px4": "PX4_SITL"}
#: simulated seconds per wall second: fast enough for CI, slow enough for two instances of
#: either autopilot on two cores (docs/sitl.md has the figures)
SPEEDUP = {"ardupilot": "5", "px4": "5"}
#: uav2's link is cut for 10 simulated seconds during the search (instance clock since start:
#: ArduPilot's cold EKF takes about 40 s, PX4 SIH is ready in about 5 s)
LINK_CUT = {"ardupilot": (75, 85), "px4": (30, 40)}


def _build(kind: str) -> str:
    path = os.environ.get(BUILDS[kind])
    if not path:
        pytest.skip(f"{BUILDS[kind]} is not set: no real {kind} SITL to fly (see docs/sitl.md)")
    return path


def _fly(kind: str, tmp: Path, *extra: str) -> tuple[int, Path]:
    args = ["fly", str(QUICKSTART), "--sitl", f"{kind}={_build(kind)}"]
    args += ["--speedup", SPEEDUP[kind], "--logs", str(tmp), "--no-live", *extra]
    code = main(args)
    (flight,) = list(tmp.iterdir())
    return code, flight


def _events(flight: Path) -> list[dict]:
    return read_events(flight / "events.jsonl").events


@pytest.fixture(scope="module", params=list(BUILDS))
def clean_flight(request, tmp_path_factory):
    kind = request.param
    _build(kind)
    code, flight = _fly(kind, tmp_path_factory.mktemp(f"sitl-{kind}"))
    return kind, code, flight


def test_the_quickstart_finds_every_victim_and_lands_disarmed(clean_flight):
    kind, code, flight = clean_flight
    report = json.loads((flight / "report.json").read_text())
    assert code == 0, (flight / "report.md").read_text()
    assert report["victims"]["found"] == report["victims"]["total"] == 2
    assert report["totals"]["collisions"] == 0
    assert {u["autopilot"] for u in report["uavs"]} == {kind}
    assert [u["touchdown"] for u in report["uavs"]] == ["landed and disarmed"] * 2
    # the setpoint stream never lapsed while the controller owned a vehicle
    assert all("watchdog" not in u["failsafes"] for u in report["uavs"]), report["uavs"]


def test_the_real_autopilot_makes_the_decisions_of_the_mock(clean_flight):
    """The embedded mock flies bench's decisions (tests/fly/test_fly_embedded.py); so must the
    real autopilot with the same seed."""
    _, _, flight = clean_flight
    decisions = [
        (e["step"], e["uav"], tuple(e["from"]), tuple(e["to"]))
        for e in iter_events(read_events(flight / "events.jsonl"), "decision")
    ]
    bench = run_mission(load_mission(QUICKSTART), stop_when="victims", keep_trace=True)
    assert decisions == [(s, a, tuple(f), tuple(t)) for s, a, f, t in bench.trace]


def test_every_message_used_was_asked_for_and_granted(clean_flight):
    """Both autopilots grant SET_MESSAGE_INTERVAL; an ack lost on a loaded machine is asked
    again, but nothing is refused. What the controller asks to stop (rate 0: streamed and
    unread) is never one it reads; an autopilot may refuse to stop a message that is no
    stream of its own."""
    kind, _, flight = clean_flight
    asked = [e for e in _events(flight) if e["type"] == "stream_request"]
    by_uav: dict[str, set[str]] = {}
    stopped: dict[str, set[str]] = {}
    for e in asked:
        if e["rate_hz"] == 0:
            stopped.setdefault(e["uav"], set()).add(e["message"])
            continue
        assert e["result"] == "ACCEPTED" or "no COMMAND_ACK" in e["result"], e
        if e["result"] == "ACCEPTED":
            by_uav.setdefault(e["uav"], set()).add(e["message"])
    wanted = {"LOCAL_POSITION_NED", "SYS_STATUS", "EXTENDED_SYS_STATE", "BATTERY_STATUS"}
    if kind == "ardupilot":
        wanted.add("EKF_STATUS_REPORT")
    assert by_uav == {"uav1": wanted, "uav2": wanted}
    read = wanted | {"HEARTBEAT", "HOME_POSITION", "COMMAND_ACK", "STATUSTEXT", "PARAM_VALUE"}
    assert not read & set().union(*stopped.values()), stopped


def test_a_cut_link_marks_the_uav_lost_and_it_rejoins(tmp_path):
    for kind in BUILDS:
        if not os.environ.get(BUILDS[kind]):
            continue
        start, end = LINK_CUT[kind]
        faults = tmp_path / f"{kind}-cut.yaml"
        faults.write_text(
            f"faults:\n  - {{kind: link_cut, vehicle: 2, from_s: {start}, to_s: {end}}}\n"
        )
        code, flight = _fly(kind, tmp_path / kind, "--mock-faults", str(faults))
        report = json.loads((flight / "report.json").read_text())
        assert code == 0, (flight / "report.md").read_text()
        types = [(e["type"], e.get("uav")) for e in _events(flight)]
        assert ("link_lost", "uav2") in types and ("link_regained", "uav2") in types
        # at least the cut: under CI's full load a real SITL's heartbeats can also pause past
        # the link-loss threshold once more (seen with PX4 SIH at speedup 5), a loss the
        # controller rightly reports; the UAV without a cut keeps its link
        assert report["uavs"][1]["links_lost"] >= 1
        assert report["uavs"][0]["links_lost"] == 0
        assert report["victims"]["found"] == 2
        assert [u["touchdown"] for u in report["uavs"]] == ["landed and disarmed"] * 2
    if not any(os.environ.get(v) for v in BUILDS.values()):
        pytest.skip("neither ARDUCOPTER_SITL nor PX4_SITL is set: no real SITL to drill")
