"""`swarmctl fly` through a collapsing tunnel with the embedded mock: the fleet sees the new
walls in its scans, plans around them and never flies into a blocked cell."""

from __future__ import annotations

import json
import os
import time

os.environ.setdefault("MAVLINK20", "1")

import pytest
from pymavlink import mavutil

from swarmctl.cli import main
from swarmctl.mission import load_mission
from swarmctl.records import iter_events, read_events
from swarmctl.wire.grid import ned_to_cell
from tests.fly.conftest import MISSIONS

COLLAPSE = MISSIONS / "tunnel-collapse.yaml"
WALL_LIMIT_S = 90.0


def _cell_tracks(tlog, mission):
    """Per UAV: ``[(vehicle time s, cell)]`` from its LOCAL_POSITION_NED while airborne."""
    starts = {i + 1: tuple(e.start) for i, e in enumerate(mission.fleet)}
    tracks: dict[int, list[tuple[float, tuple[int, int]]]] = {s: [] for s in starts}
    log = mavutil.mavlink_connection(str(tlog))
    for _ in range(5_000_000):
        msg = log.recv_match(type="LOCAL_POSITION_NED")
        if msg is None:
            break
        sysid = msg.get_srcSystem()
        if sysid in starts and msg.get_srcComponent() == 1 and msg.z < -0.5:
            cell = ned_to_cell(msg.x, msg.y, mission.cell_size_m, origin=starts[sysid])
            tracks[sysid].append((msg.time_boot_ms / 1000.0, cell))
    return tracks


@pytest.mark.slow
def test_fly_through_a_collapse_replans_and_never_enters_a_blocked_cell(tmp_path):
    mission = load_mission(COLLAPSE)
    t0 = time.monotonic()
    code = main(["fly", str(COLLAPSE), "--logs", str(tmp_path), "--no-live"])
    assert time.monotonic() - t0 < WALL_LIMIT_S
    assert code == 0
    (flight,) = list(tmp_path.iterdir())
    report = json.loads((flight / "report.json").read_text())
    assert report["victims"]["found"] == report["victims"]["total"] == 3
    assert report["totals"]["collisions"] == 0

    # the first collapse was seen in the scans: free on the static map, walls in the belief
    events = read_events(flight / "events.jsonl")
    (belief,) = list(iter_events(events, "belief"))
    first = mission.world.hazards.hazards[0]
    seen = [c for c in first.cells if belief["rows"][c[0]][c[1]] == "#"]
    assert seen and not any(mission.world.blocked[c] for c in first.cells)
    # ... and the planner routed around it: no decision into a cell once it had collapsed
    collapsed = {tuple(c) for c in first.cells}
    late = [e for e in iter_events(events, "decision") if e["t"] >= first.at_s]
    assert late and not any(tuple(e["to"]) in collapsed for e in late)

    # no UAV entered a cell that was blocked when it began to enter it (a collapse falling on
    # a UAV already in its cell is the world's doing, as in bench)
    for sysid, track in _cell_tracks(flight / "flight.tlog", mission).items():
        assert len(track) > 100, sysid
        for (t_prev, c_prev), (_, c) in zip(track, track[1:], strict=False):
            if c != c_prev:
                assert not mission.world.blocked_at(t_prev)[c], (sysid, t_prev, c_prev, c)
