"""Running one drill: fly its mission with its fault, then audit the record.

Drills with a mock fault script fly the embedded mock (``fly --mock-faults``); the forged-
traffic drill flies it too while a ``Forger`` attacks the controller's ports; the
kill-and-resume drill flies a separate mock process (the embedded one would die with the
killed controller).
"""

from __future__ import annotations

import asyncio
import io
import time
from dataclasses import dataclass
from pathlib import Path

from swarmctl.drill.audit import Figures, audit
from swarmctl.drill.catalog import Drill
from swarmctl.drill.forger import Forger
from swarmctl.drill.kill import connected_mission, kill_mid_search, mock_process
from swarmctl.flight.launch import FlightRun, fly_run
from swarmctl.flight.options import FlyOptions
from swarmctl.mission import load_mission
from swarmctl.records import read_events, read_tlog


@dataclass(frozen=True)
class DrillResult:
    """A drill's figures and each of its checks (what it promises, kept or not)."""

    drill: Drill
    figures: Figures
    checks: list[tuple[str, bool]]
    wall_s: float
    records: Path

    @property
    def passed(self) -> bool:
        return all(ok for _, ok in self.checks)

    @property
    def failed_checks(self) -> list[str]:
        return [text for text, ok in self.checks if not ok]


def run_drill(drill: Drill, logs: Path) -> DrillResult:
    """Fly ``drill`` with its records under ``logs/<name>/`` and judge it."""
    t0 = time.monotonic()
    where = logs / drill.name
    mission = load_mission(drill.mission)
    exclude: set[bytes] = set()
    crash: str | None = None
    out = io.StringIO()
    try:
        if drill.harness == "kill":
            run = _kill_and_resume(drill, where, len(mission.fleet), out)
        elif drill.harness == "forger":
            with Forger(where) as forger:
                try:
                    run = asyncio.run(fly_run(_options(drill, where, out)))
                finally:
                    exclude = forger.sent
        else:
            run = asyncio.run(fly_run(_options(drill, where, out)))
    except Exception as exc:  # noqa: BLE001 - a crashed flight is a failed drill, not the end
        crash = f"{type(exc).__name__}: {exc}".splitlines()[0]
        run = FlightRun(-1, _newest_record(where), -1, -1)
    written = (None, None) if crash else (run.events_written, run.packets_written)
    figures = audit(run.records, mission, *written, exclude)
    checks = drill.verdict(figures)
    said = crash or f"exit {run.code}" + "".join(
        f": {line.strip()}" for line in out.getvalue().splitlines() if "mission aborted:" in line
    )
    checks.insert(0, (f"controller ran to its end ({said})", crash is None and run.code == 0))
    return DrillResult(drill, figures, checks, time.monotonic() - t0, run.records)


def _newest_record(where: Path) -> Path:
    """The record folder a crashed flight left (the newest under ``where``)."""
    folders = sorted((p for p in where.glob("*/events.jsonl")), key=lambda p: p.stat().st_mtime)
    if not folders:
        raise RuntimeError(f"the drill's flight left no record under {where}")
    return folders[-1].parent


def _options(drill: Drill, logs: Path, out: io.StringIO) -> FlyOptions:
    return FlyOptions(
        mission_path=drill.mission,
        speedup=drill.speedup,
        logs_dir=logs,
        live=False,
        mock_faults=drill.faults,
        out=out,
    )


def _kill_and_resume(drill: Drill, where: Path, count: int, out: io.StringIO) -> FlightRun:
    """Kill the controller mid-search, resume it; the figures of written events and packets
    are those the cut record holds plus those the resumed controller wrote."""
    from sitl_mock.ports import free_udp_port_block

    where.mkdir(parents=True, exist_ok=True)
    base = free_udp_port_block(count)
    connected = connected_mission(drill.mission, base, where / "connected.yaml")
    with mock_process(drill.mission, count, base, drill.speedup):
        folder = kill_mid_search(connected, where, drill.speedup)
        cut_events = len(read_events(folder / "events.jsonl").events)
        cut_packets = len(read_tlog(folder / "flight.tlog").records)
        resumed = asyncio.run(
            fly_run(
                FlyOptions(
                    mission_path=connected,
                    speedup=drill.speedup,
                    live=False,
                    out=out,
                    resume=folder,
                )
            )
        )
    return FlightRun(
        resumed.code,
        folder,
        cut_events + resumed.events_written,
        cut_packets + resumed.packets_written,
    )
