"""The debrief as text: Markdown (what ``replay`` prints and writes) and JSON data.

The JSON schema is ``swarmctl.debrief.summary/1`` (docs/replay.md).
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from swarmctl.debrief.summary import Debrief, UavSummary


def _fmt_t(t: float) -> str:
    sign = "-" if t < 0 else ""
    t = abs(t)
    return f"{sign}{int(t // 60):02d}:{t % 60:05.2f}"


def _na(v: Any, fmt: str = "{}") -> str:
    return "—" if v is None else fmt.format(v)


def to_markdown(d: Debrief) -> str:
    """The debrief as Markdown (also what ``replay`` prints)."""
    lines = [f"# Debrief: {d.files.folder.name}", ""]
    if d.mission:
        m = d.mission
        lines += [
            f"Mission `{m.get('mission')}`, planner `{m.get('algorithm')}`, seed "
            f"{m.get('seed')}, grid {m.get('rows')}×{m.get('cols')} cells of "
            f"{m.get('cell_size_m')} m, speedup {m.get('speedup')}.",
            "",
        ]
    else:
        lines += [
            "No events: times are seconds since the first packet; positions are each "
            "vehicle's local NED metres.",
            "",
        ]
    if d.notes:
        lines += ["## Records", ""] + [f"- {n}" for n in d.notes] + [""]
    lines += ["## Timeline", "", "| time | UAV | event |", "| --- | --- | --- |"]
    lines += [f"| {_fmt_t(e.t_s)} | {e.uav or ''} | {e.text} |" for e in d.timeline]
    lines += [
        "",
        "## Per UAV",
        "",
        "| UAV | sysid | autopilot | distance (m) | flight time (s) | cells discovered "
        "| victims | battery used (%) | final cell (or local NED, m) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for u in d.uavs:
        final = (
            list(u.final_cell)
            if u.final_cell
            else (_na(u.final_ned_m and tuple(round(x, 1) for x in u.final_ned_m)))
        )
        lines.append(
            f"| {u.uav} | {u.sysid} | {_na(u.autopilot)} | {u.distance_m:.1f} | "
            f"{u.flight_time_s:.1f} | {_na(u.cells_discovered)} | {u.victims_found} | "
            f"{_na(u.battery_used_pct, '{:.0f}')} | {final} |"
        )
    lines += ["", "## Totals", ""]
    lines += [f"- {k.replace('_', ' ')}: {_na(v)}" for k, v in d.totals.items()]
    return "\n".join(lines) + "\n"


def to_json(d: Debrief) -> dict[str, Any]:
    """The debrief as plain JSON data (schema in docs/replay.md)."""
    return {
        "schema": "swarmctl.debrief.summary/1",
        "folder": str(d.files.folder),
        "records": {
            "tlog": d.files.tlog.name if d.files.tlog else None,
            "events": d.files.events.name if d.files.events else None,
            "report": d.files.report.name if d.files.report else None,
            "notes": d.notes,
            "skipped": {
                "tlog_bytes": d.damage.tlog_bytes,
                "tlog_places": d.damage.tlog_places,
                "event_lines": d.damage.event_lines,
            },
            "cut_off": None
            if d.cut_off is None
            else {
                "last_event_t": d.cut_off.last_event_t_s,
                "last_event_type": d.cut_off.last_event_type,
                "last_packet_t": d.cut_off.last_packet_t_s,
                "last_packet_utc": d.cut_off.utc,
            },
            "resumes": [
                {
                    "t": r.at_t_s,
                    "after_t": r.after_t_s,
                    "after_event": r.after_event,
                    "step": r.step,
                }
                for r in d.resumes
            ],
        },
        "mission": None
        if d.mission is None
        else {
            k: d.mission.get(k)
            for k in (
                "mission",
                "algorithm",
                "seed",
                "agents",
                "victims_total",
                "rows",
                "cols",
                "cell_size_m",
                "speedup",
            )
        },
        "timeline": [
            {
                "t": round(e.t_s, 3),
                "kind": e.kind,
                "uav": e.uav,
                "cell": list(e.cell) if e.cell else None,
                "text": e.text,
            }
            for e in d.timeline
        ],
        "uavs": [_uav_json(u) for u in d.uavs],
        "totals": d.totals,
        "victims": [list(c) for c in d.exploration.victims] if d.exploration else [],
    }


def _uav_json(u: UavSummary) -> dict[str, Any]:
    out = asdict(u)
    for key in ("final_cell", "report_final_cell", "final_ned_m"):
        out[key] = list(out[key]) if out[key] is not None else None
    return out
