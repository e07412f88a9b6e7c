"""Debrief figures (PNG, animated GIF) drawn with matplotlib's Agg backend: no display needed.

Colours follow the paper's Fig. 4: victims red, obstacles black, explored white, frontier light
blue, agents green; unknown cells grey. Trajectories get distinct colours that avoid red and green.
Grid figures use cell units (column east on x, row north on y, row 0 at the bottom); a flight
without events has no grid, so its map is each vehicle's trajectory in its own local metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from swarmctl.debrief.summary import Debrief, frontier_cells  # noqa: E402

UNKNOWN_RGB = (160 / 255, 160 / 255, 160 / 255)
BLOCKED_RGB = (0.0, 0.0, 0.0)
FREE_RGB = (1.0, 1.0, 1.0)
FRONTIER_RGB = (173 / 255, 216 / 255, 230 / 255)  # CSS "lightblue"
VICTIM_COLOUR = "red"
AGENT_COLOUR = "limegreen"
TRACK_COLOURS = (
    "tab:blue",
    "tab:orange",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
    "navy",
    "goldenrod",
    "teal",
)


@dataclass(frozen=True)
class FigureParams:
    """Sizes of the figures.

    Attributes:
        dpi: resolution of PNG and GIF frames.
        inches_per_cell: map size per grid cell (clamped to a readable figure size).
        gif_dpi: resolution of GIF frames (colour quantisation of each frame dominates the cost).
        gif_frames: frames in the animation (evenly spaced in mission time).
        gif_fps: frames per second of the animation.
    """

    dpi: int = 100
    inches_per_cell: float = 0.35
    gif_dpi: int = 64
    gif_frames: int = 40
    gif_fps: int = 8


def _map_size(d: Debrief, p: FigureParams) -> tuple[float, float]:
    if d.grid is None:
        return (7.0, 6.0)
    w = min(max(d.grid.cols * p.inches_per_cell + 2.5, 5.0), 16.0)
    h = min(max(d.grid.rows * p.inches_per_cell + 1.5, 4.0), 12.0)
    return (w, h)


def _belief_rgb(known: np.ndarray, frontier: list[tuple[int, int]]) -> np.ndarray:
    rgb = np.empty(known.shape + (3,))
    rgb[known == -1] = UNKNOWN_RGB
    rgb[known == 0] = FREE_RGB
    rgb[known == 1] = BLOCKED_RGB
    for r, c in frontier:
        rgb[r, c] = FRONTIER_RGB
    return rgb


def _known_at(d: Debrief, t: float) -> np.ndarray:
    """The map as known at mission time ``t`` (the final map once ``t`` reaches the end)."""
    ex = d.exploration
    assert ex is not None
    if t >= d.end_t_s:
        return ex.known
    seen = ex.first_seen_t <= t
    return np.where(seen, np.where(ex.known >= 0, ex.known, 0), -1).astype(np.int8)


class _MapView:
    """The map axes, drawn once and updated in place for each time (fast GIF frames)."""

    def __init__(self, ax: plt.Axes, d: Debrief) -> None:
        self.ax, self.d = ax, d
        self.image = None
        self.victims = None
        if d.grid is not None and d.exploration is not None:
            g = d.grid
            self.image = ax.imshow(
                _belief_rgb(d.exploration.known, d.exploration.frontier),
                origin="lower",
                interpolation="nearest",
                extent=(-0.5, g.cols - 0.5, -0.5, g.rows - 0.5),
            )
            self.victims = ax.scatter(
                [],
                [],
                marker="s",
                s=90,
                c=VICTIM_COLOUR,
                edgecolors="darkred",
                zorder=4,
                label="victims" if d.exploration.victims else None,
            )
            ax.set_xlabel("column (east)")
            ax.set_ylabel("row (north)")
            ax.set_xlim(-0.5, g.cols - 0.5)
            ax.set_ylim(-0.5, g.rows - 0.5)
        else:
            ax.set_xlabel("east (m, each vehicle's local frame)")
            ax.set_ylabel("north (m)")
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, alpha=0.3)
        self.points: dict[str, np.ndarray] = {}
        self.lines = {}
        self.agents = {}
        for i, (uav, tr) in enumerate(d.tracks.items()):
            if not len(tr.t_s):
                continue
            pts = tr.grid_rc(d.grid) if d.grid is not None else tr.ned_m[:, :2]
            self.points[uav] = pts
            colour = TRACK_COLOURS[i % len(TRACK_COLOURS)]
            (self.lines[uav],) = ax.plot(
                pts[:, 1], pts[:, 0], "-", color=colour, lw=1.8, label=uav, zorder=3
            )
            ax.scatter(
                pts[:1, 1],
                pts[:1, 0],
                marker="o",
                s=40,
                facecolors="none",
                edgecolors=colour,
                zorder=5,
            )
            self.agents[uav] = ax.scatter(
                pts[-1:, 1],
                pts[-1:, 0],
                marker="^",
                s=80,
                c=AGENT_COLOUR,
                edgecolors="black",
                zorder=6,
            )
        if d.grid is None and self.points:  # fix the limits on the whole flight
            ax.autoscale_view()
        if self.lines or self.victims is not None:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)

    def update(self, t: float) -> None:
        """Show the flight as of mission time ``t`` (the final map once ``t`` reaches the end)."""
        d, final = self.d, t >= self.d.end_t_s
        if self.image is not None and d.exploration is not None:
            known = _known_at(d, t)
            frontier = d.exploration.frontier if final else frontier_cells(known)
            self.image.set_data(_belief_rgb(known, frontier))
            shown = [v for v in d.exploration.victims if final or _victim_time(d, v) <= t]
            self.victims.set_offsets(
                np.array([(c, r) for r, c in shown], dtype=float).reshape(-1, 2)
            )
        for uav, pts in self.points.items():
            keep = pts[self.d.tracks[uav].t_s <= t]
            self.lines[uav].set_data(keep[:, 1], keep[:, 0])
            self.agents[uav].set_offsets(keep[-1:, ::-1] if len(keep) else np.empty((0, 2)))
        self.ax.set_title(f"{d.files.folder.name}  t = {t:.1f} s")


def _victim_time(d: Debrief, cell: tuple[int, int]) -> float:
    times = [e.t_s for e in d.timeline if e.kind == "victim_found" and e.cell == cell]
    return min(times) if times else d.end_t_s


def map_png(d: Debrief, path: Path, params: FigureParams = FigureParams()) -> Path:
    """The end-of-mission map with every trajectory, frontier and victims."""
    fig, ax = plt.subplots(figsize=_map_size(d, params))
    try:
        _MapView(ax, d).update(d.end_t_s)
        fig.savefig(path, dpi=params.dpi, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def coverage_png(d: Debrief, path: Path, params: FigureParams = FigureParams()) -> Path | None:
    """Cells discovered over mission time per UAV and in total (None without a grid)."""
    ex = d.exploration
    if ex is None:
        return None
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    try:
        seen = ~np.isnan(ex.first_seen_t)
        times = ex.first_seen_t[seen]
        by = ex.first_seen_by[seen]
        end = d.end_t_s

        def step(ts: np.ndarray, **kw: object) -> None:
            ts = np.sort(ts)
            ax.step(
                np.concatenate([ts, [max(end, ts[-1] if len(ts) else 0.0)]]),
                np.concatenate([np.arange(1, len(ts) + 1), [len(ts)]]),
                where="post",
                **kw,
            )

        if len(times):
            step(times, color="black", lw=2.2, label="total")
        for i, u in enumerate(d.uavs):
            mine = times[by == i]
            if len(mine):
                step(mine, color=TRACK_COLOURS[i % len(TRACK_COLOURS)], lw=1.4, label=u.uav)
        cov = [(e.t_s, e.text) for e in d.timeline if e.kind == "coverage"]
        for t_s, text in cov:
            ax.axvline(t_s, color="grey", ls=":", lw=1)
            ax.annotate(
                text.split(" (")[0],
                (t_s, 0),
                rotation=90,
                fontsize=7,
                va="bottom",
                ha="right",
                color="dimgrey",
            )
        ax.set_xlabel("mission time (s)")
        ax.set_ylabel("cells discovered (free + blocked)")
        ax.set_title(f"{d.files.folder.name}: discovery over time")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(path, dpi=params.dpi)
    finally:
        plt.close(fig)
    return path


def animation_gif(d: Debrief, path: Path, params: FigureParams = FigureParams()) -> Path:
    """The map growing over mission time, as an animated GIF (PillowWriter)."""
    starts = [float(tr.t_s[0]) for tr in d.tracks.values() if len(tr.t_s)]
    t0 = min(starts + [0.0])
    frames = np.linspace(t0, d.end_t_s, max(2, params.gif_frames))
    fig, ax = plt.subplots(figsize=_map_size(d, params))
    fig.subplots_adjust(left=0.1, right=0.8)
    try:
        view = _MapView(ax, d)
        anim = FuncAnimation(
            fig, lambda t: view.update(float(t)), frames=frames, init_func=lambda: None, blit=False
        )
        anim.save(path, writer=PillowWriter(fps=params.gif_fps), dpi=params.gif_dpi)
    finally:
        plt.close(fig)
    return path
