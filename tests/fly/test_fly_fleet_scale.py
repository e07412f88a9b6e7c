"""A fleet on one shared UDP network starts in waves and flies on without the one vehicle that
refuses takeoff (issue 15.1, scaled to 16 UAVs: the 250-UAV run is benchmarks/bench_fleet.py).
Mock and controller share one event loop here, so the speedup is kept low."""

from __future__ import annotations

import asyncio
import io
import json
from pathlib import Path

import numpy as np

from sitl_mock import MockConfig, MockFleet
from sitl_mock.faults import Fault, FaultSchedule
from sitl_mock.ports import free_udp_port
from swarmctl.flight import FlyOptions, fly
from swarmctl.flight.launch import mock_tick_hz
from swarmctl.mission import load_mission
from swarmctl.records import read_events
from swarmctl.world import save_movingai

N = 16
REFUSING_SYSID = 7
SPEEDUP = 4.0


def _hall(folder: Path, network: str | None) -> Path:
    """An open 12x20 hall, N starts on its first two rows, a victim at the far end."""
    rows, cols = 12, 20
    blocked = np.zeros((rows, cols), dtype=bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    save_movingai(folder / "hall.map", blocked)
    starts = [(1 + i // (cols - 2), 1 + i % (cols - 2)) for i in range(N)]
    fleet = "\n".join(f"  - {{id: u{i + 1}, start: [{r}, {c}]}}" for i, (r, c) in enumerate(starts))
    path = folder / ("flown.yaml" if network else "mock.yaml")
    path.write_text(
        "name: hall\nworld:\n  map: hall.map\n  victims: [[10, 18]]\n"
        f"fleet:\n{fleet}\n"
        "planner: {algorithm: nearest-frontier, seed: 0}\nlimits: {max_steps: 6}\n"
        + (f"network: '{network}'\n" if network else "")
    )
    return path


async def _fly_shared(tmp_path: Path) -> tuple[int, MockFleet]:
    port = free_udp_port()
    refusal = FaultSchedule([Fault("takeoff_refused", REFUSING_SYSID, result="denied")])
    config = MockConfig(
        mission=load_mission(_hall(tmp_path, None)),
        autopilot="px4",
        speedup=SPEEDUP,
        network=f"udp:127.0.0.1:{port}",
        faults=refusal,
        tick_hz=mock_tick_hz(SPEEDUP),
    )
    async with MockFleet(config) as mock:
        code = await fly(
            FlyOptions(
                mission_path=_hall(tmp_path, f"udpin:127.0.0.1:{port}"),
                speedup=SPEEDUP,
                logs_dir=tmp_path / "logs",
                live=False,
                out=io.StringIO(),
            )
        )
    return code, mock


def test_16_uavs_on_one_network_fly_on_without_the_one_that_refuses_takeoff(tmp_path):
    code, mock = asyncio.run(_fly_shared(tmp_path))
    assert code == 0
    (flight,) = list((tmp_path / "logs").iterdir())
    report = json.loads((flight / "report.json").read_text())
    events = read_events(flight / "events.jsonl").events
    refusing = f"u{REFUSING_SYSID}"
    reason = f"preflight: system {REFUSING_SYSID}: takeoff: DENIED"
    assert report["fleet"] == {
        "listed": N,
        "searched": N - 1,
        "left_in_preflight": [{"uav": refusing, "reason": reason}],
    }
    assert report["end_reason"] == "max_steps"
    deciders = {e["uav"] for e in events if e["type"] == "decision"}
    assert deciders == {f"u{i}" for i in range(1, N + 1)} - {refusing}
    states = {u["id"]: u["state"] for u in report["uavs"]}
    assert states.pop(refusing) == "failed"
    assert set(states.values()) == {"landed"}
    # on the mock's side: none left armed in the air
    assert [v.sysid for v in mock.vehicles if v.armed or v.in_air] == []
