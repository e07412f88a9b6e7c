"""The drill table: one row per drill, its verdict and figures; plain text for the terminal,
Markdown for docs/reliability.md. ``parse_markdown`` reads the Markdown back, so a test can
hold the doc's table to this format."""

from __future__ import annotations

from swarmctl.drill.audit import known
from swarmctl.drill.run import DrillResult

#: where a document holds the table (docs/reliability.md; ``swarmctl drill --doc`` fills it)
TABLE_START = "<!-- drill table: swarmctl drill --all --doc docs/reliability.md -->"
TABLE_END = "<!-- end of drill table -->"

COLUMNS = (
    "drill",
    "verdict",
    "victims found/reachable",
    "collisions",
    "setpoints into walls/hazards",
    "events recorded/written",
    "packets recorded/written",
    "UAVs left armed",
    "wall s",
    "failed checks",
)


def rows(results: list[DrillResult]) -> list[list[str]]:
    out = []
    for r in results:
        f = r.figures
        out.append(
            [
                r.drill.name,
                "pass" if r.passed else "FAIL",
                f"{f.victims_found}/{f.victims_reachable}",
                str(f.collisions),
                str(f.bad_setpoints),
                f"{f.events_read}/{known(f.events_written)}",
                f"{f.packets_read}/{known(f.packets_written)}",
                str(f.left_armed),
                f"{r.wall_s:.0f}",
                "; ".join(r.failed_checks) or "-",
            ]
        )
    return out


def markdown(results: list[DrillResult]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    lines += ["| " + " | ".join(row) + " |" for row in rows(results)]
    return "\n".join(lines) + "\n"


def text(results: list[DrillResult]) -> str:
    table = [list(COLUMNS), *rows(results)]
    widths = [max(len(row[i]) for row in table) for i in range(len(COLUMNS))]
    return (
        "\n".join(
            "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
            for row in table
        )
        + "\n"
    )


def parse_markdown(table: str) -> list[dict[str, str]]:
    """The rows of a table written by ``markdown``, as {column: cell}; anything else is a
    ValueError naming the line."""
    lines = [line for line in table.strip().splitlines() if line.strip()]
    if len(lines) < 2 or lines[0] != "| " + " | ".join(COLUMNS) + " |":
        raise ValueError(f"not the drill table's header: {lines[0] if lines else ''!r}")
    out = []
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip().removeprefix("|").removesuffix("|").split("|")]
        if len(cells) != len(COLUMNS):
            raise ValueError(f"{len(cells)} cells, not {len(COLUMNS)}: {line!r}")
        out.append(dict(zip(COLUMNS, cells, strict=True)))
    return out
