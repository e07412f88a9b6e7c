"""The live fleet view of ``swarmctl fly``.

On a terminal the fleet table is redrawn in place (ANSI cursor movement, at most a few times a
second) with one row per UAV (state, mode, cell, battery, link, current target) and the mission
totals; notable events (a victim found, a link lost) scroll above it. When the output is not a
terminal (a pipe, a CI log) the same information comes as plain lines: every event, and a
one-line status at a fixed wall interval.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TextIO

from swarmctl.wire.grid import Cell


@dataclass(frozen=True)
class UavRow:
    """One UAV as shown in the view."""

    id: str
    state: str
    mode: str
    cell: Cell | None
    battery_percent: float | None
    link_ok: bool
    target: Cell | None


@dataclass(frozen=True)
class Snapshot:
    """The whole view at one moment."""

    rows: tuple[UavRow, ...]
    step: int
    mission_time_s: float
    explored_cells: int
    coverage_percent: float | None
    victims_found: int
    victims_total: int


@dataclass(frozen=True)
class LiveViewConfig:
    """Redraw pacing, in wall seconds."""

    redraw_interval_s: float = 0.2
    plain_status_interval_s: float = 5.0


class LiveView:
    """Draws snapshots and event notes on ``stream``; ``tty`` defaults to ``stream.isatty()``."""

    def __init__(
        self, stream: TextIO, tty: bool | None = None, config: LiveViewConfig | None = None
    ) -> None:
        self.stream = stream
        self.tty = stream.isatty() if tty is None else tty
        self.config = config or LiveViewConfig()
        self._drawn_lines = 0
        self._last_draw = -float("inf")
        self._last: Snapshot | None = None

    def due(self) -> bool:
        """The pacing would show a new snapshot now: building one for nothing is one row per
        UAV on every tick."""
        interval = (
            self.config.redraw_interval_s if self.tty else self.config.plain_status_interval_s
        )
        return time.monotonic() - self._last_draw >= interval

    def update(self, snap: Snapshot, force: bool = False) -> None:
        """Show ``snap`` if the pacing allows it (or ``force``)."""
        self._last = snap
        if not force and not self.due():
            return
        self._last_draw = time.monotonic()
        if self.tty:
            self._redraw(render_table(snap))
        else:
            self.stream.write(render_status_line(snap) + "\n")
            self.stream.flush()

    def note(self, text: str) -> None:
        """An event line: scrolls above the table on a terminal, a plain line otherwise."""
        if self.tty:
            self._erase()
            self.stream.write(text + "\n")
            if self._last is not None:
                self._redraw(render_table(self._last), erase=False)
            self.stream.flush()
        else:
            self.stream.write(text + "\n")
            self.stream.flush()

    def close(self) -> None:
        """Leave the last table on screen (terminal) and end with a final status."""
        if self._last is not None:
            self.update(self._last, force=True)

    def _erase(self) -> None:
        if self._drawn_lines:
            self.stream.write(f"\x1b[{self._drawn_lines}F\x1b[J")
            self._drawn_lines = 0

    def _redraw(self, lines: list[str], erase: bool = True) -> None:
        if erase:
            self._erase()
        self.stream.write("\n".join(lines) + "\n")
        self.stream.flush()
        self._drawn_lines = len(lines)


def render_table(snap: Snapshot) -> list[str]:
    """The fleet table: a header, one line per UAV, and the totals line."""
    header = (
        f"{'UAV':<10} {'state':<10} {'mode':<10} {'cell':<10} {'batt%':>6} "
        f"{'link':<5} {'target':<10}"
    )
    lines = [header]
    for r in snap.rows:
        batt = "-" if r.battery_percent is None else f"{r.battery_percent:.0f}"
        lines.append(
            f"{r.id:<10.10} {r.state:<10.10} {r.mode:<10.10} {_cell(r.cell):<10} {batt:>6} "
            f"{'ok' if r.link_ok else 'LOST':<5} {_cell(r.target):<10}"
        )
    lines.append(render_status_line(snap))
    return lines


def render_status_line(snap: Snapshot) -> str:
    """Mission totals on one line: step, time, coverage, victims, UAV states."""
    cov = "" if snap.coverage_percent is None else f" ({snap.coverage_percent:.0f} %)"
    states: dict[str, int] = {}
    for r in snap.rows:
        states[r.state] = states.get(r.state, 0) + 1
    fleet = ", ".join(f"{n} {s}" for s, n in states.items())
    return (
        f"step {snap.step}  t={snap.mission_time_s:.1f} s  explored {snap.explored_cells}{cov}  "
        f"victims {snap.victims_found}/{snap.victims_total}  fleet: {fleet}"
    )


def _cell(cell: Cell | None) -> str:
    return "-" if cell is None else f"{cell[0]},{cell[1]}"
