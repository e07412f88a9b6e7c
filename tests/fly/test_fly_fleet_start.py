"""A fleet starts in spite of one bad vehicle (issue 15.1, 10.6), and every end of a mission
leaves no mock vehicle armed in the air without a confirmed LAND or a ``land_unconfirmed``
failsafe (issue 10.2). All on the embedded mock, whose vehicles are inspected after the end."""

from __future__ import annotations

import json

import pytest

import sitl_mock
from swarmctl.cli import main
from swarmctl.flight.joint_step import JointSteps
from swarmctl.flight.reactions import Reactions
from swarmctl.records import read_events

THREE = (
    "  - {id: uav1, start: [1, 1]}\n  - {id: uav2, start: [10, 1]}\n  - {id: uav3, start: [2, 1]}\n"
)


@pytest.fixture
def mocks(monkeypatch):
    """The embedded mock fleets ``swarmctl fly`` starts, kept for inspection after the flight."""
    fleets: list[sitl_mock.MockFleet] = []

    class Kept(sitl_mock.MockFleet):
        def __init__(self, config):
            super().__init__(config)
            fleets.append(self)

    monkeypatch.setattr(sitl_mock, "MockFleet", Kept)
    return fleets


def _fly(tmp_path, mission, faults: str | None = None, *flags: str):
    args = ["fly", str(mission), "--logs", str(tmp_path / "logs"), "--no-live", *flags]
    if faults is not None:
        path = tmp_path / "faults.yaml"
        path.write_text(f"faults:\n  - {faults}\n")
        args += ["--mock-faults", str(path)]
    code = main(args)
    (flight,) = list((tmp_path / "logs").iterdir())
    report = json.loads((flight / "report.json").read_text())
    return code, report, read_events(flight / "events.jsonl").events


def _fail_the_loop_at_step(monkeypatch, step: int) -> None:
    """A bug in the mission loop: recording the ``step``-th joint step raises."""
    calls = {"n": 0}
    original = JointSteps.after_advance

    def failing(self, observations):
        calls["n"] += 1
        if calls["n"] == step:
            raise RuntimeError("a bug in the loop")
        return original(self, observations)

    monkeypatch.setattr(JointSteps, "after_advance", failing)


def _left_in_the_air(fleet: sitl_mock.MockFleet, events) -> list[int]:
    """System ids of mock vehicles still armed, not in their land mode and not reported as
    ``land_unconfirmed``."""
    unconfirmed = {
        int(e["uav"].removeprefix("uav"))
        for e in events
        if e["type"] == "failsafe" and e["kind"] == "land_unconfirmed"
    }
    return [
        v.sysid
        for v in fleet.vehicles
        if v.armed and v.mode_name != v.flavour.land_mode and v.sysid not in unconfirmed
    ]


def test_a_uav_that_refuses_takeoff_leaves_and_the_others_fly(quickstart_copy, tmp_path, mocks):
    mission = quickstart_copy(THREE)
    code, report, events = _fly(
        tmp_path, mission, "{kind: takeoff_refused, vehicle: 2, result: denied}"
    )
    assert code == 0
    assert report["end_reason"] == "victims" and report["victims"]["found"] == 2
    uav2 = report["uavs"][1]
    assert uav2["failed"] == "preflight: system 2: takeoff: DENIED"
    assert report["fleet"] == {
        "listed": 3,
        "searched": 2,
        "left_in_preflight": [{"uav": "uav2", "reason": "preflight: system 2: takeoff: DENIED"}],
    }
    assert [e["uav"] for e in events if e["type"] == "failed"] == ["uav2"]
    # the engine flew without it: no decision for uav2, decisions for the other two
    deciders = {e["uav"] for e in events if e["type"] == "decision"}
    assert deciders == {"uav1", "uav3"}
    assert [u["state"] for u in report["uavs"]] == ["landed", "failed", "landed"]
    (fleet,) = mocks
    assert [v.armed for v in fleet.vehicles] == [False, False, False]
    assert fleet.vehicles[1].in_air is False


def test_takeoff_refused_for_a_while_is_retried_within_the_readiness_wait(
    quickstart_copy, tmp_path
):
    mission = quickstart_copy(THREE)
    code, report, events = _fly(
        tmp_path,
        mission,
        "{kind: takeoff_refused, vehicle: 2, result: temporarily_rejected, to_s: 30}",
    )
    assert code == 0
    retries = [e for e in events if e["type"] == "retry" and e["uav"] == "uav2"]
    assert retries and all("TEMPORARILY_REJECTED" in e["reason"] for e in retries)
    assert report["fleet"]["searched"] == 3 and report["fleet"]["left_in_preflight"] == []
    assert [u["state"] for u in report["uavs"]] == ["landed"] * 3


