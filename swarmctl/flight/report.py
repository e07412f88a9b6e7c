"""The mission report: ``report.json`` and ``report.md`` (schema in docs/report.md).

The report is a pure function of the flight's events (docs/records.md) plus a few per-UAV
figures only the controller measures (distance flown, last battery reading), so it can be
rebuilt from ``events.jsonl`` after the fact and always agrees with the record.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from swarmctl import events as ev

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class UavFigures:
    """What the controller measured of one UAV outside the event stream."""

    distance_m: float = 0.0
    battery_percent: float | None = None
    final_cell: tuple[int, int] | None = None
    bad_perception_packets: int = 0
    touchdown: str | None = None  # "landed and disarmed", "landing when the controller left"...


def build_report(
    events: Iterable[Mapping[str, Any]],
    figures: Mapping[str, UavFigures] | None = None,
    reachable_cells: int | None = None,
) -> dict[str, Any]:
    """Summarise a flight from its events.

    Args:
        events: the flight's events in order (``mission_start`` first).
        figures: per-UAV measurements (distance, battery), keyed by fleet id.
        reachable_cells: free cells of the mission map reachable from the starts, the
            denominator of the coverage percentage (None: no percentage).
    """
    figures = figures or {}
    start: Mapping[str, Any] = {}
    end: Mapping[str, Any] = {}
    uavs: dict[str, dict[str, Any]] = {}
    victims: list[dict[str, Any]] = []
    searched: set[str] = set()  # UAVs that reached the search (the engine's agents)
    explored = 0

    def uav(uid: str) -> dict[str, Any]:
        if uid not in uavs:
            uavs[uid] = {
                "id": uid,
                "sysid": None,
                "autopilot": None,
                "endpoint": None,
                "state": None,
                "steps": 0,
                "final_cell": None,
                "distance_m": 0.0,
                "battery_percent": None,
                "touchdown": None,
                "victims_found": 0,
                "links_lost": 0,
                "setpoints_refused": 0,
                "collisions": 0,
                "bad_perception_packets": 0,
                "failsafes": [],
                "failed": None,
            }
        return uavs[uid]

    for e in events:
        kind = e.get("type")
        if kind == ev.MissionStart.TYPE:
            start = e
            for uid in e.get("agents", ()):
                uav(uid)["final_cell"] = list(e.get("starts", {}).get(uid, [])) or None
        elif kind == ev.MissionEnd.TYPE:
            end = e
        elif kind == ev.VehicleSeen.TYPE:
            u = uav(e["uav"])
            u.update(sysid=e.get("sysid"), autopilot=e.get("autopilot"), endpoint=e.get("endpoint"))
        elif kind == ev.StateChange.TYPE:
            uav(e["uav"])["state"] = e.get("to")
            if e.get("to") == "searching":
                searched.add(e["uav"])
        elif kind == ev.Decision.TYPE:
            uav(e["uav"])["steps"] += 1
        elif kind in (ev.Arrived.TYPE, ev.Landed.TYPE, ev.TakeOff.TYPE):
            uav(e["uav"])["final_cell"] = list(e["cell"])
        elif kind == ev.VictimFound.TYPE:
            uav(e["uav"])["victims_found"] += 1
            victims.append(
                {"cell": list(e["cell"]), "uav": e["uav"], "step": e.get("step"), "t": e["t"]}
            )
        elif kind == ev.Coverage.TYPE:
            explored = max(explored, int(e.get("explored_cells", 0)))
        elif kind == ev.LinkLost.TYPE:
            uav(e["uav"])["links_lost"] += 1
        elif kind == ev.SetpointRefused.TYPE:
            uav(e["uav"])["setpoints_refused"] += 1
        elif kind == ev.COLLISION:
            uav(e["uav"])["collisions"] += 1
        elif kind == ev.Failsafe.TYPE:
            uav(e["uav"])["failsafes"].append(e.get("kind"))
        elif kind == ev.Failed.TYPE:
            uav(e["uav"])["failed"] = e.get("reason")
    for uid, fig in figures.items():
        u = uav(uid)
        u["distance_m"] = round(float(fig.distance_m), 2)
        u["battery_percent"] = fig.battery_percent
        u["bad_perception_packets"] = fig.bad_perception_packets
        u["touchdown"] = fig.touchdown
        if fig.final_cell is not None:
            u["final_cell"] = list(fig.final_cell)
    percent = None
    if reachable_cells:
        percent = round(min(100.0, 100.0 * explored / reachable_cells), 1)
    rows = list(uavs.values())
    left = [
        {"uav": u["id"], "reason": u["failed"]}
        for u in rows
        if u["id"] not in searched and u["failed"]
    ]
    return {
        "schema": SCHEMA_VERSION,
        "mission": start.get("mission"),
        "algorithm": start.get("algorithm"),
        "seed": start.get("seed"),
        "speedup": start.get("speedup"),
        "started_wall": start.get("wall"),
        "end_reason": end.get("reason"),
        "steps": end.get("steps"),
        "mission_time_s": end.get("mission_time_s"),
        "wall_time_s": (
            round(end["wall"] - start["wall"], 3) if "wall" in end and "wall" in start else None
        ),
        "victims": {
            "found": len(victims),
            "total": start.get("victims_total"),
            "list": victims,
        },
        "coverage": {
            "explored_cells": explored,
            "reachable_cells": reachable_cells,
            "percent": percent,
        },
        "fleet": {"listed": len(rows), "searched": len(searched), "left_in_preflight": left},
        "uavs": rows,
        "totals": {
            "distance_m": round(sum(u["distance_m"] for u in rows), 2),
            "collisions": sum(u["collisions"] for u in rows),
            "setpoints_refused": sum(u["setpoints_refused"] for u in rows),
            "links_lost": sum(u["links_lost"] for u in rows),
            "failed": sum(1 for u in rows if u["failed"]),
            "landed": sum(1 for u in rows if u["state"] == "landed"),
            "landed_disarmed": sum(1 for u in rows if u["touchdown"] == "landed and disarmed"),
            "bad_perception_packets": sum(u["bad_perception_packets"] for u in rows),
        },
    }


def render_markdown(report: Mapping[str, Any]) -> str:
    """The report as a short Markdown page (also what ``swarmctl fly`` prints at the end)."""
    v, cov, tot = report["victims"], report["coverage"], report["totals"]
    pct = f" ({cov['percent']} %)" if cov["percent"] is not None else ""
    lines = [
        f"# Mission report: {report['mission']}",
        "",
        f"- planner: {report['algorithm']} (seed {report['seed']}), speedup {report['speedup']}",
        f"- end: {report['end_reason']} after {report['steps']} joint steps, "
        f"mission time {_num(report['mission_time_s'])} s, "
        f"wall time {_num(report['wall_time_s'])} s",
        f"- victims found: {v['found']}/{v['total']}",
        *_fleet_line(report),
        f"- explored cells: {cov['explored_cells']}{pct}",
        f"- collisions {tot['collisions']}, setpoints refused {tot['setpoints_refused']}, "
        f"links lost {tot['links_lost']}, failed UAVs {tot['failed']}, "
        f"landed {tot['landed']}/{len(report['uavs'])} "
        f"(disarmed {tot.get('landed_disarmed', 0)}), "
        f"bad perception packets {tot['bad_perception_packets']}",
        "",
    ]
    if v["list"]:
        lines += [
            "| victim cell | found by | step | mission time (s) |",
            "| --- | --- | --- | --- |",
        ]
        lines += [
            f"| {tuple(x['cell'])} | {x['uav']} | {x['step']} | {_num(x['t'])} |" for x in v["list"]
        ]
        lines.append("")
    lines += [
        "| UAV | sysid | autopilot | state | touchdown | steps | distance (m) | battery (%) "
        "| final cell | links lost | refused | collisions | failsafes |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for u in report["uavs"]:
        state = u["state"] if not u["failed"] else f"failed: {u['failed']}"
        cell = tuple(u["final_cell"]) if u["final_cell"] is not None else "-"
        lines.append(
            f"| {u['id']} | {u['sysid']} | {u['autopilot']} | {state} "
            f"| {u.get('touchdown') or '-'} | {u['steps']} "
            f"| {u['distance_m']:.1f} | {_num(u['battery_percent'])} | {cell} | {u['links_lost']} "
            f"| {u['setpoints_refused']} | {u['collisions']} | {', '.join(u['failsafes']) or '-'} |"
        )
    return "\n".join(lines) + "\n"


def write_report(directory: str | Path, report: Mapping[str, Any]) -> tuple[Path, Path]:
    """Write ``report.json`` and ``report.md`` into ``directory``; returns both paths."""
    directory = Path(directory)
    json_path, md_path = directory / "report.json", directory / "report.md"
    json_path.write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")
    md_path.write_text(render_markdown(report), encoding="utf-8")
    return json_path, md_path


def _fleet_line(report: Mapping[str, Any]) -> list[str]:
    """One line when not every UAV listed flew the search: how many did, who left and why."""
    fleet = report.get("fleet")
    if not fleet or not fleet["left_in_preflight"]:
        return []
    left = "; ".join(f"{x['uav']} ({x['reason']})" for x in fleet["left_in_preflight"])
    return [f"- fleet: {fleet['searched']} of {fleet['listed']} UAVs searched; left: {left}"]


def _num(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"
