"""Soak: a 16-UAV fleet flies repeated missions for 30 simulated minutes at high speedup, in one
process and one event loop, on the embedded mock (issue 10, item 8).

The mission is the quickstart tunnel with the fleet grown to N UAVs (starts along the north
bore's first rows). After each flight: the process RSS (``/proc/self/status`` VmRSS, after a
``gc.collect()``), the asyncio tasks still alive in the loop, and the flight's events and tlog
packets as written against as read back from its record. Simulated time is the sum of the
flights' ``mission_end`` times (vehicle seconds from the end of preflight to the last landing:
preflight is not counted, so the total is an under-count).

Promises checked: RSS growth from the end of the warm-up flights to the end under 10 %; the
task count after every flight the same as after the first; no event and no packet lost.

    python benchmarks/soak.py [--uavs 16] [--sim-minutes 30] [--speedup 10] [--warmup 2]

Exit 0 when every promise holds.
"""

from __future__ import annotations

import argparse
import asyncio
import gc
import io
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from swarmctl.flight.launch import fly_run  # noqa: E402
from swarmctl.flight.options import FlyOptions  # noqa: E402
from swarmctl.records import read_events, read_tlog  # noqa: E402

MISSION = REPO / "missions" / "quickstart.yaml"
#: RSS may grow at most this much (fraction) from the end of the warm-up to the end
RSS_GROWTH_LIMIT = 0.10
#: bounds of the loop whatever the simulated time reached
MAX_FLIGHTS = 400
MAX_WALL_S = 3600.0


@dataclass
class SoakFigures:
    flights: int = 0
    sim_s: float = 0.0
    wall_s: float = 0.0
    rss_kb: list[int] = field(default_factory=list)
    tasks: list[int] = field(default_factory=list)
    events_written: int = 0
    events_read: int = 0
    packets_written: int = 0
    packets_read: int = 0
    exit_codes: list[int] = field(default_factory=list)
    end_reasons: list[str] = field(default_factory=list)
    warmup: int = 2

    @property
    def rss_growth(self) -> float:
        base = self.rss_kb[min(self.warmup, len(self.rss_kb)) - 1]
        return (self.rss_kb[-1] - base) / base

    @property
    def tasks_stable(self) -> bool:
        return len(set(self.tasks)) == 1

    @property
    def events_lost(self) -> int:
        return self.events_written - self.events_read

    @property
    def packets_lost(self) -> int:
        return self.packets_written - self.packets_read

    @property
    def passed(self) -> bool:
        return (
            self.flights > self.warmup
            and self.rss_growth < RSS_GROWTH_LIMIT
            and self.tasks_stable
            and self.events_lost == 0
            and self.packets_lost == 0
            and set(self.exit_codes) == {0}
            and set(self.end_reasons) == {"victims"}
        )

    def lines(self) -> list[str]:
        mb = [kb / 1024 for kb in self.rss_kb]
        return [
            f"flights: {self.flights}, simulated {self.sim_s / 60:.1f} min, "
            f"wall {self.wall_s:.0f} s, exit codes {sorted(set(self.exit_codes))}, end reasons "
            + ", ".join(f"{r} x{self.end_reasons.count(r)}" for r in sorted(set(self.end_reasons))),
            f"RSS after warm-up ({self.warmup} flights): {mb[self.warmup - 1]:.1f} MB, "
            f"end: {mb[-1]:.1f} MB, growth {100 * self.rss_growth:+.1f} % "
            f"(limit {100 * RSS_GROWTH_LIMIT:.0f} %), min {min(mb):.1f} max {max(mb):.1f} MB",
            f"asyncio tasks after each flight: min {min(self.tasks)}, max {max(self.tasks)} "
            f"({'stable' if self.tasks_stable else 'NOT stable'})",
            f"events written {self.events_written}, read back {self.events_read}, "
            f"lost {self.events_lost}",
            f"packets written {self.packets_written}, read back {self.packets_read}, "
            f"lost {self.packets_lost}",
            "PASS" if self.passed else "FAIL",
        ]


def fleet_mission(uavs: int, out: Path) -> Path:
    """The quickstart with ``uavs`` UAVs, starting on rows 1 and 2 of the north bore."""
    doc = yaml.safe_load(MISSION.read_text(encoding="utf-8"))
    if not 1 <= uavs <= 50:
        raise SystemExit(f"--uavs must be in 1..50, got {uavs}")
    doc["world"]["map"] = str((MISSION.parent / doc["world"]["map"]).resolve())
    doc["name"] = f"soak-{uavs}"
    doc["fleet"] = [{"id": f"uav{i + 1}", "start": [1 + i % 2, 1 + i // 2]} for i in range(uavs)]
    out.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return out


def rss_kb() -> int:
    gc.collect()
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS in /proc/self/status")


async def soak(
    uavs: int, sim_minutes: float, speedup: float, warmup: int, logs: Path
) -> SoakFigures:
    mission = fleet_mission(uavs, logs / "mission.yaml")
    figures = SoakFigures(warmup=warmup)
    t0 = time.monotonic()
    while (
        (figures.sim_s < 60.0 * sim_minutes or figures.flights <= warmup)
        and figures.flights < MAX_FLIGHTS
        and time.monotonic() - t0 < MAX_WALL_S
    ):
        run = await fly_run(
            FlyOptions(
                mission_path=mission,
                speedup=speedup,
                logs_dir=logs / "flights",
                live=False,
                out=io.StringIO(),
            )
        )
        events = read_events(run.records / "events.jsonl").events
        end = next((e for e in reversed(events) if e["type"] == "mission_end"), None)
        figures.flights += 1
        figures.exit_codes.append(run.code)
        figures.end_reasons.append(str(end["reason"]) if end is not None else "none")
        figures.sim_s += float(end["t"]) if end is not None else 0.0
        figures.events_written += run.events_written
        figures.events_read += len(events)
        figures.packets_written += run.packets_written
        figures.packets_read += len(read_tlog(run.records / "flight.tlog").records)
        figures.tasks.append(len(asyncio.all_tasks()))
        figures.rss_kb.append(rss_kb())
    figures.wall_s = time.monotonic() - t0
    return figures


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--uavs", type=int, default=16)
    parser.add_argument("--sim-minutes", type=float, default=30.0)
    parser.add_argument("--speedup", type=float, default=10.0)
    parser.add_argument("--warmup", type=int, default=2, help="flights before the RSS baseline")
    args = parser.parse_args(argv)
    if args.warmup < 1:
        raise SystemExit("--warmup must be at least 1")
    with tempfile.TemporaryDirectory(prefix="soak-") as tmp:
        figures = asyncio.run(
            soak(args.uavs, args.sim_minutes, args.speedup, args.warmup, Path(tmp))
        )
    print("\n".join(figures.lines()))
    return 0 if figures.passed else 1


if __name__ == "__main__":
    raise SystemExit(main())