def test_below_fleet_min_the_mission_does_not_start_and_nobody_stays_up(
    quickstart_copy, tmp_path, mocks
):
    mission = quickstart_copy(THREE, extra="fleet_min: 3\n")
    code, report, events = _fly(
        tmp_path, mission, "{kind: takeoff_refused, vehicle: 3, result: failed}"
    )
    assert code == 1
    assert report["end_reason"] == "aborted"
    assert not [e for e in events if e["type"] == "decision"]
    (fleet,) = mocks
    assert _left_in_the_air(fleet, events) == []


def test_a_fatal_error_in_the_loop_still_lands_every_uav(
    quickstart_copy, tmp_path, mocks, monkeypatch
):
    _fail_the_loop_at_step(monkeypatch, 6)
    code, report, events = _fly(tmp_path, quickstart_copy())
    assert code == 1
    assert report["end_reason"] == "error"
    (fleet,) = mocks
    assert _left_in_the_air(fleet, events) == []
    assert all(v.armed for v in fleet.vehicles)  # they were in the air: LAND it is, not luck


def test_a_keyboard_interrupt_inside_the_loop_still_lands_every_uav(
    quickstart_copy, tmp_path, mocks, monkeypatch
):
    calls = {"n": 0}
    original = Reactions.limit_reached

    def interrupted(self):
        calls["n"] += 1
        if calls["n"] == 5:
            raise KeyboardInterrupt
        return original(self)

    monkeypatch.setattr(Reactions, "limit_reached", interrupted)
    code, report, events = _fly(tmp_path, quickstart_copy())
    assert code == 130
    assert report["end_reason"] == "interrupted"
    (fleet,) = mocks
    assert _left_in_the_air(fleet, events) == []
    assert {v.mode_name for v in fleet.vehicles if v.armed} <= {"LAND"}


@pytest.mark.slow
def test_fleet_lost_ends_with_every_uav_landed_or_named_unconfirmed(
    quickstart_copy, tmp_path, mocks
):
    # both links cut for good mid-search: the fleet is lost; nothing can confirm a LAND
    code, report, events = _fly(
        tmp_path, quickstart_copy(), "{kind: link_cut, vehicle: all, from_s: 40}"
    )
    assert code == 0
    assert report["end_reason"] == "fleet_lost"
    (fleet,) = mocks
    assert _left_in_the_air(fleet, events) == []
    unconfirmed = [e["uav"] for e in events if e.get("kind") == "land_unconfirmed"]
    assert sorted(unconfirmed) == ["uav1", "uav2"]


def test_a_uav_at_home_lands_while_the_others_fly_on_home(tmp_path, quickstart_copy):
    """The homecoming does not wait for one UAV's touchdown before it moves the others: while
    the first UAV home comes down, the setpoints of one still returning keep moving it."""
    from pymavlink import mavutil

    code, report, events = _fly(tmp_path, quickstart_copy(THREE))
    assert code == 0
    sysid = {u["id"]: u["sysid"] for u in report["uavs"]}
    landing = [e for e in events if e["type"] == "state" and e["to"] == "landing"]
    first, later = landing[0], [e for e in landing if e["wall"] > landing[0]["wall"]]
    assert later  # the premise: they come home at different times
    down = next(e for e in events if e["type"] == "landed" and e["uav"] == first["uav"])
    (flight,) = list((tmp_path / "logs").iterdir())
    log = mavutil.mavlink_connection(str(flight / "flight.tlog"))
    targets = set()
    for _ in range(2_000_000):
        msg = log.recv_match(type="SET_POSITION_TARGET_LOCAL_NED")
        if msg is None:
            break
        if first["wall"] < msg._timestamp < down["wall"]:
            if msg.target_system == sysid[later[0]["uav"]]:
                targets.add((round(msg.x, 1), round(msg.y, 1)))
    assert len(targets) >= 2, targets


def test_an_emergency_landing_is_not_taken_for_an_offboard_loss(
    tmp_path, quickstart_copy, mocks, monkeypatch
):
    """At the end of a failed mission every UAV is told to land; while a slow one (its uplink
    2 s late) is still being told, the others already report LAND. That is the landing, not an
    offboard loss to switch back from: no failsafe, and every vehicle is left landing."""
    _fail_the_loop_at_step(monkeypatch, 6)
    slow_uplink = "{kind: latency, vehicle: 1, direction: in, ms: 2000, from_s: 0}"
    code, report, events = _fly(tmp_path, quickstart_copy(THREE), slow_uplink)
    assert code == 1 and report["end_reason"] == "error"
    assert [e for e in events if e["type"] == "failsafe"] == []
    landing = {e["uav"] for e in events if e["type"] == "state" and e["to"] == "landing"}
    assert landing == {"uav1", "uav2", "uav3"}
    (fleet,) = mocks
    assert _left_in_the_air(fleet, events) == []
