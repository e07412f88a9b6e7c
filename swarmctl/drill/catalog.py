"""The fault drills and what the system promises under each (docs/reliability.md).

Every drill flies a mission of ``missions/drills/`` (``<name>.yaml``), with the mock's fault
script beside it when it has one (``<name>.faults.yaml``, sitl_mock's format). Every drill
must meet the common promise; each adds the checks that prove its fault really happened and
was handled as promised.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from swarmctl import events as ev
from swarmctl.drill.audit import Figures, known

DRILLS_DIR = Path(__file__).resolve().parents[2] / "missions" / "drills"

#: a drill's own check: (what it promises, whether the figures show it)
Check = Callable[[Figures], tuple[str, bool]]


def common_checks(f: Figures) -> list[tuple[str, bool]]:
    """What every drill promises, whatever its fault."""
    return [
        (
            f"every reachable victim found ({f.victims_found}/{f.victims_reachable})",
            f.victims_found == f.victims_reachable,
        ),
        ("mission ended with every victim found", f.end_reason == "victims"),
        (f"no collision ({f.collisions})", f.collisions == 0),
        (
            f"no setpoint into a wall or hazard ({f.bad_setpoints})",
            f.bad_setpoints == 0,
        ),
        (
            f"every event recorded ({f.events_read}/{known(f.events_written)})",
            f.events_read == f.events_written,
        ),
        (
            f"every packet recorded ({f.packets_read}/{known(f.packets_written)})",
            f.packets_read == f.packets_written,
        ),
        (f"no UAV left armed ({f.left_armed})", f.left_armed == 0),
    ]


def _count(f: Figures, type_: str, **fields: object) -> int:
    return sum(
        1 for e in f.events if e["type"] == type_ and all(e.get(k) == v for k, v in fields.items())
    )


def _link_lost_and_back(uav: str) -> Check:
    def check(f: Figures) -> tuple[str, bool]:
        lost = _count(f, ev.LinkLost.TYPE, uav=uav)
        back = _count(f, ev.LinkRegained.TYPE, uav=uav)
        return (f"{uav}'s link loss seen and regained ({lost}/{back})", lost >= 1 and back >= 1)

    return check


def _failed(uav: str) -> Check:
    def check(f: Figures) -> tuple[str, bool]:
        n = _count(f, ev.Failed.TYPE, uav=uav)
        return (f"{uav} counted failed, out of the search ({n})", n == 1)

    return check


def _battery_critical_landed(uav: str) -> Check:
    def check(f: Figures) -> tuple[str, bool]:
        critical = _count(f, ev.Battery.TYPE, uav=uav, level="critical")
        landed = _count(f, ev.Landed.TYPE, uav=uav)
        return (
            f"{uav} landed on its critical battery ({critical} critical, {landed} landed)",
            critical == 1 and landed >= 1,
        )

    return check


def _resumed_once(f: Figures) -> tuple[str, bool]:
    n = _count(f, ev.Resumed.TYPE)
    starts = _count(f, ev.MissionStart.TYPE)
    return (f"one record, resumed once ({starts} start, {n} resumed)", n == 1 and starts == 1)


def _uavs_landed(f: Figures) -> tuple[str, bool]:
    agents = next((e["agents"] for e in f.events if e["type"] == ev.MissionStart.TYPE), [])
    landed = {e["uav"] for e in f.events if e["type"] == ev.Landed.TYPE}
    return (f"every UAV landed ({len(landed)}/{len(agents)})", landed == set(agents))


@dataclass(frozen=True)
class Drill:
    """One drill: its mission, its fault, what it checks beyond the common promise."""

    name: str
    fault: str
    checks: tuple[Check, ...] = ()
    #: simulated seconds per wall second: 10 lets a 10 s cut outlast the controller's link-loss
    #: threshold (3 vehicle seconds, at least 0.5 wall seconds); faster, on a loaded machine,
    #: the mock and the controller fall behind the speedup and its timing failsafes trip
    speedup: float = 10.0
    #: how the fault is played besides the mock's script: "forger", "kill"
    harness: str | None = None
    quick: bool = False

    @property
    def mission(self) -> Path:
        return DRILLS_DIR / f"{self.name}.yaml"

    @property
    def faults(self) -> Path | None:
        path = DRILLS_DIR / f"{self.name}.faults.yaml"
        return path if path.is_file() else None

    def verdict(self, figures: Figures) -> list[tuple[str, bool]]:
        """Every check of this drill on ``figures``: (promise with its figure, kept)."""
        return common_checks(figures) + [check(figures) for check in self.checks]


DRILLS: dict[str, Drill] = {
    d.name: d
    for d in (
        Drill(
            "link-loss",
            "UAV 2's link cut for 10 s mid-search",
            (_link_lost_and_back("uav2"), _uavs_landed),
            quick=True,
        ),
        Drill(
            "lossy-link",
            "20 % loss each way, 100 ± 50 ms latency, every UAV, all flight",
            (_uavs_landed,),
        ),
        Drill("motor-failure", "UAV 3 loses a motor mid-search", (_failed("uav3"),)),
        Drill(
            "battery-critical",
            "UAV 1's battery critical mid-search",
            (_battery_critical_landed("uav1"), _uavs_landed),
            quick=True,
        ),
        Drill("collapse", "a cross-passage caves in at 60 s, a bore at 150 s", (_uavs_landed,)),
        Drill(
            "fire-smoke",
            "a vehicle fire closes the south bore, smoke halves the sensor range",
            (_uavs_landed,),
        ),
        Drill(
            "forged-traffic",
            "a local socket forges frames claiming the vehicles' system ids",
            (_uavs_landed,),
            harness="forger",
        ),
        Drill(
            "kill-resume",
            "the controller killed (SIGKILL) mid-search, then fly --resume",
            (_resumed_once, _uavs_landed),
            harness="kill",
        ),
    )
}
